//! The paper's experiments E1–E5 (SPEC §3), each a function from settings to a serialisable
//! result; figures and files are written by [`crate::reproduce`]. One file per experiment:
//!
//! * [`crate::avoidance`]: E1 and E2, avoidance learned alone (one robot, four robots);
//! * [`crate::follow`]: E3, following taught by a teacher, and its 2-minute test;
//! * [`crate::multi_target`]: E4, 4 v 4 capture times, beside [`crate::expert`];
//! * [`crate::ablations`]: E5, each fix of the paper switched off;
//! * [`crate::settings`]: the knobs of a run.
//!
//! Every random stream is derived from the run's seed by the one seed scheme
//! ([`teachbots_sim::rng::seed_for`]): each part of a run ([`Part`]: the experiment, the
//! teacher, the E5 seed index) has its own root, and trials are streams of their part's root,
//! so any piece can be re-run alone and shards can be merged exactly. The
//! names below are re-exported here so that `teachbots_lab::experiments::…` keeps naming them.

pub use crate::ablations::{Ablation, CARELESS_ERROR_RATE, ablations, stop_test};
pub use crate::avoidance::{AvoidResult, avoidance};
pub use crate::expert::{ExpertChaser, expert_command};
pub use crate::follow::{Arm, FollowTest, TeachResult, TeacherKind, follow_test, teach};
pub use crate::multi_target::{Chasers, E4Summary, Trial, capture_run, multi_target, summarize_e4};
pub use crate::settings::{
    MAX_TRIALS, Part, Settings, follow_training_tones, follow_training_tones_text,
};
