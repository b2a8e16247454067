//! The paper's experiments E1–E5 (SPEC §3), each a function from settings to a serialisable
//! result. Figures and files are written by [`crate::reproduce`].
//!
//! Every random stream is derived from the run's seed and the experiment, teacher, seed index
//! or trial index, so any piece can be re-run alone and shards can be merged exactly.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use teachbots_brain::{
    AvoidTable, Behaviour, FollowReward, FollowRule, FollowTable, MotorCommand, NO_ID, SensorModel,
    locator,
};
use teachbots_sim::{Kind, Scenario, SimError, World};

use crate::loops::{
    self, RewardRecord, TargetDrive, TargetDriver, initial_follow, states_like_expert,
};
use crate::stats::{Summary, summarize};
use crate::teacher::{HumanParams, Nobody, Scripted, SimulatedHuman, Teacher};

/// The most E4 trials a run takes (`--trials`, and `settings.trials` of a shard file): a
/// million trials is hours of work on one machine, a larger count is a typing slip or an
/// edited file.
pub const MAX_TRIALS: u32 = 1_000_000;

/// The knobs of a run. `quick` shortens every phase (for CI and a first look).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Settings {
    /// The run's seed.
    pub seed: u64,
    /// E4 trials.
    pub trials: u32,
    /// E4 time limit per trial, s.
    pub limit_s: f64,
    /// E1 learning time, s.
    pub e1_learn_s: f64,
    /// E2 learning time, s.
    pub e2_learn_s: f64,
    /// E3 teaching time, s.
    pub e3_teach_s: f64,
    /// E3b (the real robot's tone-detector locator, paper Fig. 15) teaching time, s.
    #[serde(default = "default_e3_tones_teach_s")]
    pub e3_tones_teach_s: f64,
    /// E5 seeds per arm.
    pub e5_seeds: u32,
    /// E5 long-teaching time (excess rule vs plain cap, teacher vs none), s.
    pub e5_long_s: f64,
    /// The simulated human (`reproduce` takes it from follow-training's `[teacher]`).
    pub human: HumanParams,
    /// How the training target moves in follow-training (`reproduce` takes it from
    /// follow-training's `[training]`).
    pub drive: TargetDrive,
}

impl Settings {
    /// The full run: the paper's durations.
    pub fn full(seed: u64) -> Self {
        Self {
            seed,
            trials: 1000,
            limit_s: 300.0,
            e1_learn_s: 600.0,
            e2_learn_s: 960.0,
            e3_teach_s: 600.0,
            e3_tones_teach_s: 900.0,
            e5_seeds: 10,
            e5_long_s: 3600.0,
            human: HumanParams::default(),
            drive: TargetDrive::default(),
        }
    }

    /// These settings with the simulated person and the training target of a scenario's
    /// `[teacher]` and `[training]` (follow-training's, for `reproduce`).
    pub fn taught_in(self, s: &Scenario) -> Self {
        Self {
            human: s.teacher,
            drive: s.training,
            ..self
        }
    }

    /// A quick run: shorter phases, 100 trials, 4 seeds per E5 arm.
    pub fn quick(seed: u64) -> Self {
        Self {
            trials: 100,
            e1_learn_s: 300.0,
            e2_learn_s: 300.0,
            e3_teach_s: 300.0,
            e3_tones_teach_s: 300.0,
            e5_seeds: 4,
            e5_long_s: 900.0,
            ..Self::full(seed)
        }
    }
}

fn default_e3_tones_teach_s() -> f64 {
    900.0
}

/// `follow-training` with the real robot's locator: three tone detectors and an averaged
/// magnitude (`model = "tones"`, the calibration in the file's `[brain.sense.tones]`).
pub fn follow_training_tones() -> Result<Scenario, teachbots_sim::ScenarioError> {
    let file = "follow-training-tones.toml";
    let s = Scenario::from_toml(&follow_training_tones_text(), file, None)?;
    match s.brain.sense.model {
        teachbots_brain::SensorModel::Tones(_) => Ok(s),
        teachbots_brain::SensorModel::Pair(_) => Err(teachbots_sim::ScenarioError::Invalid {
            file: file.into(),
            line: 0,
            field: "brain.sense.model".into(),
            message: "the built-in follow-training no longer has the line `model = \"pair\" ` to switch to the tone model".into(),
        }),
    }
}

