//! One teaching session for everyone: the lab's E3 and E5, the teaching page, `teachbots
//! emulate` and `teachbots robot teach` all drive a [`Lesson`], so the same rule gives the
//! same number everywhere.
//!
//! * A [`Lesson`] is a [`Pupil`] (the chaser being taught) and a [`Tally`] (what the teaching
//!   did). Each control step the teacher sees the pupil's lights and holds a button (only
//!   while the pupil learns: in test mode no button is held), the pupil steps, and the tally
//!   reads what happened.
//! * The pupil is a simulated chaser ([`SimPupil`]: a world, with the lab's hand on the
//!   training target, whatever controls the chaser — its own brain, the robot program (host build or AVR image),
//!   a simulated chip), or a robot at the other end of a serial line (the CLI's).
//! * The teacher is anything that implements [`Teacher`]: the script, the simulated person,
//!   nobody, the person at the page or the terminal.
//!
//! The rules, once, in [`Tally::observe`]:
//! * **the follow criterion** — the greedy policy is the expert's in all 9 states — is
//!   checked after every control step; the criterion time is the simulated time of the first
//!   step after which it held (as the page shows it);
//! * **states met** are the follow states the chaser was in while learning;
//! * **the reward tally** counts every reward the brain reports (how many, their sum, and the
//!   punishments of the expert's action);
//! * curves (states like the expert, cumulative reward) get a point at the first step at or
//!   after each whole simulated second.

use teachbots_brain::{
    Behaviour, FollowAction, FollowState, FollowTable, Lights, Mode, Output, QTable, XorShift32,
};
use teachbots_sim::rng::{Stream, seed32_for};
use teachbots_sim::{Kind, Scenario, SimError, StepHooks, Until, World};

use crate::teacher::Teacher;
use crate::trainer::{Trainer, TrainingTarget};

/// Whether the greedy follow policy is the expert's in all 9 states (the follow criterion).
pub fn meets_criterion(t: &FollowTable) -> bool {
    states_like_expert(t) == FollowState::COUNT
}

/// In how many of the 9 states the greedy follow policy is the expert's.
pub fn states_like_expert(t: &FollowTable) -> usize {
    FollowState::ALL
        .iter()
        .filter(|s| t.greedy(s.index()) == s.expert_action().index())
        .count()
}

/// Small random initial values 0..=9, as the compact method starts: the follow table of robot
/// `robot` in a session of root seed `root` (stream [`Stream::InitialFollow`]).
pub fn initial_follow(root: u64, robot: usize) -> FollowTable {
    let seed = seed32_for(root, Stream::InitialFollow, robot as u64);
    QTable::randomized(&mut XorShift32::new(seed), 9)
}

/// The index of the first robot of `kind`.
pub fn first_of(world: &World, kind: Kind) -> Option<usize> {
    world.robots().iter().position(|r| r.kind() == kind)
}

/// Whether a step at simulated time `t_ms` (after the step) is the first at or after a whole
/// simulated second: the one cadence of every once-a-second record.
pub fn once_a_second(t_ms: u64, step_ms: u32) -> bool {
    t_ms % 1000 < u64::from(step_ms)
}

/// What a pupil did in one control step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// Simulated time after the step, ms.
    pub t_ms: u64,
    /// The control step, ms.
    pub step_ms: u32,
    /// The button held during the step.
    pub button: Option<FollowAction>,
    /// Whether it was learning.
    pub learning: bool,
    /// What the chaser did (None: nothing known of this step).
    pub output: Option<Output>,
    /// Its follow table after the step (None: not known).
    pub table: Option<FollowTable>,
}

/// What a teaching did, by the one set of rules (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Tally {
    /// Simulated time spent learning, ms.
    pub taught_ms: u64,
    /// Which follow states the chaser met while learning.
    pub met: [bool; 9],
    /// When all 9 had been met, ms.
    pub all_met_ms: Option<u64>,
    /// When the follow criterion first held, ms.
    pub criterion_ms: Option<u64>,
    /// Rewards the brain reported.
    pub rewards: u64,
    /// Their sum.
    pub reward_sum: i64,
    /// Punishments (reward < 0) of the expert's action (false punishments: the right action
    /// blamed, e.g. for the rocking after a stop).
    pub false_punishments: u64,
    /// Steps with the target in view.
    pub follow_steps: u64,
    /// Follow-state changes while the target was in view.
    pub state_flips: u64,
    /// Stop commands (the action switching to stop while following).
    pub stops: u64,
    /// Follow-state changes in the second after each stop command.
    pub flips_after_stop: u64,
    /// (ms, states whose greedy action is the expert's), once a second and at the start.
    pub curve: Vec<(u64, usize)>,
    /// (ms, cumulative reward), once a second and at the start.
    pub reward_curve: Vec<(u64, i64)>,
    /// The last step seen, ms.
    pub last_ms: u64,
    since_stop: Option<u64>,
    last_state: Option<u8>,
    last_followed: Option<(u8, u8)>,
}

