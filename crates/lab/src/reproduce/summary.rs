//! The run's headline numbers as one typed [`Summary`]: it is `summary.json`, the numbers
//! the report quotes, and the lines `teachbots reproduce` and `teachbots merge` print.
//!
//! `summary.json` has every object's keys in alphabetical order (it was first written as an
//! untyped `serde_json::Value`, whose map is sorted). [`Summary::to_json`] keeps that form by
//! going through a `Value`, so the structs below are free to list their fields in reading
//! order, and the file of a run with the same seed stays byte for byte the same.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::ablations::Ablation;
use crate::follow::{FollowTest, TeachResult, TeacherKind};
use crate::multi_target::{CauseCounts, E4Summary, PAPER_TABLE_I, Trial, verdict};
use crate::settings::Settings;
use crate::stats;
use crate::yardstick::{AvoidYardstick, Punishments, Yardsticks};

use super::Shard;

/// Every headline number of a run: `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// The run's seed.
    pub seed: u64,
    /// Whether it was the quick run.
    pub quick: bool,
    /// Durations, trials, seeds, the simulated person and the training target.
    pub settings: Settings,
    /// E1: avoidance, one robot.
    pub e1: E1,
    /// E2: avoidance, four robots.
    pub e2: E2,
    /// E3: following, taught by each teacher.
    pub e3: E3,
    /// E3b: the tone-detector locator (None in shards written before it existed).
    pub e3_tones: Option<E3Tones>,
    /// E4: 4 v 4 capture times (None without trials).
    pub e4: Option<E4>,
    /// E1's and E2's yardstick: the hand-written avoidance table beside the learned ones.
    pub avoid_yardstick: Option<YardstickPair>,
    /// E5: each fix switched off.
    pub e5: Vec<E5>,
}

/// E1's numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E1 {
    /// Collisions per minute in the 3-minute test.
    pub collisions_per_min: f64,
    /// Collisions per minute while learning.
    pub learning_collisions_per_min: f64,
    /// Learning time, s.
    pub learn_s: f64,
}

/// E2's numbers, one per robot.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E2 {
    /// Collisions per minute in the 1-minute test.
    pub collisions_per_min: Vec<f64>,
    /// Reward per minute in the greedy test.
    pub test_reward_per_min: Vec<f64>,
    /// Cumulative reward at the end of learning.
    pub final_reward: Vec<i64>,
}

/// One value per E3 teacher.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PerTeacher<T> {
    /// The scripted expert.
    pub scripted: T,
    /// The simulated human.
    pub simulated_human: T,
    /// Nobody (the roulette wheel alone).
    pub none: T,
}

impl<T> PerTeacher<T> {
    fn of(f: impl Fn(TeacherKind) -> T) -> Self {
        PerTeacher {
            scripted: f(TeacherKind::Scripted),
            simulated_human: f(TeacherKind::SimulatedHuman),
            none: f(TeacherKind::None),
        }
    }

    /// The value for `k` (a person is none of the three: None).
    pub fn get(&self, k: TeacherKind) -> Option<&T> {
        match k {
            TeacherKind::Scripted => Some(&self.scripted),
            TeacherKind::SimulatedHuman => Some(&self.simulated_human),
            TeacherKind::None => Some(&self.none),
            TeacherKind::Person => None,
        }
    }
}

/// E3's numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E3 {
    /// Seconds of teaching until the greedy policy equalled the expert's in all 9 states.
    pub criterion_seconds: PerTeacher<Option<f64>>,
    /// The 2-minute test with each teacher's table.
    pub test: PerTeacher<Option<FollowTest>>,
    /// Follow states met while taught (of 9; None for a teacher the shard lacks).
    pub states_met: PerTeacher<Option<usize>>,
}

/// E3b's numbers: the tone-detector robot taught by the simulated human.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E3Tones {
    /// The teacher.
    pub teacher: TeacherKind,
    /// Teaching time, s.
    pub teach_s: f64,
    /// Seconds until the criterion.
    pub criterion_seconds: Option<f64>,
    /// States whose greedy action is the expert's at the end.
    pub like_expert: usize,
    /// States met (of 9).
    pub states_met: usize,
    /// The 2-minute test.
    pub test: Option<FollowTest>,
}