/// The text of [`follow_training_tones`]: the built-in with the sensor model switched.
pub fn follow_training_tones_text() -> String {
    let base = Scenario::builtin_text("follow-training").unwrap_or_default();
    base.replacen("model = \"pair\" ", "model = \"tones\"", 1)
        .replacen(
            "name = \"follow-training\"",
            "name = \"follow-training-tones\"",
            1,
        )
}

fn sub_seed(seed: u64, a: u32, b: u32) -> u32 {
    let mut x = seed ^ (u64::from(a) << 32) ^ u64::from(b).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    (x as u32) | 1
}

fn with_seed(s: &Scenario, seed: u32) -> Scenario {
    let mut s = s.clone();
    s.seed = u64::from(seed);
    s
}

/// A finished test run: the world at its end (for the track figure) and its figures.
#[derive(Clone, Debug)]
pub struct Track {
    /// The world after the test (trails in it).
    pub world: World,
}

// ---------------------------------------------------------------- E1, E2: avoidance

/// E1/E2 result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AvoidResult {
    /// Robots that learned.
    pub robots: usize,
    /// Learning time, s.
    pub learn_s: f64,
    /// Test time, s.
    pub test_s: f64,
    /// Collisions per minute during the test, per robot.
    pub collisions_per_min: Vec<f64>,
    /// Collisions per minute during learning, per robot.
    pub learning_collisions_per_min: Vec<f64>,
    /// Reward records during learning.
    pub rewards: Vec<RewardRecord>,
    /// The learned tables (rows), per robot.
    pub tables: Vec<Vec<[u8; 3]>>,
}

/// Learn avoidance in `open` with the first `robots` robots, then test for `test_s`.
pub fn avoidance(
    open: &Scenario,
    robots: usize,
    learn_s: f64,
    test_s: f64,
    seed: u32,
) -> Result<(AvoidResult, Track), SimError> {
    let mut s = with_seed(open, seed);
    s.robots.truncate(robots);
    let mut w = World::new(&s)?;
    let learners: Vec<usize> = (0..s.robots.len()).collect();
    let run = loops::train_avoidance(&mut w, &learners, learn_s, seed)?;
    let per_min = |c: u32, secs: f64| f64::from(c) * 60.0 / secs.max(1e-9);
    let learning_collisions_per_min = run.contacts.iter().map(|&c| per_min(c, learn_s)).collect();
    // Test: a fresh start from the same poses, tables learned, nothing learning.
    w.reset_trial(1)?;
    let steps = (test_s * 1000.0 / f64::from(w.step_ms())).round() as u64;
    for _ in 0..steps {
        w.step();
    }
    let collisions_per_min = learners
        .iter()
        .map(|&i| per_min(w.robots()[i].contacts(), test_s))
        .collect();
    Ok((
        AvoidResult {
            robots: learners.len(),
            learn_s,
            test_s,
            collisions_per_min,
            learning_collisions_per_min,
            rewards: run.rewards,
            tables: run
                .tables
                .iter()
                .map(|(_, t)| *t.rows())
                .map(|r| r.to_vec())
                .collect(),
        },
        Track { world: w },
    ))
}

// ---------------------------------------------------------------- E3: follow with a teacher

/// Which teacher.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TeacherKind {
    /// The scripted expert.
    Scripted,
    /// The simulated human.
    SimulatedHuman,
    /// Nobody (self-learning).
    None,
}

impl TeacherKind {
    /// All three, in report order.
    pub const ALL: [TeacherKind; 3] = [Self::Scripted, Self::SimulatedHuman, Self::None];

