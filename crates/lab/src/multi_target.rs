//! E4: multi-target tracking, 4 v 4 (paper Table I): time to capture all four targets over
//! many random placements, learned chasers beside the expert controller.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use teachbots_brain::{AvoidTable, FollowTable};
use teachbots_sim::{Kind, Scenario, SimError, StepHooks, World};

use crate::expert::ExpertChaser;
use crate::stats::{Summary, summarize};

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
    /// Targets captured by the learned chasers.
    pub learned_captured: usize,
}

/// Run E4 trials `indices` (parallel over trials).
pub fn multi_target(
    s: &Scenario,
    avoid: &AvoidTable,
    follow: &FollowTable,
    indices: &[u32],
    limit_s: f64,
    progress: &crate::progress::Progress,
) -> Result<Vec<Trial>, SimError> {
    let mut base = s.clone();
    for r in &mut base.robots {
        r.avoid = *avoid;
        if r.kind == Kind::Chaser {
            r.follow = *follow;
        }
    }
    let out: Result<Vec<Trial>, SimError> = indices
        .par_iter()
        .map_init(
            || (World::new(&base), World::new(&base)),
            |(wl, we), &i| {
                let (Ok(wl), Ok(we)) = (wl.as_mut(), we.as_mut()) else {
                    return Err(SimError::NotAChaser(usize::MAX));
                };
                let learned = capture_run(wl, i, limit_s, Chasers::Learned)?;
                let expert = capture_run(we, i, limit_s, Chasers::Expert)?;
                progress.inc(1);
                Ok(Trial {
                    index: i,
                    learned_s: learned.0,
                    expert_s: expert.0,
                    learned_captured: learned.1,
                })
            },
        )
        .collect();
    let mut v = out?;
    v.sort_by_key(|t| t.index);
    Ok(v)
}

/// One trial; (capture time, targets captured).
pub fn capture_run(
    w: &mut World,
    trial: u32,
    limit_s: f64,
    who: Chasers,
) -> Result<(Option<f64>, usize), SimError> {
    if who == Chasers::Expert {
        ExpertChaser::install(w)?;
    }
    w.reset_trial(trial)?;
    let limit_ms = (limit_s * 1000.0) as u64;
    let max_steps = limit_ms.div_ceil(u64::from(w.step_ms()));
    w.run_with(&mut AllCaptured, max_steps)?;
    let done = w.all_captured().then(|| w.time_ms() as f64 / 1000.0);
    Ok((done, w.captures().len()))
}

/// A trial ends when every target is captured.
struct AllCaptured;

impl StepHooks for AllCaptured {
    fn finished(&self, w: &World) -> bool {
        w.all_captured()
    }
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
}

/// Summarise E4 trials (unfinished trials count at the limit and are reported).
pub fn summarize_e4(trials: &[Trial], limit_s: f64) -> Option<E4Summary> {
    let l: Vec<f64> = trials
        .iter()
        .map(|t| t.learned_s.unwrap_or(limit_s))
        .collect();
    let e: Vec<f64> = trials
        .iter()
        .map(|t| t.expert_s.unwrap_or(limit_s))
        .collect();
    let learned = summarize(&l)?;
    let expert = summarize(&e)?;
    Some(E4Summary {
        trials: trials.len(),
        unfinished: trials.iter().filter(|t| t.learned_s.is_none()).count(),
        expert_unfinished: trials.iter().filter(|t| t.expert_s.is_none()).count(),
        expert_ratio: learned.mean / expert.mean,
        learned,
        expert,
    })
}