impl Tally {
    /// A tally starting at `t_ms` with the chaser's table `table`.
    pub fn new(t_ms: u64, table: Option<&FollowTable>) -> Self {
        Self {
            taught_ms: 0,
            met: [false; 9],
            all_met_ms: None,
            criterion_ms: None,
            rewards: 0,
            reward_sum: 0,
            false_punishments: 0,
            follow_steps: 0,
            state_flips: 0,
            stops: 0,
            flips_after_stop: 0,
            curve: table
                .map(|t| vec![(t_ms, states_like_expert(t))])
                .unwrap_or_default(),
            reward_curve: vec![(t_ms, 0)],
            last_ms: t_ms,
            since_stop: None,
            last_state: None,
            last_followed: None,
        }
    }

    /// Follow states met.
    pub fn met_count(&self) -> usize {
        self.met.iter().filter(|&&m| m).count()
    }

    /// Read one step.
    pub fn observe(&mut self, s: &Seen) {
        let t = s.t_ms;
        self.last_ms = t;
        if s.learning {
            self.taught_ms += u64::from(s.step_ms);
        }
        if let Some(o) = s.output {
            let stop = FollowAction::Stop.index() as u8;
            let window = u64::from((1000 / s.step_ms.max(1)).max(1));
            if let Some(rw) = o.report.reward {
                self.rewards += 1;
                self.reward_sum += i64::from(rw);
                if let Some((st, a)) = self.last_followed {
                    let expert = FollowState::from_index(st.into()).expert_action().index() as u8;
                    if rw < 0 && a == expert {
                        self.false_punishments += 1;
                    }
                }
            }
            if o.report.behaviour == Behaviour::Follow {
                self.follow_steps += 1;
                if s.learning {
                    self.met[usize::from(o.report.state).min(8)] = true;
                }
                let flipped = self.last_state.is_some_and(|st| st != o.report.state);
                if flipped {
                    self.state_flips += 1;
                }
                if o.report.action == stop && self.last_followed.is_some_and(|(_, a)| a != stop) {
                    self.stops += 1;
                    self.since_stop = Some(0);
                } else if let Some(k) = self.since_stop {
                    if flipped {
                        self.flips_after_stop += 1;
                    }
                    self.since_stop = (k + 1 < window).then_some(k + 1);
                }
                self.last_state = Some(o.report.state);
                self.last_followed = Some((o.report.state, o.report.action));
            } else {
                self.last_state = None;
                self.last_followed = None;
            }
        }
        if self.all_met_ms.is_none() && self.met.iter().all(|&m| m) {
            self.all_met_ms = Some(t);
        }
        if let Some(table) = &s.table {
            if self.criterion_ms.is_none() && meets_criterion(table) {
                self.criterion_ms = Some(t);
            }
        }
        if once_a_second(t, s.step_ms) {
            if let Some(table) = &s.table {
                self.curve.push((t, states_like_expert(table)));
            }
            self.reward_curve.push((t, self.reward_sum));
        }
    }
}

/// The robot being taught.
pub trait Pupil {
    /// What can go wrong with it.
    type Error;
    /// Simulated (or the robot's) time now, ms.
    fn now_ms(&self) -> u64;
    /// The lights the teacher sees now (those of the last step).
    fn lights(&self) -> Lights;
    /// Whether its follow table learns.
    fn learning(&self) -> bool;
    /// Learning (true) or test mode.
    fn set_learning(&mut self, learning: bool) -> Result<(), Self::Error>;
    /// Its follow table now (None: not known).
    fn table(&self) -> Option<FollowTable>;
    /// One control step with the remote's button `button` held; what happened.
    fn step(&mut self, button: Option<FollowAction>) -> Result<Seen, Self::Error>;
}

/// A teaching session: a pupil and the tally of its teaching.
#[derive(Clone, Debug)]
pub struct Lesson<P> {
    pupil: P,
    tally: Tally,
}