/// Mean, median and 95 % CI of capture times, and the unfinished trials.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Times {
    /// Mean, s.
    pub mean_s: f64,
    /// Median, s.
    pub median_s: f64,
    /// 95 % CI of the mean, s.
    pub ci95_s: [f64; 2],
    /// Trials not finished within the limit.
    pub unfinished: usize,
}

/// The hand-written tables' capture times.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HandTimes {
    /// Mean, s.
    pub mean_s: f64,
    /// Median, s.
    pub median_s: f64,
    /// 95 % CI of the mean, s.
    pub ci95_s: [f64; 2],
    /// Trials not finished within the limit.
    pub unfinished: usize,
    /// The unfinished trials by cause.
    pub causes: CauseCounts,
}

/// E4's numbers: the learned chasers' capture times beside the expert's, the hand-written
/// tables' and the paper's.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E4 {
    /// Trials run.
    pub trials: usize,
    /// Trials the learned chasers did not finish.
    pub unfinished: usize,
    /// The time limit of a trial, s.
    pub limit_s: f64,
    /// Mean capture time, s (unfinished trials at the limit).
    pub mean_s: f64,
    /// Median, s.
    pub median_s: f64,
    /// Shortest, s.
    pub min_s: f64,
    /// Longest, s.
    pub max_s: f64,
    /// 95 % CI of the mean, s.
    pub ci95_s: [f64; 2],
    /// Learned ÷ expert mean.
    pub expert_ratio: f64,
    /// The expert controller on the same placements.
    pub expert: Times,
    /// The hand-written tables on the same placements.
    pub hand_tables: Option<HandTimes>,
    /// Learned ÷ hand-written mean.
    pub hand_ratio: Option<f64>,
    /// The learned chasers' unfinished trials by cause.
    pub causes: CauseCounts,
    /// The first six trials' times (None: unfinished), beside Table I.
    pub first_six_s: Vec<Option<f64>>,
    /// The paper's Table I, s.
    pub paper_table_i_s: [f64; 6],
    /// The verdict against Table I, one sentence.
    pub verdict: String,
}

/// Mean and 95 % CI of one E5 arm.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MeanCi {
    /// Mean.
    pub mean: f64,
    /// 95 % bootstrap CI of the mean.
    pub ci95: [f64; 2],
}

/// One E5 comparison.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct E5 {
    /// The fix.
    pub fix: String,
    /// What is measured.
    pub measure: String,
    /// With the fix.
    pub with_fix: Option<MeanCi>,
    /// Without it.
    pub without: Option<MeanCi>,
}

/// E1's and E2's yardsticks.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct YardstickPair {
    /// E1: one robot.
    pub e1: Yardstick,
    /// E2: four robots.
    pub e2: Yardstick,
}

/// The hand-written avoidance table beside the learned ones, and the punishments by cause.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Yardstick {
    /// Test trials per table.
    pub trials: u32,
    /// Seconds of each test.
    pub test_s: f64,
    /// Contacts per minute in the report's test, per robot: learned.
    pub learned_test_contacts_per_min: Vec<f64>,
    /// The same, hand-written.
    pub hand_test_contacts_per_min: Vec<f64>,
    /// Contacts per minute over all trials, per robot: learned.
    pub learned_contacts_per_min: Vec<f64>,
    /// The same, hand-written.
    pub hand_contacts_per_min: Vec<f64>,
    /// Reward per minute in the tests, per robot: learned.
    pub learned_test_reward_per_min: Vec<f64>,
    /// The same, hand-written.
    pub hand_test_reward_per_min: Vec<f64>,
    /// Punishments and rewards while learning, all robots.
    pub punishments: PunishmentSums,
    /// Reward per minute of learning, per robot.
    pub reward_per_min: Vec<Vec<i64>>,
}

