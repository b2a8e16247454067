//! The Rust cores of `teachbots.envs.Follow` (Gymnasium) and `teachbots.envs.MultiTarget`
//! (PettingZoo): the whole step loop runs here, the Python classes only shape spaces and
//! dicts.
//!
//! How an agent's action reaches a chaser: whenever the chaser's brain has just decided to
//! follow (an uncaptured target in view), the action's wheel command (the brain's own
//! `Drive::follow`, so the same turn and forward speeds) replaces the brain's for the next
//! control step (`World::override_wheels`); when no target is in view the brain's own
//! avoidance drives. The brain still perceives (its Schmitt triggers give the follow state),
//! lights its lights and captures; its own follow table never moves the wheels. These are
//! our choices (the paper's learning signal is its brain's, not an environment's); the README
//! ("Python") writes them out.

use std::path::PathBuf;

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use teachbots_brain::brain::segment_continues;
use teachbots_brain::state::follow_reward;
use teachbots_brain::{FollowAction, FollowReward, FollowState, MotorCommand};
use teachbots_lab::sections::LabSections;
use teachbots_lab::trainer::{Trainer, TrainingTarget};
use teachbots_sim::rng::{Stream, seed_for};
use teachbots_sim::{Kind, Scenario, SimError, StepHooks, Until, World};

use crate::arrays::{self, Following, level, seen};
use crate::errors::{self, guard};
use crate::render;
use crate::world::{action, build, scenario};

/// The reward of a step that loses sight of the target: the paper's worst (a weight-2 state).
pub const LOST_REWARD: i8 = -1;
/// Observation `state` when no target is in view (MultiTarget's tenth state).
pub const NO_TARGET: u8 = 9;
/// Length of the percept vector of `Follow`: D, cos φ, P_θ, P_d, four distance sensors.
pub const FOLLOW_PERCEPT: usize = 8;
/// Length of the percept vector of `MultiTarget`: in view, the eight of `Follow`, holds a
/// captive.
pub const MULTI_PERCEPT: usize = 10;

/// The paper's state-weight reward for reaching `s`.
pub fn reward(s: FollowState) -> i8 {
    follow_reward(FollowReward::StateWeight, s)
}

/// The root seed of episode `trial` of a run of seed `seed` (its training target's
/// generator), in the project's one seed scheme: the episode is a session of the run.
fn episode_root(seed: u64, trial: u32) -> u64 {
    seed_for(seed, Stream::Session, u64::from(trial))
}

/// The world of the next episode of a run of `seed`: with `new_seed`, trial 0 of that seed
/// (which becomes the run's); without, the run's next trial.
fn next_episode(
    scenario: &Scenario,
    seed: &mut u64,
    trial: &mut u32,
    new_seed: Option<u64>,
) -> PyResult<World> {
    match new_seed {
        Some(s) => {
            *seed = s;
            *trial = 0;
        }
        None => *trial = trial.wrapping_add(1),
    }
    let mut s = scenario.clone();
    s.seed = *seed;
    build(&s, *trial)
}

/// The wheel command of `a` if the chaser's brain has just decided to follow, else None.
fn wheels_for(world: &World, chaser: usize, a: Option<FollowAction>) -> Option<MotorCommand> {
    let following = world.robots()[chaser]
        .output()
        .is_some_and(|o| o.report.behaviour == teachbots_brain::Behaviour::Follow);
    match (following, a) {
        (true, Some(a)) => Some(world.config().drive.follow(a)),
        _ => None,
    }
}

/// The percept of one chaser: `[D cm, cos φ, P_θ, P_d, ds0..ds3]` (zeros for the target's
/// part when none is in view).
fn percept(world: &World, i: usize, v: Option<Following>, out: &mut [f32]) {
    let d = world.robots()[i].raw().distance;
    let (dist, cos, pa, pd) = match v {
        Some(v) => (
            f32::from(v.distance_cm),
            f32::from(v.cos100) / 100.0,
            level(v.state.angle),
            level(v.state.distance),
        ),
        None => (0.0, 0.0, 0.0, 0.0),
    };
    out[..4].copy_from_slice(&[dist, cos, pa, pd]);
    for (o, x) in out[4..8].iter_mut().zip(d) {
        *o = f32::from(x);
    }
}

/// What `FollowCore.step` returns: `(state, percept, reward, truncated, info)`.
type FollowStep<'py> = (
    u8,
    Bound<'py, PyArrayDyn<f32>>,
    i8,
    bool,
    Bound<'py, PyDict>,
);