impl<P: Pupil> Lesson<P> {
    /// A lesson from the pupil as it is now.
    pub fn new(pupil: P) -> Self {
        let tally = Tally::new(pupil.now_ms(), pupil.table().as_ref());
        Self { pupil, tally }
    }

    /// The pupil.
    pub fn pupil(&self) -> &P {
        &self.pupil
    }

    /// The pupil, mutably (between steps).
    pub fn pupil_mut(&mut self) -> &mut P {
        &mut self.pupil
    }

    /// The tally so far.
    pub fn tally(&self) -> &Tally {
        &self.tally
    }

    /// One control step: the teacher sees the lights and holds a button (while learning),
    /// the pupil steps, the tally reads it.
    pub fn step(&mut self, teacher: &mut dyn Teacher) -> Result<Seen, P::Error> {
        let button = if self.pupil.learning() {
            teacher.advise(self.pupil.now_ms() as u32, self.pupil.lights())
        } else {
            None
        };
        let seen = self.pupil.step(button)?;
        self.tally.observe(&seen);
        Ok(seen)
    }

    /// Teach for `seconds` of simulated time (stopping at the criterion if asked).
    pub fn run(
        &mut self,
        teacher: &mut dyn Teacher,
        seconds: f64,
        stop_at_criterion: bool,
    ) -> Result<(), P::Error> {
        let end = self.pupil.now_ms() + (seconds * 1000.0).round().max(0.0) as u64;
        while self.pupil.now_ms() < end {
            self.step(teacher)?;
            if stop_at_criterion && self.tally.criterion_ms.is_some() {
                break;
            }
        }
        Ok(())
    }
}

/// A simulated chaser as the pupil: its world, and the lab's hand on the training target.
#[derive(Clone, Debug)]
pub struct SimPupil {
    world: World,
    chaser: usize,
    target: Option<usize>,
    trainer: Option<Trainer>,
}

/// The hooks of one step of a [`SimPupil`]: the button, then the training target.
struct Hands<'a> {
    chaser: usize,
    target: Option<usize>,
    trainer: &'a mut Option<Trainer>,
    button: Option<FollowAction>,
}

impl StepHooks for Hands<'_> {
    fn pre_step(&mut self, world: &mut World) -> Result<(), SimError> {
        world.set_advice(self.chaser, self.button)?;
        if let (Some(t), Some(d)) = (self.target, self.trainer.as_mut()) {
            d.before_step(world, t, self.chaser)?;
        }
        Ok(())
    }
}

impl SimPupil {
    /// The first chaser of `world` as the pupil, learning to follow from `table` (None: the
    /// table it has); the first target moved by `trainer` if given.
    pub fn new(
        mut world: World,
        table: Option<FollowTable>,
        trainer: Option<Trainer>,
    ) -> Result<Self, SimError> {
        let chaser = first_of(&world, Kind::Chaser).ok_or(SimError::NoChaser)?;
        let target = first_of(&world, Kind::Target);
        if let Some(t) = table {
            let avoid = *world.robots()[chaser].avoid_table();
            world.set_tables(chaser, avoid, Some(t))?;
        }
        world.set_mode(chaser, Mode::LEARN_FOLLOW)?;
        Ok(Self {
            world,
            chaser,
            target,
            trainer: target.and(trainer),
        })
    }

    /// The pupil of a person's teaching session in a world of `scenario`, as the teaching page
    /// starts it (and a recorded page session replays): [`SimPupil::recipe`] with the first
    /// target moved by `training` (for a person:
    /// [`TrainingTarget::for_a_person`](crate::trainer::TrainingTarget::for_a_person)). Nothing
    /// else is drawn: the same scenario and seed give the same session, step for step, in the
    /// page, the lab and `teachbots report`.
    pub fn taught_by_a_person(
        scenario: &Scenario,
        training: TrainingTarget,
    ) -> Result<Self, SimError> {
        Self::recipe(scenario).training(Some(training)).build()
    }

    /// The one recipe of a taught pupil in a world of `scenario` (the lab's E3 arms, the
    /// teaching page, Python's `Lesson`, the chip's bench, the CLI's robot tests): the
    /// scenario's first chaser, learning, from its small random starting table
    /// ([`initial_follow`] of the scenario's seed, the session's root, unless a table is
    /// given); the first target moved by a [`Trainer`] of the same root if a training target
    /// is given; optionally another brain configuration and a controller put in the chaser's
    /// slot before the table is loaded into it.
    pub fn recipe(scenario: &Scenario) -> PupilRecipe<'_, SimError> {
        PupilRecipe {
            scenario,
            table: None,
            training: None,
            config: None,
            slot: None,
        }
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, mutably (between steps).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The chaser's index.
    pub fn chaser(&self) -> usize {
        self.chaser
    }

