//! A robot's controller slot, as ARGoS gives each controllable entity a swappable controller:
//! the robot's own brain ([`Controller::Onboard`], the firmware's code stepped by the world),
//! or an [`ExternalController`] that supplies everything the robot does each control step —
//! the wheel command, the lights, the IR payload and the report — from the same readings: the
//! robot program as a chip (`teachbots-chip`: its host build, or its AVR image on simavr,
//! processor in the loop), the lab's expert controller, a remote robot. There is no second
//! brain running beside an external controller:
//! what it returns is what the robot does and what the others hear.
//!
//! Timing is the onboard brain's: the controller steps in the control phase on this step's
//! readings, and its command acts at the next step.

use std::any::Any;
use std::fmt::Debug;

use teachbots_brain::{
    AvoidTable, ChaserBrain, Config, FollowAction, FollowTable, Mode, Output, Raw, TargetBrain,
    XorShift32,
};

/// A robot's own brain.
#[derive(Clone, Debug)]
pub enum Brain {
    /// A chaser's.
    Chaser(ChaserBrain),
    /// A target's.
    Target(TargetBrain),
}

/// Who decides what a robot does.
#[derive(Clone, Debug)]
pub enum Controller {
    /// Its own brain, stepped by the world.
    Onboard(Brain),
    /// Something outside the world's brains.
    External(Box<dyn ExternalController>),
}

/// What an external controller is given each control step (what the onboard brain gets).
#[derive(Debug)]
pub struct ControlInput<'a> {
    /// Simulated time of this step, ms (the brain's `now`).
    pub now_ms: u32,
    /// The robot's readings of this step: distance ADC values and the IR frame.
    pub raw: &'a Raw,
    /// The teacher's button held for this robot ([`super::World::set_advice`]); a controller
    /// with a remote of its own (a serial link) may have its own advice too.
    pub advice: Option<FollowAction>,
    /// The scenario's brain configuration (a host brain runs with it; a chip has its own).
    pub config: &'a Config,
    /// The robot's random stream, seeded per trial and robot as the onboard brain's is (a
    /// chip has its own and may ignore it).
    pub rng: &'a mut XorShift32,
}

