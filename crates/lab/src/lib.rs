//! # teachbots-lab — teachers, training loops, experiments, reports
//!
//! Everything the paper measured, re-run from one command, with figures.
#![deny(missing_docs)]

pub mod experiments;
pub mod loops;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod rerun;
mod shard_check;
pub mod stats;
pub mod teacher;
pub mod yardstick;
