//! # teachbots-lab — teachers, training loops, experiments, reports
//!
//! Everything the paper measured, re-run from one command, with figures.
#![deny(missing_docs)]

pub mod ablations;
pub mod avoidance;
pub mod experiments;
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