/// A controller outside the world's brains: readings in, everything the robot does out.
///
/// The world keeps the last [`Output`] of every robot, whoever computed it: its motor
/// command drives the wheels at the next step, its payload is what others hear, its report's
/// `captured` is a capture.
///
/// Only [`control_step`](Self::control_step) and [`describe`](Self::describe) are required. A
/// controller that wraps a [`ChaserBrain`] (the expert, the lab's wrappers) says so with
/// [`brain`](Self::brain) and [`brain_mut`](Self::brain_mut), and every other method passes
/// through to that brain by default; a controller that stands for something outside (a chip,
/// a serial line) states its own.
pub trait ExternalController: Debug + Send + Sync + AsAny + CloneController {
    /// One control step.
    fn control_step(&mut self, input: ControlInput<'_>) -> Output;
    /// A one-line description (`teachbots emulate` prints it).
    fn describe(&self) -> String;
    /// The chaser brain this controller wraps, if it wraps one (the defaults below pass
    /// through to it).
    fn brain(&self) -> Option<&ChaserBrain> {
        None
    }
    /// The wrapped chaser brain, mutably.
    fn brain_mut(&mut self) -> Option<&mut ChaserBrain> {
        None
    }
    /// A new trial: forget the episode (captures, lock, the segment in progress), keep the
    /// tables.
    fn reset_episode(&mut self) {
        if let Some(b) = self.brain_mut() {
            b.reset_episode();
        }
    }
    /// The world jumped (a robot was put down elsewhere): a segment in progress ends
    /// unrewarded ([`ChaserBrain::interrupt`]).
    fn interrupt(&mut self) {
        if let Some(b) = self.brain_mut() {
            b.interrupt();
        }
    }
    /// Which tables learn (without a wrapped brain: none).
    fn mode(&self) -> Mode {
        self.brain().map_or(Mode::TEST, |b| b.mode)
    }
    /// Set which tables learn.
    fn set_mode(&mut self, mode: Mode) {
        if let Some(b) = self.brain_mut() {
            b.mode = mode;
        }
    }
    /// The avoidance table it acts on (a chip's as last read out; without a wrapped brain
    /// and unless stated: all zero).
    fn avoid_table(&self) -> &AvoidTable {
        self.brain().map_or(&NO_AVOID_TABLE, |b| b.avoid_table())
    }
    /// The follow table it acts on (None for a target, or without a wrapped brain).
    fn follow_table(&self) -> Option<&FollowTable> {
        self.brain().map(|b| b.follow_table())
    }
    /// Replace the tables (`follow` None: keep it).
    fn load_tables(&mut self, avoid: AvoidTable, follow: Option<FollowTable>) {
        if let Some(b) = self.brain_mut() {
            let f = follow.unwrap_or(*b.follow_table());
            b.load_tables(avoid, f);
        }
    }
}

/// The avoidance table of a controller that has none of its own.
static NO_AVOID_TABLE: AvoidTable = AvoidTable::zeroed();

/// Reaching an external controller's own type (`World::external_mut::<T>`).
pub trait AsAny {
    /// As `Any`.
    fn as_any(&self) -> &dyn Any;
    /// As `Any`, mutably.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// Cloning a boxed external controller (a cloned world gets its own copy; a controller that
/// stands for something outside, a chip or a serial line, decides what its copy shares).
pub trait CloneController {
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn ExternalController>;
}

impl<T: ExternalController + Clone + 'static> CloneController for T {
    fn clone_box(&self) -> Box<dyn ExternalController> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn ExternalController> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

impl Controller {
    /// One control step on the robot's readings.
    #[inline]
    pub(crate) fn step(
        &mut self,
        now: u32,
        raw: &Raw,
        advice: Option<FollowAction>,
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> Output {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.step(now, raw, advice, cfg, rng),
            Self::Onboard(Brain::Target(b)) => b.step(now, raw, cfg, rng),
            Self::External(x) => x.control_step(ControlInput {
                now_ms: now,
                raw,
                advice,
                config: cfg,
                rng,
            }),
        }
    }

    /// Which tables learn.
    pub fn mode(&self) -> Mode {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.mode,
            Self::Onboard(Brain::Target(b)) => b.mode,
            Self::External(x) => x.mode(),
        }
    }

    pub(crate) fn set_mode(&mut self, mode: Mode) {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.mode = mode,
            Self::Onboard(Brain::Target(b)) => b.mode = mode,
            Self::External(x) => x.set_mode(mode),
        }
    }

    /// The avoidance table.
    pub fn avoid_table(&self) -> &AvoidTable {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.avoid_table(),
            Self::Onboard(Brain::Target(b)) => b.avoid_table(),
            Self::External(x) => x.avoid_table(),
        }
    }

    /// The follow table (None for a target).
    pub fn follow_table(&self) -> Option<&FollowTable> {
        match self {
            Self::Onboard(Brain::Chaser(b)) => Some(b.follow_table()),
            Self::Onboard(Brain::Target(_)) => None,
            Self::External(x) => x.follow_table(),
        }
    }

    pub(crate) fn load_tables(&mut self, avoid: AvoidTable, follow: Option<FollowTable>) {
        match self {
            Self::Onboard(Brain::Chaser(b)) => {
                let f = follow.unwrap_or(*b.follow_table());
                b.load_tables(avoid, f);
            }
            Self::Onboard(Brain::Target(b)) => b.load_table(avoid),
            Self::External(x) => x.load_tables(avoid, follow),
        }
    }

    pub(crate) fn reset_episode(&mut self) {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.reset_episode(),
            Self::Onboard(Brain::Target(b)) => b.reset_episode(),
            Self::External(x) => x.reset_episode(),
        }
    }

    pub(crate) fn interrupt(&mut self) {
        match self {
            Self::Onboard(Brain::Chaser(b)) => b.interrupt(),
            Self::Onboard(Brain::Target(_)) => {}
            Self::External(x) => x.interrupt(),
        }
    }
}
