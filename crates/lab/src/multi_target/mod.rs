//! E4: multi-target tracking, 4 v 4 (paper Table I): time to capture all four targets over
//! many random placements, learned chasers beside the expert controller.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use teachbots_brain::{AvoidTable, FollowTable};
use teachbots_sim::{Kind, Scenario, SimError, Until, World, tables};

use crate::expert::ExpertChaser;
use crate::stats::{Summary, summarize};

mod causes;
mod verdict;
use causes::Watch;
pub use causes::{Cause, CauseCounts};
pub use verdict::{PAPER_TABLE_I, markdown as e4_markdown, verdict};

/// Who chases in E4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Chasers {
    /// The brain with the learned tables.
    Learned,
    /// The hand-written expert controller: steers proportionally to `cos φ` and drives by the
    /// measured distance, using the same receivers (the brain still does the capturing).
    Expert,
}

/// One E4 trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Trial index (placement).
    pub index: u32,
    /// Capture time of the learned chasers, s (None: unfinished within the limit).
    pub learned_s: Option<f64>,
    /// Capture time of the expert controller on the same placement.
    pub expert_s: Option<f64>,
    /// Distinct targets captured by the learned chasers.
    pub learned_captured: usize,
    /// Capture time with the hand-written tables (`builtin:hand` avoidance for every robot,
    /// `builtin:expert` follow) on the same placement.
    #[serde(default)]
    pub hand_s: Option<f64>,
    /// Why the learned chasers' trial did not finish (None when it did).
    #[serde(default)]
    pub learned_cause: Option<Cause>,
    /// Why the hand-written tables' trial did not finish (None when it did).
    #[serde(default)]
    pub hand_cause: Option<Cause>,
}

/// Run E4 trials `indices` (parallel over trials): on each placement the learned tables, the
/// hand-written tables and the expert controller.
pub fn multi_target(
    s: &Scenario,
    avoid: &AvoidTable,
    follow: &FollowTable,
    indices: &[u32],
    limit_s: f64,
    progress: &crate::progress::Progress,
) -> Result<Vec<Trial>, SimError> {
    let with_tables = |avoid: &AvoidTable, follow: &FollowTable| {
        let mut base = s.clone();
        for r in &mut base.robots {
            r.avoid = *avoid;
            if r.kind == Kind::Chaser {
                r.follow = *follow;
            }
        }
        base
    };
    let learned = with_tables(avoid, follow);
    let hand = with_tables(&tables::hand_avoid_table(), &tables::expert_follow_table());
    // Built once, so that a scenario no world can be built from is refused here with its
    // own error; each worker thread clones them (sharing their fixed parts).
    let (learned, hand) = (World::new(&learned)?, World::new(&hand)?);
    let out: Result<Vec<Trial>, SimError> = indices
        .par_iter()
        .map_init(
            || (learned.clone(), hand.clone(), learned.clone()),
            |(wl, wh, we), &i| {
                let learned = capture_run(wl, i, limit_s, Chasers::Learned)?;
                let hand = capture_run(wh, i, limit_s, Chasers::Learned)?;
                let expert = capture_run(we, i, limit_s, Chasers::Expert)?;
                progress.inc(1);
                Ok(Trial {
                    index: i,
                    learned_s: learned.time_s,
                    expert_s: expert.time_s,
                    learned_captured: learned.captured,
                    hand_s: hand.time_s,
                    learned_cause: learned.cause,
                    hand_cause: hand.cause,
                })
            },
        )
        .collect();
    let mut v = out?;
    v.sort_by_key(|t| t.index);
    Ok(v)
}

/// The outcome of one trial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The time every target was captured, s (None: unfinished within the limit).
    pub time_s: Option<f64>,
    /// Distinct targets captured.
    pub captured: usize,
    /// Why it did not finish (None when it did).
    pub cause: Option<Cause>,
}

/// One trial.
pub fn capture_run(
    w: &mut World,
    trial: u32,
    limit_s: f64,
    who: Chasers,
) -> Result<Outcome, SimError> {
    if who == Chasers::Expert {
        ExpertChaser::install(w)?;
    }
    w.reset_trial(trial)?;
    let mut watch = Watch::new(w);
    w.run(Until::Finished(limit_s), &mut watch)?;
    let done = w.all_captured();
    let mut targets: Vec<u8> = w.captures().iter().map(|c| c.target).collect();
    targets.sort_unstable();
    targets.dedup();
    Ok(Outcome {
        time_s: done.then(|| w.time_ms() as f64 / 1000.0),
        captured: targets.len(),
        cause: (!done).then(|| watch.cause(w)),
    })
}

/// E4 headline numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E4Summary {
    /// Trials run.
    pub trials: usize,
    /// Trials not finished within the limit (counted at the limit in the statistics).
    pub unfinished: usize,
    /// Learned chasers: capture time statistics, unfinished trials counted at the limit.
    pub learned: Summary,
    /// The expert controller, same placements.
    pub expert: Summary,
    /// Trials the expert did not finish.
    pub expert_unfinished: usize,
    /// Learned ÷ expert mean capture time.
    pub expert_ratio: f64,
    /// The hand-written tables, same placements (None for trials run before they were).
    pub hand: Option<Summary>,
    /// Trials the hand-written tables did not finish.
    pub hand_unfinished: usize,
    /// The learned tables' unfinished trials by cause.
    pub learned_causes: CauseCounts,
    /// The hand-written tables' unfinished trials by cause.
    pub hand_causes: CauseCounts,
}

/// Summarise E4 trials (unfinished trials count at the limit and are reported).
pub fn summarize_e4(trials: &[Trial], limit_s: f64) -> Option<E4Summary> {
    let times = |f: fn(&Trial) -> Option<f64>| -> Vec<f64> {
        trials.iter().map(|t| f(t).unwrap_or(limit_s)).collect()
    };
    let learned = summarize(&times(|t| t.learned_s))?;
    let expert = summarize(&times(|t| t.expert_s))?;
    // Trials written before the hand-written arm existed have no hand time and no cause.
    let hand_run = trials
        .iter()
        .all(|t| t.hand_s.is_some() || t.hand_cause.is_some());
    let hand = hand_run.then(|| summarize(&times(|t| t.hand_s))).flatten();
    Some(E4Summary {
        trials: trials.len(),
        unfinished: trials.iter().filter(|t| t.learned_s.is_none()).count(),
        expert_unfinished: trials.iter().filter(|t| t.expert_s.is_none()).count(),
        expert_ratio: learned.mean / expert.mean,
        hand_unfinished: if hand_run {
            trials.iter().filter(|t| t.hand_s.is_none()).count()
        } else {
            0
        },
        learned_causes: CauseCounts::of(trials.iter().filter_map(|t| t.learned_cause)),
        hand_causes: CauseCounts::of(trials.iter().filter_map(|t| t.hand_cause)),
        learned,
        expert,
        hand,
    })
}
