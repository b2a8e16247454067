//! teachbots-web integration tests: one binary, one module per concern.

// Shared helpers: temporary session folders, an in-process server, a WebSocket client.
mod common;
// Protocol: parsing, replies, refusals (no server).
mod protocol;
// The server over real sockets: roles, refusals, safety, frames, latency.
mod server;
// The engine thread: it keeps stepping, logging and checkpointing whatever messages come.
mod engine;
// The session: log and checkpoint, exact resume, SIGKILL loses at most a second.
mod session;
// The recorded page session the lab replays (tests/fixtures/page-session) is the page's.
mod fixture;
// The page in real headless Chromium (CDP): keys, movement, table, test mode, screenshot.
mod browser;