    /// The name used in files (`scripted`, `simulated_human`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Scripted => "scripted",
            Self::SimulatedHuman => "simulated_human",
            Self::None => "none",
        }
    }

    fn make(self, human: HumanParams, seed: u32) -> Box<dyn Teacher> {
        match self {
            Self::Scripted => Box::new(Scripted),
            Self::SimulatedHuman => Box::new(SimulatedHuman::new(human, seed)),
            Self::None => Box::new(Nobody),
        }
    }
}

/// One teaching session and its test.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TeachResult {
    /// Teacher.
    pub teacher: TeacherKind,
    /// Teaching time, s.
    pub teach_s: f64,
    /// Seconds until the greedy follow policy equalled the expert's in all 9 states.
    pub criterion_s: Option<f64>,
    /// States met out of 9.
    pub states_met: usize,
    /// Which states were met (row indices).
    pub met: Vec<u8>,
    /// Seconds until all 9 had been met.
    pub all_met_s: Option<f64>,
    /// States whose greedy action is the expert's at the end.
    pub like_expert: usize,
    /// Of the four double-error states, how many have the expert's greedy action.
    pub double_error_like_expert: usize,
    /// States with two or more actions tied at the highest value.
    pub tied_states: usize,
    /// Follow-state changes per stop (in the second after each stop command).
    pub flips_per_stop: f64,
    /// Punishments of the expert action, per minute of following.
    pub false_punishments_per_min: f64,
    /// Follow-state changes per minute of following.
    #[serde(default)]
    pub state_flips_per_min: f64,
    /// The learned follow table.
    pub table: Vec<[u8; 4]>,
    /// Learning curve: (s, states like the expert).
    pub curve: Vec<(f64, usize)>,
    /// The 2-minute test (E3 only).
    pub test: Option<FollowTest>,
}

/// The follow test: the taught chaser follows a wandering target.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FollowTest {
    /// Test time, s.
    pub seconds: f64,
    /// Share of the time the chaser was in the goal state, %.
    pub goal_pct: f64,
    /// Share of the time the target was in view, %.
    pub in_view_pct: f64,
    /// Mean distance from each chaser trail point to the nearest target trail point, cm.
    pub mean_gap_cm: f64,
}

/// A teaching arm: scenario (with any brain change), teacher, time.
pub struct Arm<'a> {
    /// The scenario (follow-training, or a variant).
    pub scenario: &'a Scenario,
    /// Teacher.
    pub teacher: TeacherKind,
    /// Teaching time, s.
    pub teach_s: f64,
    /// Stop when the criterion is met.
    pub stop_at_criterion: bool,
    /// Drive the target with the training pattern.
    pub drive: Option<TargetDrive>,
    /// Run the brains with this configuration instead of the scenario's (an E5 switch); the
    /// world and the training target stay the scenario's, so every arm meets the same ones.
    pub config: Option<teachbots_brain::Config>,
}