/// What `MultiCore.step` returns: `(states, percepts, rewards, terminated, truncated, info)`.
type MultiStep<'py> = (
    Bound<'py, PyArrayDyn<u8>>,
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<i8>>,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// What `MultiCore.reset` returns: `(states, percepts, info)`.
type MultiReset<'py> = (
    Bound<'py, PyArrayDyn<u8>>,
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyDict>,
);

/// Before each `Follow` control step: the agent's wheels (`action`; None: the brain's own),
/// then the lab's hand on the training target; `relocated` says whether it moved the target
/// before this step.
struct Hand<'a> {
    chaser: usize,
    target: Option<usize>,
    trainer: &'a mut Option<Trainer>,
    action: Option<FollowAction>,
    relocated: bool,
}

impl StepHooks for Hand<'_> {
    fn pre_step(&mut self, world: &mut World) -> Result<(), SimError> {
        let cmd = wheels_for(world, self.chaser, self.action);
        world.override_wheels(self.chaser, cmd)?;
        if let (Some(t), Some(d)) = (self.target, self.trainer.as_mut()) {
            let before = world.robots()[t].position();
            d.before_step(world, t, self.chaser)?;
            // A relocation is the only thing that moves a robot before the physics phase.
            self.relocated = world.robots()[t].position() != before;
        }
        Ok(())
    }
}

/// After each step: whether the chaser has a target in view, and its follow state; the run
/// is over once it has.
struct InView {
    chaser: usize,
    state: Option<FollowState>,
}

impl StepHooks for InView {
    fn post_step(&mut self, world: &mut World) -> Result<(), SimError> {
        self.state = seen(world, self.chaser).map(|v| v.state);
        Ok(())
    }
    fn finished(&self, _world: &World) -> bool {
        self.state.is_some()
    }
}

/// How a segment of `Follow` ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// At a decision point of the brain's ([`segment_continues`]): a new follow state, or the
    /// action held for `hold_steps` steps.
    Decision,
    /// The training target was moved by hand before the step.
    Relocated,
    /// The chaser had no target in view before the step (`from` None), or has none after it
    /// (the state it sees, if any).
    OutOfView(Option<FollowState>),
}

/// One segment of `Follow` as hooks: the agent's action held by `hand` before every step, and
/// after it the follow state read, the reward of the state reached, and whether the segment
/// ended (then the run is over).
struct Segment<'a> {
    hand: Hand<'a>,
    /// The state the segment began in.
    from: Option<FollowState>,
    hold_steps: u8,
    /// Control steps taken.
    held: u32,
    /// The follow state last seen.
    state: Option<FollowState>,
    reward: i8,
    end: Option<End>,
}

impl StepHooks for Segment<'_> {
    fn pre_step(&mut self, world: &mut World) -> Result<(), SimError> {
        self.hand.pre_step(world)
    }
    fn post_step(&mut self, world: &mut World) -> Result<(), SimError> {
        self.held += 1;
        match (seen(world, self.hand.chaser), self.from) {
            (Some(v), Some(from)) => {
                self.state = Some(v.state);
                if self.hand.relocated {
                    self.reward = reward(from);
                    self.end = Some(End::Relocated);
                } else {
                    self.reward = reward(v.state);
                    // `held - 1` steps held before this one, as the brain counts `held_for`.
                    let held_for = u8::try_from(self.held - 1).unwrap_or(u8::MAX);
                    if !segment_continues(v.state == from, held_for, self.hold_steps) {
                        self.end = Some(End::Decision);
                    }
                }
            }
            (v, _) => self.end = Some(End::OutOfView(v.map(|v| v.state))),
        }
        Ok(())
    }
    fn finished(&self, _world: &World) -> bool {
        self.end.is_some()
    }
}

/// The core of `teachbots.envs.Follow`: one chaser learns to follow the training target.
///
/// One environment step is one *segment*, as the brain learns: the action is held until the
/// follow state changes or `hold_steps` control steps have passed (the scenario's `[brain]`,
/// 32 = 1 s: then the reward is that for staying), by the brain's own rule
/// ([`segment_continues`]); the reward is the paper's state-weight
/// reward of the state reached (2 goal, 1 one error, −1 two errors). A relocation of the
/// training target ends the step with the reward of the state held up to the jump. A step
/// in which the target leaves view gets −1, and the world then runs on the brain's own
/// avoidance until the target is seen again.
#[pyclass(module = "teachbots._core")]
pub struct FollowCore {
    scenario: Scenario,
    training: Option<TrainingTarget>,
    episode_ms: u64,
    /// The episode's control steps (`World::steps_for` of its seconds).
    episode_steps: u64,
    seed: u64,
    trial: u32,
    world: World,
    chaser: usize,
    target: Option<usize>,
    trainer: Option<Trainer>,
    state: Option<FollowState>,
    action: Option<FollowAction>,
}