/// [`Punishments`] summed over the robots.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[allow(missing_docs)] // each is the sum of the `Punishments` field of the same name
pub struct PunishmentSums {
    pub turn_in_open: u32,
    pub front_static: u32,
    pub front_robot: u32,
    pub front_robot_after_forward: u32,
    pub front_unseen: u32,
    pub front_after_turn: u32,
    pub explored_punished: u32,
    pub tied_punished: u32,
    pub front_after_forward_blocked: u32,
    /// The sum of [`Punishments::rewards`].
    pub rewarded: u32,
    pub explored: u32,
    pub positive: u32,
}

impl Summary {
    /// The summary of a set of shards: E1–E3 and E5 from the first, E4 from `trials` (all
    /// shards' trials in index order) and `e4`, their statistics.
    pub fn of(first: &Shard, trials: &[Trial], e4: Option<&E4Summary>) -> Self {
        let set = &first.settings;
        Summary {
            seed: set.seed,
            quick: first.quick,
            settings: set.clone(),
            e1: E1 {
                collisions_per_min: first.e1.collisions_per_min[0],
                learning_collisions_per_min: first.e1.learning_collisions_per_min[0],
                learn_s: first.e1.learn_s,
            },
            e2: E2 {
                collisions_per_min: first.e2.collisions_per_min.clone(),
                test_reward_per_min: first.e2.test_reward_per_min.clone(),
                final_reward: first
                    .e2
                    .rewards
                    .iter()
                    .map(|r| r.points.last().map(|p| p.1).unwrap_or(0))
                    .collect(),
            },
            e3: E3::of(&first.e3),
            e3_tones: first.e3_tones.as_ref().map(|r| E3Tones {
                teacher: r.teacher,
                teach_s: r.teach_s,
                criterion_seconds: r.criterion_s,
                like_expert: r.like_expert,
                states_met: r.states_met,
                test: r.test.clone(),
            }),
            e4: e4.map(|s| E4::of(s, trials, set.limit_s)),
            avoid_yardstick: first.yardstick.as_ref().map(YardstickPair::of),
            e5: first.e5.iter().map(E5::of).collect(),
        }
    }

    /// `summary.json`: pretty-printed, every object's keys in alphabetical order.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(&serde_json::to_value(self)?)
    }

    /// The lines printed after a run: E3's criterion times and the paper's Table I beside
    /// ours.
    pub fn headlines(&self) -> String {
        let secs = |v: Option<f64>| {
            v.map(|x| format!("{x:.1} s"))
                .unwrap_or_else(|| "not reached".into())
        };
        let mut o = String::new();
        let _ = writeln!(
            o,
            "E3 follow criterion (greedy policy = expert's in all 9 states):"
        );
        for k in TeacherKind::ALL {
            let v = self.e3.criterion_seconds.get(k).copied().flatten();
            let _ = writeln!(o, "  {:<16} {}", k.name(), secs(v));
        }
        if let Some(e4) = &self.e4 {
            let _ = writeln!(
                o,
                "E4 time to capture all four targets (paper's Table I beside ours):"
            );
            let _ = writeln!(o, "  {:<10} {:>8} {:>12}", "iteration", "paper", "ours");
            for (i, p) in e4.paper_table_i_s.iter().enumerate() {
                let ours = e4.first_six_s.get(i).copied().flatten();
                // `{p:?}`: 62.0 as "62.0", as summary.json writes it.
                let _ = writeln!(
                    o,
                    "  {:<10} {:>8} {:>12}",
                    i + 1,
                    format!("{p:?} s"),
                    secs(ours)
                );
            }
            let _ = writeln!(
                o,
                "  {} trials: mean {}, median {}, min {}, max {}, 95 % CI [{:.1}, {:.1}] s, {} unfinished; learned/expert {:.2}",
                e4.trials,
                secs(Some(e4.mean_s)),
                secs(Some(e4.median_s)),
                secs(Some(e4.min_s)),
                secs(Some(e4.max_s)),
                e4.ci95_s[0],
                e4.ci95_s[1],
                e4.unfinished,
                e4.expert_ratio
            );
        }
        o
    }
}

