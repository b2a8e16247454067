//! How reliably the robots teach themselves avoidance: the parts of `reproduce --seed S` that
//! depend on the self-taught table, for one run seed at a time (`teachbots bench learning`).
//!
//! For a run seed it runs, with the same part roots as `reproduce` (the one seed scheme):
//! E1 and its yardstick (the learned table against the hand-written one in the same
//! [`yardstick::TRIALS`] tests), E2 and the reward each of its four greedy tables earns in its
//! test, E3 with the scripted teacher (the follow table E4 uses), and E4 with the run's own
//! tables, the hand-written tables and the expert controller on the same placements.

use serde::{Deserialize, Serialize};
use teachbots_sim::Scenario;

use crate::follow::{Arm, TeacherKind, teach};
use crate::multi_target::{CauseCounts, multi_target, summarize_e4};
use crate::progress::Progress;
use crate::reproduce::LabError;
use crate::settings::{Part, Settings, with_seed};
use crate::yardstick;

/// The arenas a learning run uses (the built-ins by default, or a user's files).
#[derive(Clone, Debug)]
pub struct Arenas {
    /// Where E1 and E2 learn avoidance (`open`).
    pub open: Scenario,
    /// Where E3 teaches following (`follow-training`).
    pub follow_training: Scenario,
    /// Where E4 runs (`multi-target`).
    pub multi_target: Scenario,
}

impl Arenas {
    /// The built-in arenas of `reproduce`.
    pub fn builtin() -> Result<Self, LabError> {
        Ok(Self {
            open: Scenario::builtin("open")?,
            follow_training: Scenario::builtin("follow-training")?,
            multi_target: Scenario::builtin("multi-target")?,
        })
    }
}

/// One run seed's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningRow {
    /// The run seed (`reproduce --seed`).
    pub seed: u64,
    /// E1: test contacts per minute over the yardstick's trials, the learned table.
    pub e1_learned_per_min: f64,
    /// E1: the hand-written table in the same tests.
    pub e1_hand_per_min: f64,
    /// E2: the reward per minute each greedy table earns in its test (the report's test:
    /// one minute, trial 1).
    pub e2_test_reward_per_min: Vec<f64>,
    /// E2: the same over the yardstick's tests (trial 1 and the next ones, the same start
    /// poses), per robot.
    pub e2_trials_reward_per_min: Vec<f64>,
    /// E4 trials.
    pub e4_trials: usize,
    /// E4: trials the run's own tables left unfinished.
    pub e4_learned_unfinished: usize,
    /// E4: mean capture time with the run's own tables, s (unfinished trials at the limit).
    pub e4_learned_mean_s: f64,
    /// E4: trials the hand-written tables left unfinished.
    pub e4_hand_unfinished: usize,
    /// E4: mean capture time with the hand-written tables, s.
    pub e4_hand_mean_s: f64,
    /// E4: the expert controller's mean, s.
    pub e4_expert_mean_s: f64,
    /// E4: the learned tables' unfinished trials by cause.
    pub e4_learned_causes: CauseCounts,
    /// E4: the hand-written tables' unfinished trials by cause.
    pub e4_hand_causes: CauseCounts,
}

impl LearningRow {
    /// Learned ÷ hand-written mean capture time.
    pub fn e4_ratio(&self) -> f64 {
        self.e4_learned_mean_s / self.e4_hand_mean_s
    }

    /// The learned tables' unfinished share of E4's trials.
    pub fn e4_unfinished_share(&self) -> f64 {
        self.e4_learned_unfinished as f64 / (self.e4_trials.max(1)) as f64
    }

    /// The worst robot's E2 test reward per minute.
    pub fn e2_worst(&self) -> f64 {
        min(&self.e2_test_reward_per_min)
    }

    /// The worst robot's E2 reward per minute over the yardstick's tests.
    pub fn e2_trials_worst(&self) -> f64 {
        min(&self.e2_trials_reward_per_min)
    }

    /// Whether E1's learned table had no more contacts than the hand-written one.
    pub fn e1_ok(&self) -> bool {
        self.e1_learned_per_min <= self.e1_hand_per_min
    }
}

/// The learning figures of run seed `seed` with settings `set` (their seed is ignored).
pub fn learning_row(arenas: &Arenas, set: &Settings, seed: u64) -> Result<LearningRow, LabError> {
    let part = |p: Part| p.seed(seed);
    let set = set.clone().taught_in(&arenas.follow_training)?;
    let trials = yardstick::TRIALS;
    let (e1, _, y1) = yardstick::measured(
        &arenas.open,
        1,
        set.e1_learn_s,
        180.0,
        part(Part::E1),
        trials,
    )?;
    let (e2, _, y2) = yardstick::measured(
        &arenas.open,
        4,
        set.e2_learn_s,
        60.0,
        part(Part::E2),
        trials,
    )?;
    let arm = Arm {
        scenario: &arenas.follow_training,
        teacher: TeacherKind::Scripted,
        teach_s: set.e3_teach_s,
        stop_at_criterion: false,
        training: Some(set.training),
        config: None,
    };
    let (e3, _) = teach(&arm, set.human, part(Part::E3(0)), None)?;
    let avoid = e1.tables[0];
    let follow = e3.table;
    let mt = with_seed(&arenas.multi_target, part(Part::E4));
    let indices: Vec<u32> = (0..set.trials).collect();
    let trials = multi_target(
        &mt,
        &avoid,
        &follow,
        &indices,
        set.limit_s,
        &Progress::new("E4", indices.len() as u64, true),
    )?;
    let e4 = summarize_e4(&trials, set.limit_s)
        .ok_or_else(|| LabError::Settings("E4 ran no trials".into()))?;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(LearningRow {
        seed,
        e1_learned_per_min: mean(&y1.learned_per_min),
        e1_hand_per_min: mean(&y1.hand_per_min),
        e2_test_reward_per_min: e2.test_reward_per_min,
        e2_trials_reward_per_min: y2.learned_reward_per_min,
        e4_trials: e4.trials,
        e4_learned_unfinished: e4.unfinished,
        e4_learned_mean_s: e4.learned.mean,
        e4_hand_unfinished: e4.hand_unfinished,
        e4_hand_mean_s: e4.hand.as_ref().map_or(f64::NAN, |h| h.mean),
        e4_expert_mean_s: e4.expert.mean,
        e4_learned_causes: e4.learned_causes,
        e4_hand_causes: e4.hand_causes,
    })
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}