impl FollowCore {
    /// Control steps left in the episode.
    fn steps_left(&self) -> u64 {
        self.episode_steps.saturating_sub(self.world.steps())
    }

    /// The world on the brain's own avoidance (no action) until the chaser has a target in
    /// view or the episode is over; the follow state it then sees.
    fn until_in_view(&mut self) -> PyResult<Option<FollowState>> {
        let until = Until::Steps(self.steps_left());
        let hand = Hand {
            chaser: self.chaser,
            target: self.target,
            trainer: &mut self.trainer,
            action: None,
            relocated: false,
        };
        let mut look = InView {
            chaser: self.chaser,
            state: None,
        };
        self.world
            .run(until, (hand, &mut look))
            .map_err(errors::sim)?;
        Ok(look.state)
    }

    fn observe<'py>(&self, py: Python<'py>) -> PyResult<(u8, Bound<'py, PyArrayDyn<f32>>)> {
        let v = seen(&self.world, self.chaser);
        let mut p = vec![0.0; FOLLOW_PERCEPT];
        percept(&self.world, self.chaser, v, &mut p);
        let s = self.state.unwrap_or(FollowState::GOAL).index() as u8;
        Ok((s, arrays::array(py, &[FOLLOW_PERCEPT], p)?))
    }

    fn info<'py>(
        &self,
        py: Python<'py>,
        extra: &[(&str, bool)],
        held: u32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("time_ms", self.world.time_ms())?;
        d.set_item("in_view", seen(&self.world, self.chaser).is_some())?;
        d.set_item("held_steps", held)?;
        for (k, v) in extra {
            d.set_item(*k, *v)?;
        }
        Ok(d)
    }
}

#[pymethods]
impl FollowCore {
    #[new]
    #[pyo3(signature = (scenario = PathBuf::from("follow-training"), training = true, episode_s = 120.0))]
    fn new(scenario: PathBuf, training: bool, episode_s: f64) -> PyResult<Self> {
        if !(episode_s.is_finite() && episode_s > 0.0 && episode_s <= 1e6) {
            return Err(errors::value(
                "episode_s must be a positive number of seconds",
            ));
        }
        guard(|| {
            let s = self::scenario(&scenario, None)?;
            let training = if training {
                Some(LabSections::of(&s).map_err(errors::scenario)?.training)
            } else {
                None
            };
            let world = build(&s, 0)?;
            let chaser = first(&world, Kind::Chaser)
                .ok_or_else(|| errors::value(format!("scenario {:?} has no chaser", s.name)))?;
            let target = first(&world, Kind::Target);
            Ok(Self {
                seed: s.seed,
                scenario: s,
                training,
                episode_ms: (episode_s * 1000.0).round() as u64,
                episode_steps: world.steps_for(episode_s),
                trial: 0,
                world,
                chaser,
                target,
                trainer: None,
                state: None,
                action: None,
            })
        })
    }

