//! teachbots-link integration tests, one binary (ripgrep's layout).

// Byte fixtures: every message's exact bytes (the same as PROTOCOL.md's examples), both ways.
mod fixtures;
// Property tests: ≥ 100,000 fault-injected streams never panic, every fault is reported,
// and the receiver resynchronises on the next good frame.
mod faults;
// Shared helpers.
mod util;
