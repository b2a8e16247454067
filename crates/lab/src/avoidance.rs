//! E1 and E2: robots learn avoidance by themselves (roulette wheel + Algorithm 1), then a test
//! with the learned tables (paper Figs. 10–12).

use serde::{Deserialize, Serialize};
use teachbots_brain::brain::segment_continues;
use teachbots_brain::state::avoid_reward;
use teachbots_brain::{
    AvoidAction, AvoidReward, AvoidState, AvoidTable, Behaviour, Config, Mode, QTable, Report,
    XorShift32,
};
use teachbots_sim::rng::{Stream, seed32_for};
use teachbots_sim::{Scenario, SimError, StepHooks, Until, World};

use crate::settings::with_seed;

/// Small random initial avoidance values 0..=9: the table of robot `robot` in a session of
/// root seed `root` (stream [`Stream::InitialAvoid`]).
pub fn initial_avoid(root: u64, robot: usize) -> AvoidTable {
    let seed = seed32_for(root, Stream::InitialAvoid, robot as u64);
    QTable::randomized(&mut XorShift32::new(seed), 9)
}

/// One robot's reward record: cumulative reward against time.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RewardRecord {
    /// Robot ID.
    pub id: u8,
    /// (seconds, cumulative reward), one point per second.
    pub points: Vec<(f64, i64)>,
}

/// The outcome of avoidance learning.
#[derive(Clone, Debug)]
pub struct AvoidanceRun {
    /// Each learning robot's table at the end, by robot index.
    pub tables: Vec<(usize, AvoidTable)>,
    /// Each learning robot's reward record.
    pub rewards: Vec<RewardRecord>,
    /// Contacts (collisions) per robot during learning.
    pub contacts: Vec<u32>,
}

/// Let the robots at `learners` (indices) learn avoidance from small random tables (of the
/// world's seed, [`initial_avoid`]) for `seconds` of simulated time.
pub fn train_avoidance(
    world: &mut World,
    learners: &[usize],
    seconds: f64,
) -> Result<AvoidanceRun, SimError> {
    train_avoidance_observed(world, learners, seconds, ())
}

/// [`train_avoidance`] with `hooks` around every step, after the run's own record (as ARGoS's
/// loop functions): for measures of the learning the run does not keep itself (the
/// yardstick's count of punishments by cause).
pub fn train_avoidance_observed(
    world: &mut World,
    learners: &[usize],
    seconds: f64,
    hooks: impl StepHooks,
) -> Result<AvoidanceRun, SimError> {
    let root = world.scenario().seed;
    for &i in learners {
        world.set_tables(i, initial_avoid(root, i), None)?;
        world.set_mode(i, Mode::LEARN_AVOID)?;
    }
    let mut record = RewardTally::new(world, learners);
    world.run(Until::Seconds(seconds), (&mut record, hooks))?;
    let tables = learners
        .iter()
        .map(|&i| (i, *world.robots()[i].avoid_table()))
        .collect();
    for &i in learners {
        world.set_mode(i, Mode::TEST)?;
    }
    let contacts = learners
        .iter()
        .map(|&i| world.robots()[i].contacts())
        .collect();
    Ok(AvoidanceRun {
        tables,
        rewards: record.rewards,
        contacts,
    })
}

/// The learning run's own record: each learner's cumulative reward, one point per second.
struct RewardTally<'a> {
    learners: &'a [usize],
    per_second: u64,
    sums: Vec<i64>,
    rewards: Vec<RewardRecord>,
}

impl<'a> RewardTally<'a> {
    fn new(world: &World, learners: &'a [usize]) -> Self {
        Self {
            learners,
            per_second: u64::from((1000 / world.step_ms()).max(1)),
            sums: vec![0; learners.len()],
            rewards: learners
                .iter()
                .map(|&i| RewardRecord {
                    id: world.robots()[i].id(),
                    points: vec![(0.0, 0)],
                })
                .collect(),
        }
    }
}

impl StepHooks for RewardTally<'_> {
    fn post_step(&mut self, world: &mut World) -> Result<(), SimError> {
        let second = world.steps() % self.per_second == 0;
        for (k, &i) in self.learners.iter().enumerate() {
            if let Some(r) = world.robots()[i].output().and_then(|o| o.report.reward) {
                self.sums[k] += i64::from(r);
            }
            if second {
                self.rewards[k]
                    .points
                    .push((world.time_ms() as f64 / 1000.0, self.sums[k]));
            }
        }
        Ok(())
    }
}