    /// Start an episode: with `seed`, trial 0 of that seed; without, the next trial. Returns
    /// `(state, percept, info)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(u8, Bound<'py, PyArrayDyn<f32>>, Bound<'py, PyDict>)> {
        guard(|| {
            self.world = next_episode(&self.scenario, &mut self.seed, &mut self.trial, seed)?;
            self.trainer = self
                .training
                .map(|t| Trainer::new(t, episode_root(self.seed, self.trial)));
            self.action = None;
            self.state = None;
            // The brain perceives in the first step (its command before it is a stop); then
            // the world runs on the brain's avoidance until the target is in view.
            self.state = self.until_in_view()?;
            let (st, p) = self.observe(py)?;
            Ok((st, p, self.info(py, &[], 0)?))
        })
    }

    /// One segment with action `a`; returns `(state, percept, reward, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, a: i64) -> PyResult<FollowStep<'py>> {
        let a = action(a)?;
        guard(|| {
            self.action = Some(a);
            // A step makes at least one control step, also when called at the episode's end.
            let until = Until::Steps(self.steps_left().max(1));
            let mut seg = Segment {
                hand: Hand {
                    chaser: self.chaser,
                    target: self.target,
                    trainer: &mut self.trainer,
                    action: Some(a),
                    relocated: false,
                },
                from: self.state,
                hold_steps: self.world.config().hold_steps,
                held: 0,
                state: self.state,
                reward: LOST_REWARD,
                end: None,
            };
            self.world.run(until, &mut seg).map_err(errors::sim)?;
            let (held, mut r, end) = (seg.held, seg.reward, seg.end);
            self.state = seg.state;
            let mut lost = false;
            if let Some(End::OutOfView(v)) = end {
                // Lost (or never seen): the brain's avoidance drives until it is back.
                lost = v.is_none();
                if lost {
                    // The reward of losing sight, whatever the steps before it reached.
                    r = LOST_REWARD;
                    if let Some(s) = self.until_in_view()? {
                        self.state = Some(s);
                    }
                } else {
                    self.state = v;
                    r = self.state.map(reward).unwrap_or(LOST_REWARD);
                }
            }
            let relocated = end == Some(End::Relocated);
            let truncated = self.steps_left() == 0;
            let (st, p) = self.observe(py)?;
            let info = self.info(py, &[("lost", lost), ("relocated", relocated)], held)?;
            Ok((st, p, r, truncated, info))
        })
    }

    /// The brain's light bits of the chaser now.
    #[getter]
    fn lights(&self) -> u8 {
        self.world.robots()[self.chaser]
            .output()
            .map(|o| o.lights.0)
            .unwrap_or(0)
    }

    /// Simulated time of this episode, ms.
    #[getter]
    fn time_ms(&self) -> u64 {
        self.world.time_ms()
    }

    /// The episode's length, ms.
    #[getter]
    fn episode_ms(&self) -> u64 {
        self.episode_ms
    }

    /// The scenario's name.
    #[getter]
    fn scenario_name(&self) -> String {
        self.scenario.name.clone()
    }

    /// The arena with the trails, `(H, W, 3)` uint8.
    #[pyo3(signature = (max_px = 480))]
    fn render<'py>(&self, py: Python<'py>, max_px: u32) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        render::rgb(py, &self.world, max_px)
    }
}

fn first(w: &World, kind: Kind) -> Option<usize> {
    w.robots().iter().position(|r| r.kind() == kind)
}

/// The hooks of a `MultiTarget` decision period: before each step every chaser's agent
/// action, after it the captures per chaser; over when every target is captured or at the
/// episode's limit.
struct Hands<'a> {
    chasers: &'a [usize],
    actions: &'a [FollowAction],
    captures: Vec<u32>,
    limit_steps: u64,
}

impl StepHooks for Hands<'_> {
    fn pre_step(&mut self, world: &mut World) -> Result<(), SimError> {
        for (&c, &a) in self.chasers.iter().zip(self.actions) {
            let cmd = wheels_for(world, c, Some(a));
            world.override_wheels(c, cmd)?;
        }
        Ok(())
    }
    fn post_step(&mut self, world: &mut World) -> Result<(), SimError> {
        for (k, &c) in self.chasers.iter().enumerate() {
            let o = world.robots()[c].output();
            if o.and_then(|o| o.report.captured).is_some() {
                self.captures[k] += 1;
            }
        }
        Ok(())
    }
    fn finished(&self, world: &World) -> bool {
        world.all_captured() || world.steps() >= self.limit_steps
    }
}

/// The core of `teachbots.envs.MultiTarget`: the chasers are agents, the targets run their
/// own brains. One environment step is `decision_steps` control steps with every action held;
/// each chaser's reward is the state-weight reward of its follow state at the end of the step
/// (0 with no target in view). The episode ends when every target is captured, or at
/// `limit_s` (E4's 300 s).
#[pyclass(module = "teachbots._core")]
pub struct MultiCore {
    scenario: Scenario,
    seed: u64,
    trial: u32,
    world: World,
    chasers: Vec<usize>,
    decision_steps: u32,
    /// The episode's limit in control steps (`World::steps_for` of its seconds).
    limit_steps: u64,
}

type MultiObs<'py> = (
    Bound<'py, PyArrayDyn<u8>>,
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<i8>>,
);

impl MultiCore {
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<MultiObs<'py>> {
        let n = self.chasers.len();
        let (mut st, mut p, mut r) = (vec![NO_TARGET; n], vec![0.0; n * MULTI_PERCEPT], vec![0; n]);
        for (k, &c) in self.chasers.iter().enumerate() {
            let v = seen(&self.world, c);
            let row = &mut p[k * MULTI_PERCEPT..(k + 1) * MULTI_PERCEPT];
            row[0] = f32::from(u8::from(v.is_some()));
            percept(&self.world, c, v, &mut row[1..9]);
            let captive = self.world.robots()[c]
                .chaser()
                .is_some_and(|b| b.captive() != teachbots_brain::NO_ID);
            row[9] = f32::from(u8::from(captive));
            if let Some(v) = v {
                st[k] = v.state.index() as u8;
                r[k] = reward(v.state);
            }
        }
        Ok((
            arrays::array(py, &[n], st)?,
            arrays::array(py, &[n, MULTI_PERCEPT], p)?,
            arrays::array(py, &[n], r)?,
        ))
    }
}

