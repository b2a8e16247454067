//! # teachbots-sim — the body and the world
//!
//! A deterministic 2-D simulator of small differential-drive robots (our Webots), in which the
//! `teachbots-brain` firmware runs unchanged: the simulator fills a `teachbots_brain::Raw`
//! (8-bit distance ADC values, IR strengths per carrier) for every robot each control step,
//! calls its brain, and turns the returned `MotorCommand` into wheel speeds.
//!
//! Why this shape:
//! * **Determinism first.** Same scenario and seed → same trajectories bit for bit on any
//!   machine: only IEEE-exact arithmetic (`+ − × ÷ √`) in the step, `libm` for the few
//!   trigonometric values (set-up, output), our own seeded noise streams per robot, robots in
//!   a `Vec` with fixed iteration order, no hash-map iteration. Worlds of
//!   [`world::PARALLEL_MIN_ROBOTS`] robots or more run their per-robot sense and brain work
//!   on rayon's pool, where each robot writes only its own results with the serial path's
//!   operations in the serial order (no parallel reductions), so the bits do not change.
//! * **Speed.** Hand-written circle/segment geometry ([`geom`]) and a uniform grid
//!   ([`grid`]) for range culling, so cost grows with robots, not robots².
//! * **Data, not code.** Every parameter is in a TOML scenario ([`scenario`]); the built-ins
//!   live in `scenarios/` at the workspace root.
//!
//! Modules: [`world`] (the step loop: act → physics → sense → control; robots, wheel dynamics,
//! collisions, statics, placement), [`sensing`] (distance sensors and IR),
//! [`scenario`] (TOML files, checks, built-ins), [`pen`] (trails), [`render`] (PNG/SVG/CSV),
//! [`pace`] (real-time pacing), [`tables`] (built-in starting tables), [`rng`] (noise),
//! [`geom`], [`grid`], [`lanes`] (two compiled copies of the hot loops), [`bench`] (scaled scenarios for the benchmark).
#![deny(missing_docs)]

pub mod bench;
pub mod geom;
pub mod grid;
pub mod lanes;
pub mod pace;
pub mod pen;
pub mod render;
pub mod rng;
pub mod scenario;
pub mod sensing;
pub mod tables;
pub mod world;

pub use geom::{Shape, Vec2};
pub use pace::Pacer;
pub use scenario::{Kind, RobotSpec, Scenario, ScenarioError};
pub use world::{
    Brain, Capture, ControlInput, Controller, ExternalController, Observe, Pose, Ran, Robot,
    SimError, StepHooks, Until, World,
};