/// The avoidance reward each robot's segments earn in a run where nothing learns (a test):
/// the segments are replayed from the reports ([`Segments`]).
pub(crate) struct TestReward {
    learners: Vec<usize>,
    segments: Segments,
    /// Each robot's summed reward.
    pub(crate) sums: Vec<i64>,
}

impl TestReward {
    pub(crate) fn new(cfg: &Config, learners: &[usize]) -> Self {
        Self {
            learners: learners.to_vec(),
            segments: Segments::new(cfg, learners.len()),
            sums: vec![0; learners.len()],
        }
    }
}

impl StepHooks for TestReward {
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        for (k, r) in self.sums.iter_mut().enumerate() {
            if let Some(out) = w.robots()[self.learners[k]].output() {
                *r += self.segments.step(k, &out.report).map_or(0, i64::from);
            }
        }
        Ok(())
    }
}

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
    /// The learned tables, per robot (written as their rows).
    #[serde(with = "teachbots_tables::rows::each")]
    pub tables: Vec<AvoidTable>,
    /// The reward per minute that the avoidance reward gives each robot's segments in the
    /// greedy test (nothing learns in a test: the segments are replayed from the reports).
    #[serde(default)]
    pub test_reward_per_min: Vec<f64>,
}

/// Learn avoidance in `open` with the first `robots` robots, then test for `test_s`; `seed` is
/// the session's root seed.
pub fn avoidance(
    open: &Scenario,
    robots: usize,
    learn_s: f64,
    test_s: f64,
    seed: u64,
) -> Result<(AvoidResult, World), SimError> {
    avoidance_observed(open, robots, learn_s, test_s, seed, ())
}

/// [`avoidance`] with `hooks` around every step of the learning (not of the test): the
/// yardstick's observer rides along on the one learning run
/// ([`crate::yardstick::measured`]).
pub fn avoidance_observed(
    open: &Scenario,
    robots: usize,
    learn_s: f64,
    test_s: f64,
    seed: u64,
    hooks: impl StepHooks,
) -> Result<(AvoidResult, World), SimError> {
    let mut s = with_seed(open, seed);
    s.robots.truncate(robots);
    let mut w = World::new(&s)?;
    let learners: Vec<usize> = (0..s.robots.len()).collect();
    let run = train_avoidance_observed(&mut w, &learners, learn_s, hooks)?;
    let per_min = |c: u32, secs: f64| f64::from(c) * 60.0 / secs.max(1e-9);
    let learning_collisions_per_min = run.contacts.iter().map(|&c| per_min(c, learn_s)).collect();
    // Test: a fresh start from the same poses, tables learned, nothing learning.
    w.reset_trial(1)?;
    let mut reward = TestReward::new(w.config(), &learners);
    w.run(Until::Seconds(test_s), &mut reward)?;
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
            tables: run.tables.iter().map(|&(_, t)| t).collect(),
            test_reward_per_min: reward
                .sums
                .iter()
                .map(|&r| r as f64 * 60.0 / test_s.max(1e-9))
                .collect(),
        },
        w,
    ))
}

/// An avoidance segment as the brain holds it: its state, its action, and the control steps
/// the action has been held after the step that chose it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Seg {
    pub(crate) state: u8,
    pub(crate) action: u8,
    pub(crate) held_for: u8,
}

/// The brain's segments, replayed from its reports and cut by the brain's own rule
/// ([`segment_continues`]: a new state, or `hold_steps` steps); when one ends, it earns `avoid_reward(the brain's reward, its state, its action, the state reached)`.
pub(crate) struct Segments {
    hold_steps: u8,
    reward: AvoidReward,
    pub(crate) segs: Vec<Option<Seg>>,
}

impl Segments {
    pub(crate) fn new(cfg: &Config, robots: usize) -> Self {
        Self {
            hold_steps: cfg.hold_steps,
            reward: cfg.avoid_reward,
            segs: vec![None; robots],
        }
    }

    /// The reward of robot `k`'s segment that ended in this step, if one did.
    pub(crate) fn step(&mut self, k: usize, rep: &Report) -> Option<i8> {
        if rep.behaviour != Behaviour::Avoid {
            self.segs[k] = None;
            return None;
        }
        let hold = self.hold_steps;
        let slot = &mut self.segs[k];
        if let Some(sg) = slot {
            if segment_continues(sg.state == rep.state, sg.held_for, hold) {
                sg.held_for += 1;
                return None;
            }
        }
        let ended = slot.replace(Seg {
            state: rep.state,
            action: rep.action,
            held_for: 0,
        })?;
        let a = AvoidAction::from_index(usize::from(ended.action))?;
        Some(avoid_reward(
            self.reward,
            AvoidState::from_index(ended.state),
            a,
            AvoidState::from_index(rep.state),
        ))
    }
}