/// Teach one chaser (and test it for `test_s` if given).
pub fn teach(
    arm: &Arm<'_>,
    human: HumanParams,
    seed: u32,
    test_s: Option<f64>,
) -> Result<(TeachResult, Option<Track>), SimError> {
    let s = with_seed(arm.scenario, seed);
    let mut w = World::new(&s)?;
    if let Some(cfg) = arm.config {
        w.set_config(cfg);
    }
    let chaser = loops::first_of(&w, Kind::Chaser).ok_or(SimError::NotAChaser(0))?;
    let target = loops::first_of(&w, Kind::Target);
    let mut teacher = arm.teacher.make(human, seed);
    let driver = match (arm.drive, target) {
        (Some(d), Some(t)) => Some((t, TargetDriver::new(d, seed))),
        _ => None,
    };
    let run = loops::teach_follow(
        &mut w,
        chaser,
        initial_follow(seed),
        teacher.as_mut(),
        arm.teach_s,
        arm.stop_at_criterion,
        driver,
    )?;
    let t = run.table;
    let follow_min = run.follow_steps as f64 * f64::from(w.step_ms()) / 60_000.0;
    let mut result = TeachResult {
        teacher: arm.teacher,
        teach_s: arm.teach_s,
        criterion_s: run.criterion_s,
        states_met: run.met.iter().filter(|&&m| m).count(),
        met: (0..9).filter(|&i| run.met[i as usize]).collect(),
        all_met_s: run.all_met_s,
        like_expert: states_like_expert(&t),
        double_error_like_expert: [0, 2, 6, 8]
            .iter()
            .filter(|&&s| {
                t.greedy(s)
                    == teachbots_brain::FollowState::from_index(s)
                        .expert_action()
                        .index()
            })
            .count(),
        tied_states: (0..9).filter(|&s| t.ties_at_max(s) >= 2).count(),
        flips_per_stop: if run.stops == 0 {
            0.0
        } else {
            run.flips_after_stop as f64 / run.stops as f64
        },
        false_punishments_per_min: if follow_min > 0.0 {
            run.false_punishments as f64 / follow_min
        } else {
            0.0
        },
        state_flips_per_min: if follow_min > 0.0 {
            run.state_flips as f64 / follow_min
        } else {
            0.0
        },
        table: t.rows().to_vec(),
        curve: run.curve,
        test: None,
    };
    let track = match test_s {
        Some(secs) => {
            let mut tested = s.clone();
            if let Some(cfg) = arm.config {
                tested.brain = cfg;
            }
            let (test, world) = follow_test(&tested, chaser, &t, secs)?;
            result.test = Some(test);
            Some(Track { world })
        }
        None => None,
    };
    Ok((result, track))
}

/// Test a follow table: the chaser follows the scenario's target for `secs` (the target on its
/// own avoidance), from the scenario's start.
pub fn follow_test(
    s: &Scenario,
    chaser: usize,
    table: &FollowTable,
    secs: f64,
) -> Result<(FollowTest, World), SimError> {
    let mut w = World::new(s)?;
    let avoid = *w.robots()[chaser].avoid_table();
    w.set_tables(chaser, avoid, Some(*table))?;
    let steps = (secs * 1000.0 / f64::from(w.step_ms())).round() as u64;
    let (mut goal, mut view) = (0_u64, 0_u64);
    for _ in 0..steps {
        w.step();
        if let Some(o) = w.robots()[chaser].output() {
            if o.report.behaviour == Behaviour::Follow {
                view += 1;
                if o.report.state == 4 {
                    goal += 1;
                }
            }
        }
    }
    let target = loops::first_of(&w, Kind::Target);
    let gap = target.map(|t| mean_gap(&w, chaser, t)).unwrap_or(f64::NAN);
    let n = steps.max(1) as f64;
    Ok((
        FollowTest {
            seconds: secs,
            goal_pct: 100.0 * goal as f64 / n,
            in_view_pct: 100.0 * view as f64 / n,
            mean_gap_cm: gap,
        },
        w,
    ))
}

/// Mean distance from each point of robot `a`'s trail to the nearest point of robot `b`'s.
fn mean_gap(w: &World, a: usize, b: usize) -> f64 {
    let pa = w.robots()[a].trail().points();
    let pb = w.robots()[b].trail().points();
    if pa.is_empty() || pb.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = pa
        .iter()
        .map(|p| {
            pb.iter()
                .map(|q| (p.p - q.p).len())
                .fold(f64::MAX, f64::min)
        })
        .sum();
    sum / pa.len() as f64
}

