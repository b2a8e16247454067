//! # teachbots-lab — teachers, training loops, experiments, reports
//!
//! Everything the paper measured, re-run from one command, with figures.
//!
//! The paper's experiments E1–E5 (SPEC §3) are each a function from settings to a
//! serialisable result; figures and files are written by [`reproduce`]. One file per
//! experiment:
//!
//! * [`avoidance`]: E1 and E2, avoidance learned alone (one robot, four robots);
//! * [`follow`]: E3, following taught by a teacher, and its 2-minute test;
//! * [`multi_target`]: E4, 4 v 4 capture times, beside [`expert`];
//! * [`ablations`]: E5, each fix of the paper switched off;
//! * [`settings`]: the knobs of a run.
//!
//! Every random stream is derived from the run's seed by the one seed scheme
//! ([`teachbots_sim::rng::seed_for`]): each part of a run ([`settings::Part`]: the
//! experiment, the teacher, the E5 seed index) has its own root, and trials are streams of
//! their part's root, so any piece can be re-run alone and shards can be merged exactly.
#![deny(missing_docs)]

pub mod ablations;
pub mod avoidance;
pub mod expert;
pub mod follow;
pub mod learning;
pub mod lesson;
pub mod multi_target;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod rerun;
pub mod sections;
pub mod session_report;
pub mod settings;
mod shard_check;
pub mod stats;
pub mod teacher;
pub mod trainer;
pub mod yardstick;
