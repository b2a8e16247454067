//! teachbots-sim integration tests: one binary, one module per concern.

/// Shared helpers: small worlds built from the built-in scenarios.
mod common;

/// No tunnelling into walls, obstacles or robots at full speed; contact counting.
mod collisions;
/// Controller slots: an external controller drives a robot and is heard; step hooks.
mod controller;
/// Same scenario + seed → same trajectory bit for bit; golden pose hashes per built-in.
mod determinism;
/// Distance-sensor response curve and quantisation against a wall at a known distance.
mod distance;
/// IR: inverse-square law, floor, occlusion, band-pass by carrier, the brain's locator on sim
/// strengths, payload delivery.
mod ir;
/// Trails, pictures and CSV.
mod output;
/// Four chasers crowding one target at a wall: giving way resolves the deadlock.
mod pile_up;
/// Random placement and placing by hand keep out of obstacles.
mod placement;
/// Scenario files: a mistake is refused with file, line and field.
mod scenario_errors;
/// ARGoS-style scenario tests: following in follow-training, captures in multi-target.
mod scenarios;
/// The stop overshoot ("shaking"): figure, and follow-state flips with and without Schmitt
/// triggers.
mod shaking;