// ---------------------------------------------------------------- E4: multi-target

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
    w.reset_trial(trial)?;
    let limit_ms = (limit_s * 1000.0) as u64;
    let chasers: Vec<usize> = (0..w.robots().len())
        .filter(|&i| w.robots()[i].kind() == Kind::Chaser)
        .collect();
    while w.time_ms() < limit_ms {
        if who == Chasers::Expert {
            for &c in &chasers {
                let cmd = expert_command(w, c);
                w.set_manual(c, cmd)?;
            }
        }
        w.step();
        if w.all_captured() {
            return Ok((Some(w.time_ms() as f64 / 1000.0), w.captures().len()));
        }
    }
    Ok((None, w.captures().len()))
}

/// The hand-written expert: proportional steering on `cos φ × 100`, speed by distance, from
/// the receivers' strengths of the target the brain is locked on to; None (the brain's
/// avoidance) when no target is locked.
pub fn expert_command(w: &World, c: usize) -> Option<MotorCommand> {
    let r = &w.robots()[c];
    let brain = r.chaser()?;
    let lock = brain.locked();
    if lock == NO_ID {
        return None;
    }
    let SensorModel::Pair(cal) = w.config().sense.model else {
        return None;
    };
    let ch = r.raw().ir.channels().iter().find(|ch| ch.carrier == lock)?;
    let fix = locator::locate(ch.strength[0], ch.strength[1], &cal)?;
    let turn = (i32::from(fix.cos100) * 2 / 3).clamp(-60, 60);
    let fwd = ((i32::from(fix.distance) - 14) * 6).clamp(0, 100) * (100 - turn.abs()) / 100;
    let left = (fwd - turn).clamp(-100, 100) as i8;
    let right = (fwd + turn).clamp(-100, 100) as i8;
    Some(MotorCommand { left, right })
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

// ---------------------------------------------------------------- E5: ablations

/// The paper's shaking case, controlled: the chaser drives at a standing target at full speed
/// until its lights say "too close", and the teacher holds stop at once (the right action).
/// Over `stops` repetitions (each from a slightly different start), counts follow-state flips
/// and punishments of the stop action in the two seconds after the stop, while the chaser
/// learns (Algorithm 2, the scenario's reward). Returns (flips per stop, punishments per stop).
pub fn stop_test(base: &Scenario, seed: u32, stops: u32) -> Result<(f64, f64), SimError> {
    use teachbots_brain::{FollowAction, Mode};
    let mut s = with_seed(base, seed);
    s.world.boxes.clear();
    s.world.cylinder.clear();
    s.world.wall.clear();
    s.world.width = s.world.width.max(160.0);
    s.world.height = s.world.height.max(100.0);
    s.placement.random = false;
    let y = s.world.height / 2.0;
    let chaser = s
        .robots
        .iter()
        .position(|r| r.kind == Kind::Chaser)
        .ok_or(SimError::NotAChaser(0))?;
    let target = s
        .robots
        .iter()
        .position(|r| r.kind == Kind::Target)
        .ok_or(SimError::NotAChaser(1))?;
    s.robots[target].pose = Some([110.0, y, 0.0]);
    s.robots[chaser].pose = Some([30.0, y, 0.0]);
    let mut w = World::new(&s)?;
    let (mut flips, mut punished) = (0_u32, 0_u32);
    for k in 0..stops {
        w.reset_trial(k)?;
        w.set_manual(target, Some(MotorCommand::default()))?;
        w.place(
            chaser,
            teachbots_sim::Pose {
                x: 30.0 + f64::from(k % 7) * 0.61,
                y,
                heading: 0.0,
            },
        )?;
        w.set_mode(
            chaser,
            Mode {
                learn_avoid: false,
                learn_follow: true,
            },
        )?;
        w.set_advice(chaser, Some(FollowAction::Forward))?;
        let mut guard = 0;
        loop {
            w.step();
            let o = w.robots()[chaser].output().copied();
            if o.is_some_and(|o| o.report.behaviour == Behaviour::Follow && o.report.state % 3 == 0)
                || guard > 2000
            {
                break;
            }
            guard += 1;
        }
        w.set_advice(chaser, Some(FollowAction::Stop))?;
        let mut last = w.robots()[chaser].output().map(|o| o.report.state);
        for _ in 0..(2000 / w.step_ms()) {
            w.step();
            let Some(o) = w.robots()[chaser].output().copied() else {
                continue;
            };
            if Some(o.report.state) != last {
                flips += 1;
            }
            last = Some(o.report.state);
            if o.report.reward.is_some_and(|r| r < 0) {
                punished += 1;
            }
        }
    }
    let n = f64::from(stops.max(1));
    Ok((f64::from(flips) / n, f64::from(punished) / n))
}

/// One E5 comparison: a measure under the paper's fix and with the fix switched off.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ablation {
    /// The fix.
    pub fix: String,
    /// What is measured.
    pub measure: String,
    /// With the fix: per-seed values.
    pub with_fix: Vec<f64>,
    /// Without it.
    pub without: Vec<f64>,
    /// Summaries (mean, 95 % CI).
    pub with_summary: Option<Summary>,
    /// Summary without.
    pub without_summary: Option<Summary>,
}