    /// The target's index.
    pub fn target(&self) -> Option<usize> {
        self.target
    }

    /// The world back, the chaser's button released and its table in test mode.
    pub fn finish(mut self) -> Result<World, SimError> {
        self.world.set_advice(self.chaser, None)?;
        self.world.set_mode(self.chaser, Mode::TEST)?;
        Ok(self.world)
    }
}

/// What goes in a chaser's slot before the lesson starts: given the world and the chaser's
/// index, it puts a controller there (the robot program as a chip: its host build or its AVR image).
pub type PutInSlot<'a, E> = Box<dyn FnOnce(&mut World, usize) -> Result<(), E> + 'a>;

/// A taught pupil's recipe ([`SimPupil::recipe`]); `E` is the error a slot's controller can
/// give.
pub struct PupilRecipe<'a, E> {
    scenario: &'a Scenario,
    table: Option<FollowTable>,
    training: Option<TrainingTarget>,
    config: Option<teachbots_brain::Config>,
    slot: Option<PutInSlot<'a, E>>,
}

impl<'a, E: From<SimError>> PupilRecipe<'a, E> {
    /// Start from this follow table instead of the small random one.
    pub fn table(mut self, table: Option<FollowTable>) -> Self {
        self.table = table.or(self.table);
        self
    }
    /// Move the first target as this training target does (None: it runs its own brain).
    pub fn training(mut self, training: Option<TrainingTarget>) -> Self {
        self.training = training;
        self
    }
    /// Run the world with this brain configuration instead of the scenario's.
    pub fn config(mut self, config: Option<teachbots_brain::Config>) -> Self {
        self.config = config;
        self
    }
    /// Put a controller in the chaser's slot (before the starting table is loaded into it;
    /// None: the chaser keeps its own brain).
    pub fn in_slot<F>(self, put: Option<PutInSlot<'a, F>>) -> PupilRecipe<'a, F> {
        PupilRecipe {
            scenario: self.scenario,
            table: self.table,
            training: self.training,
            config: self.config,
            slot: put,
        }
    }
    /// The pupil.
    pub fn build(self) -> Result<SimPupil, E> {
        let mut world = World::new(self.scenario)?;
        if let Some(cfg) = self.config {
            world.set_config(cfg);
        }
        let chaser = first_of(&world, Kind::Chaser).ok_or(SimError::NoChaser)?;
        if let Some(put) = self.slot {
            put(&mut world, chaser)?;
        }
        let seed = self.scenario.seed;
        let table = self.table.unwrap_or_else(|| initial_follow(seed, chaser));
        let trainer = self.training.map(|t| Trainer::new(t, seed));
        Ok(SimPupil::new(world, Some(table), trainer)?)
    }
}

impl Pupil for SimPupil {
    type Error = SimError;
    fn now_ms(&self) -> u64 {
        self.world.time_ms()
    }
    fn lights(&self) -> Lights {
        self.world.robots()[self.chaser]
            .output()
            .map(|o| o.lights)
            .unwrap_or(Lights(0))
    }
    fn learning(&self) -> bool {
        self.world.robots()[self.chaser].mode().learn_follow
    }
    fn set_learning(&mut self, learning: bool) -> Result<(), SimError> {
        let mode = if learning {
            Mode::LEARN_FOLLOW
        } else {
            Mode::TEST
        };
        self.world.set_mode(self.chaser, mode)
    }
    fn table(&self) -> Option<FollowTable> {
        self.world.robots()[self.chaser].follow_table().copied()
    }
    fn step(&mut self, button: Option<FollowAction>) -> Result<Seen, SimError> {
        let learning = self.learning();
        let mut hands = Hands {
            chaser: self.chaser,
            target: self.target,
            trainer: &mut self.trainer,
            button,
        };
        self.world.run(Until::Steps(1), &mut hands)?;
        let r = &self.world.robots()[self.chaser];
        Ok(Seen {
            t_ms: self.world.time_ms(),
            step_ms: self.world.step_ms(),
            button,
            learning,
            output: r.output().copied(),
            table: r.follow_table().copied(),
        })
    }
}
