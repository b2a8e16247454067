//! Integration tests of teachbots-tables (one binary).

// Round trips, refusals with the field named, atomic writes, exports.
mod files;