fn ablation(fix: &str, measure: &str, with_fix: Vec<f64>, without: Vec<f64>) -> Ablation {
    Ablation {
        fix: fix.into(),
        measure: measure.into(),
        with_summary: summarize(&with_fix),
        without_summary: summarize(&without),
        with_fix,
        without,
    }
}

/// The wrong-button rate of the novice who teaches E5's excess-rule arms.
pub const CARELESS_ERROR_RATE: f64 = 0.4;

/// Run every E5 comparison over `seeds` seeds.
pub fn ablations(
    follow_training: &Scenario,
    open: &Scenario,
    set: &Settings,
) -> Result<Vec<Ablation>, SimError> {
    let seeds: Vec<u32> = (0..set.e5_seeds)
        .map(|k| sub_seed(set.seed, 5, k))
        .collect();
    let run_as = |human: HumanParams,
                  sc: &Scenario,
                  config: Option<teachbots_brain::Config>,
                  teacher: TeacherKind,
                  secs: f64,
                  stop: bool,
                  drive: bool|
     -> Result<Vec<TeachResult>, SimError> {
        seeds
            .par_iter()
            .map(|&sd| {
                let arm = Arm {
                    scenario: sc,
                    teacher,
                    teach_s: secs,
                    stop_at_criterion: stop,
                    drive: drive.then_some(set.drive),
                    config,
                };
                teach(&arm, human, sd, None).map(|r| r.0)
            })
            .collect()
    };
    let run = |sc: &Scenario, teacher: TeacherKind, secs: f64, stop: bool, drive: bool| {
        run_as(set.human, sc, None, teacher, secs, stop, drive)
    };
    // An E5 switch: the same scenario (world, training target), another brain configuration.
    let run_cfg = |cfg: teachbots_brain::Config, teacher: TeacherKind, secs: f64| {
        run_as(
            set.human,
            follow_training,
            Some(cfg),
            teacher,
            secs,
            false,
            true,
        )
    };
    let short = set.e3_teach_s;
    let col =
        |v: &[TeachResult], f: &dyn Fn(&TeachResult) -> f64| v.iter().map(f).collect::<Vec<f64>>();
    let mut out = Vec::new();

    // Schmitt trigger vs single threshold.
    let mut single = follow_training.clone();
    let sense = &mut single.brain.sense;
    sense.angle = sense.angle.without_hysteresis();
    sense.too_close = sense.too_close.without_hysteresis();
    sense.too_far = sense.too_far.without_hysteresis();
    sense.proximity = sense.proximity.without_hysteresis();
    let a = run(follow_training, TeacherKind::Scripted, short, false, true)?;
    let b = run_cfg(single.brain, TeacherKind::Scripted, short)?;
    let stops = |sc: &Scenario| -> Result<Vec<(f64, f64)>, SimError> {
        seeds.par_iter().map(|&sd| stop_test(sc, sd, 20)).collect()
    };
    let (sa, sb) = (stops(follow_training)?, stops(&single)?);
    out.push(ablation(
        "schmitt-trigger",
        "follow-state flips in the 2 s after a sudden stop (per stop)",
        sa.iter().map(|x| x.0).collect(),
        sb.iter().map(|x| x.0).collect(),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "punishments of the (right) stop action after a sudden stop (per stop)",
        sa.iter().map(|x| x.1).collect(),
        sb.iter().map(|x| x.1).collect(),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "follow-state changes per minute of following while taught",
        col(&a, &|r| r.state_flips_per_min),
        col(&b, &|r| r.state_flips_per_min),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "punishments of the expert's action per minute of following while taught",
        col(&a, &|r| r.false_punishments_per_min),
        col(&b, &|r| r.false_punishments_per_min),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "states whose greedy action is the expert's (of 9)",
        col(&a, &|r| r.like_expert as f64),
        col(&b, &|r| r.like_expert as f64),
    ));

    // State-weight vs plain reward.
    let mut plain = follow_training.brain;
    plain.follow_reward = FollowReward::Plain;
    let b = run_cfg(plain, TeacherKind::Scripted, short)?;
    out.push(ablation(
        "state-weight-reward",
        "double-error states with the expert's greedy action (of 4)",
        col(&a, &|r| r.double_error_like_expert as f64),
        col(&b, &|r| r.double_error_like_expert as f64),
    ));

    // Special training environment vs the ordinary one.
    let mut ordinary = follow_training.clone();
    ordinary.world = open.world.clone();
    let b = run(&ordinary, TeacherKind::Scripted, short, false, false)?;
    out.push(ablation(
        "training-environment",
        "follow states met (of 9)",
        col(&a, &|r| r.states_met as f64),
        col(&b, &|r| r.states_met as f64),
    ));
    out.push(ablation(
        "training-environment",
        "seconds to meet all 9 (teaching time if never)",
        col(&a, &|r| r.all_met_s.unwrap_or(short)),
        col(&b, &|r| r.all_met_s.unwrap_or(short)),
    ));

    // Excess-training rule vs plain cap, after long teaching.
    let long = set.e5_long_s;
    let mut cap = follow_training.brain;
    cap.follow_rule = FollowRule::PlainCap;
    // A novice's teaching (a wrong button 40 % of the time): a script teaches only the
    // expert action, so no other action of a state could ever reach the cap and tie with it,
    // and the careful simulated human's slips (10 %) are mostly corrected before they make a
    // transition, so they teach nothing (measured: 0.0 vs 0.3 tied states at 25 %).
    let careless = HumanParams {
        error_rate: CARELESS_ERROR_RATE,
        ..set.human
    };
    let a_long = run_as(
        careless,
        follow_training,
        None,
        TeacherKind::SimulatedHuman,
        long,
        false,
        true,
    )?;
    let b_long = run_as(
        careless,
        follow_training,
        Some(cap),
        TeacherKind::SimulatedHuman,
        long,
        false,
        true,
    )?;
    out.push(ablation(
        "excess-training-rule",
        "tied states after long teaching (of 9)",
        col(&a_long, &|r| r.tied_states as f64),
        col(&b_long, &|r| r.tied_states as f64),
    ));

    // Teacher vs none: time to the criterion.
    let t_s = run(follow_training, TeacherKind::Scripted, long, true, true)?;
    let t_h = run(
        follow_training,
        TeacherKind::SimulatedHuman,
        long,
        true,
        true,
    )?;
    let t_n = run(follow_training, TeacherKind::None, long, true, true)?;
    let crit = |v: &[TeachResult]| col(v, &|r| r.criterion_s.unwrap_or(long));
    let m = format!("seconds to the criterion ({long:.0} s when not reached)");
    out.push(ablation("teacher-scripted", &m, crit(&t_s), crit(&t_n)));
    out.push(ablation(
        "teacher-simulated-human",
        &m,
        crit(&t_h),
        crit(&t_n),
    ));
    Ok(out)
}
