//! The one loop around the world, and experiments' code at fixed points of every step, as
//! ARGoS's loop functions (`CLoopFunctions::PreStep`/`PostStep`/`IsExperimentFinished`, called
//! by `CSimulator::Execute`): nobody writes a loop of their own around the world. A teacher
//! pressing the remote, the lab's hand on the training target, a tally of what the chaser did,
//! a trial's end: each is a [`StepHooks`], and [`World::run`] steps the world with them for as
//! long as an [`Until`] says.

use super::{SimError, World};

/// Hooks around [`World::step`].
pub trait StepHooks {
    /// Before the step: set advice, move a robot by hand, override wheels.
    fn pre_step(&mut self, _world: &mut World) -> Result<(), SimError> {
        Ok(())
    }
    /// After the step: read what happened.
    fn post_step(&mut self, _world: &mut World) -> Result<(), SimError> {
        Ok(())
    }
    /// Whether the run is over (asked after each step's `post_step`).
    fn finished(&self, _world: &World) -> bool {
        false
    }
}

/// No hooks: the world on its own.
impl StepHooks for () {}

/// Two sets of hooks, `.0`'s before `.1`'s at each point; finished when either says so.
impl<A: StepHooks, B: StepHooks> StepHooks for (A, B) {
    fn pre_step(&mut self, w: &mut World) -> Result<(), SimError> {
        self.0.pre_step(w)?;
        self.1.pre_step(w)
    }
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        self.0.post_step(w)?;
        self.1.post_step(w)
    }
    fn finished(&self, w: &World) -> bool {
        self.0.finished(w) || self.1.finished(w)
    }
}

impl<H: StepHooks + ?Sized> StepHooks for &mut H {
    fn pre_step(&mut self, w: &mut World) -> Result<(), SimError> {
        (**self).pre_step(w)
    }
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        (**self).post_step(w)
    }
    fn finished(&self, w: &World) -> bool {
        (**self).finished(w)
    }
}

/// An observer: a closure called with the world after every step (a post-step hook that only
/// reads).
pub struct Observe<F>(pub F);

impl<F: FnMut(&World)> StepHooks for Observe<F> {
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        (self.0)(w);
        Ok(())
    }
}

/// How long a [`World::run`] goes on. Whatever the variant, the run also ends as soon as its
/// hooks say [`finished`](StepHooks::finished).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Until {
    /// This many control steps.
    Steps(u64),
    /// This much simulated time, made whole control steps by [`World::steps_for`].
    Seconds(f64),
    /// Until every target is captured ([`World::all_captured`]), but at most this many
    /// seconds (made steps by [`World::steps_for`]).
    Finished(f64),
}

/// What a [`World::run`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Ran {
    /// Control steps run.
    pub steps: u64,
    /// Captures listed during the run.
    pub captures: usize,
    /// Whether it ended before its limit: the hooks said finished, or (for
    /// [`Until::Finished`]) every target was captured.
    pub finished: bool,
}

impl World {
    /// The control steps that `seconds` of simulated time take: the one rounding rule of every
    /// duration given in seconds (a learning time, a test, a trial's limit, `teachbots run
    /// --seconds`). The time is taken to the nearest millisecond, then rounded up to whole
    /// control steps, so a run covers at least the time asked and a time that is a whole
    /// number of steps (300 s of 32 ms steps: 9,375) is exactly that many. Negative or NaN
    /// times are no steps.
    pub fn steps_for(&self, seconds: f64) -> u64 {
        let ms = (seconds * 1000.0).round();
        if ms.is_nan() || ms <= 0.0 {
            return 0;
        }
        (ms as u64).div_ceil(u64::from(self.step_ms().max(1)))
    }

    /// Step with `hooks` around every step for as long as `until` says: the one loop around
    /// the world. Every measure of the lab, the CLI's `run` and `bench`, and Python's worlds
    /// and environments are hooks of this loop.
    pub fn run(&mut self, until: Until, mut hooks: impl StepHooks) -> Result<Ran, SimError> {
        let (limit, all_captured) = match until {
            Until::Steps(n) => (n, false),
            Until::Seconds(s) => (self.steps_for(s), false),
            Until::Finished(s) => (self.steps_for(s), true),
        };
        let mut ran = Ran::default();
        if all_captured && self.all_captured() {
            ran.finished = true;
            return Ok(ran);
        }
        while ran.steps < limit {
            hooks.pre_step(self)?;
            ran.captures += self.step();
            hooks.post_step(self)?;
            ran.steps += 1;
            if hooks.finished(self) || (all_captured && self.all_captured()) {
                ran.finished = true;
                break;
            }
        }
        Ok(ran)
    }
}