#[pymethods]
impl MultiCore {
    #[new]
    #[pyo3(signature = (scenario = PathBuf::from("multi-target"), decision_steps = 4, limit_s = 300.0))]
    fn new(scenario: PathBuf, decision_steps: u32, limit_s: f64) -> PyResult<Self> {
        if decision_steps == 0 || decision_steps > 1000 {
            return Err(errors::value("decision_steps must be in 1..=1000"));
        }
        if !(limit_s.is_finite() && limit_s > 0.0 && limit_s <= 1e6) {
            return Err(errors::value(
                "limit_s must be a positive number of seconds",
            ));
        }
        guard(|| {
            let s = self::scenario(&scenario, None)?;
            let world = build(&s, 0)?;
            let chasers: Vec<usize> = (0..world.robots().len())
                .filter(|&i| world.robots()[i].kind() == Kind::Chaser)
                .collect();
            if chasers.is_empty() {
                return Err(errors::value(format!(
                    "scenario {:?} has no chaser",
                    s.name
                )));
            }
            Ok(Self {
                seed: s.seed,
                scenario: s,
                trial: 0,
                limit_steps: world.steps_for(limit_s),
                world,
                chasers,
                decision_steps,
            })
        })
    }

    /// The chasers' robot IDs, in agent order.
    #[getter]
    fn chaser_ids(&self) -> Vec<u8> {
        self.chasers
            .iter()
            .map(|&c| self.world.robots()[c].id())
            .collect()
    }

    /// Start an episode (with `seed`: trial 0 of that seed; without: the next trial, a new
    /// random placement). Returns `(states, percepts, info)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<MultiReset<'py>> {
        guard(|| {
            self.world = next_episode(&self.scenario, &mut self.seed, &mut self.trial, seed)?;
            // One step so that every brain has perceived (its command before it is a stop).
            self.world.run(Until::Steps(1), ()).map_err(errors::sim)?;
            let (st, p, _) = self.observe(py)?;
            let info = PyDict::new(py);
            info.set_item("time_ms", self.world.time_ms())?;
            Ok((st, p, info))
        })
    }

    /// One decision period with `actions` (one per chaser); returns `(states, percepts,
    /// rewards, terminated, truncated, info)`; `info["captures"]`: captures per chaser.
    fn step<'py>(&mut self, py: Python<'py>, actions: Vec<i64>) -> PyResult<MultiStep<'py>> {
        if actions.len() != self.chasers.len() {
            return Err(errors::value(format!(
                "{} actions given for {} chasers",
                actions.len(),
                self.chasers.len()
            )));
        }
        let acts = actions
            .into_iter()
            .map(action)
            .collect::<PyResult<Vec<_>>>()?;
        guard(|| {
            let mut h = Hands {
                chasers: &self.chasers,
                actions: &acts,
                captures: vec![0; self.chasers.len()],
                limit_steps: self.limit_steps,
            };
            let until = Until::Steps(u64::from(self.decision_steps));
            self.world.run(until, &mut h).map_err(errors::sim)?;
            let caps = h.captures;
            let terminated = self.world.all_captured();
            let truncated = !terminated && self.world.steps() >= self.limit_steps;
            let (st, p, r) = self.observe(py)?;
            let info = PyDict::new(py);
            info.set_item("time_ms", self.world.time_ms())?;
            info.set_item("captures", caps)?;
            Ok((st, p, r, terminated, truncated, info))
        })
    }

    /// Captures so far, `(time_ms, chaser ID, target ID)` each.
    fn captures(&self) -> Vec<(u64, u8, u8)> {
        self.world
            .captures()
            .iter()
            .map(|c| (c.time_ms, c.chaser, c.target))
            .collect()
    }

    /// Simulated time of this episode, ms.
    #[getter]
    fn time_ms(&self) -> u64 {
        self.world.time_ms()
    }

    /// The arena with the trails, `(H, W, 3)` uint8.
    #[pyo3(signature = (max_px = 480))]
    fn render<'py>(&self, py: Python<'py>, max_px: u32) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        render::rgb(py, &self.world, max_px)
    }
}