impl E3 {
    fn of(e3: &[TeachResult]) -> Self {
        let find = |k: TeacherKind| e3.iter().find(|r| r.teacher == k);
        E3 {
            criterion_seconds: PerTeacher::of(|k| find(k).and_then(|r| r.criterion_s)),
            test: PerTeacher::of(|k| find(k).and_then(|r| r.test.clone())),
            states_met: PerTeacher::of(|k| find(k).map(|r| r.states_met)),
        }
    }
}

impl E4 {
    fn of(s: &E4Summary, trials: &[Trial], limit_s: f64) -> Self {
        let times = |x: &stats::Summary, unfinished| Times {
            mean_s: x.mean,
            median_s: x.median,
            ci95_s: x.ci95,
            unfinished,
        };
        E4 {
            trials: s.trials,
            unfinished: s.unfinished,
            limit_s,
            mean_s: s.learned.mean,
            median_s: s.learned.median,
            min_s: s.learned.min,
            max_s: s.learned.max,
            ci95_s: s.learned.ci95,
            expert_ratio: s.expert_ratio,
            expert: times(&s.expert, s.expert_unfinished),
            hand_tables: s.hand.as_ref().map(|h| HandTimes {
                mean_s: h.mean,
                median_s: h.median,
                ci95_s: h.ci95,
                unfinished: s.hand_unfinished,
                causes: s.hand_causes,
            }),
            hand_ratio: s.hand.as_ref().map(|h| s.learned.mean / h.mean),
            causes: s.learned_causes,
            first_six_s: trials.iter().take(6).map(|t| t.learned_s).collect(),
            paper_table_i_s: PAPER_TABLE_I,
            verdict: verdict(s),
        }
    }
}

impl E5 {
    fn of(a: &Ablation) -> Self {
        let m = |s: &Option<stats::Summary>| {
            s.as_ref().map(|s| MeanCi {
                mean: s.mean,
                ci95: s.ci95,
            })
        };
        E5 {
            fix: a.fix.clone(),
            measure: a.measure.clone(),
            with_fix: m(&a.with_summary),
            without: m(&a.without_summary),
        }
    }
}

impl YardstickPair {
    fn of(y: &Yardsticks) -> Self {
        YardstickPair {
            e1: Yardstick::of(&y.e1),
            e2: Yardstick::of(&y.e2),
        }
    }
}

impl Yardstick {
    fn of(a: &AvoidYardstick) -> Self {
        let p = &a.punishments;
        let sum = |f: fn(&Punishments) -> u32| p.iter().map(f).sum();
        Yardstick {
            trials: a.trials,
            test_s: a.test_s,
            learned_test_contacts_per_min: a.learned_test_per_min.clone(),
            hand_test_contacts_per_min: a.hand_test_per_min.clone(),
            learned_contacts_per_min: a.learned_per_min.clone(),
            hand_contacts_per_min: a.hand_per_min.clone(),
            learned_test_reward_per_min: a.learned_reward_per_min.clone(),
            hand_test_reward_per_min: a.hand_reward_per_min.clone(),
            punishments: PunishmentSums {
                turn_in_open: sum(|x| x.turn_in_open),
                front_static: sum(|x| x.front_static),
                front_robot: sum(|x| x.front_robot),
                front_robot_after_forward: sum(|x| x.front_robot_after_forward),
                front_unseen: sum(|x| x.front_unseen),
                front_after_turn: sum(|x| x.front_after_turn),
                explored_punished: sum(|x| x.explored_punished),
                tied_punished: sum(|x| x.tied_punished),
                front_after_forward_blocked: sum(|x| x.front_after_forward_blocked),
                rewarded: sum(|x| x.rewards),
                explored: sum(|x| x.explored),
                positive: sum(|x| x.positive),
            },
            reward_per_min: a.reward_per_min.clone(),
        }
    }
}
