//! Experiments' code at fixed points of every step, as ARGoS's loop functions
//! (`CLoopFunctions::PreStep`/`PostStep`, called by `CSpace::Update`): nobody writes a loop of
//! their own around the world. A teacher pressing the remote, the lab's hand on the training
//! target, a tally of what the chaser did, a trial's end: each is a [`StepHooks`].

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

impl World {
    /// One control step with `hooks` around it; returns the captures of the step.
    pub fn step_with(&mut self, hooks: &mut dyn StepHooks) -> Result<usize, SimError> {
        hooks.pre_step(self)?;
        let captures = self.step();
        hooks.post_step(self)?;
        Ok(captures)
    }

    /// Step with `hooks` until they say the run is finished or `max_steps` steps have run;
    /// returns the steps run.
    pub fn run_with(&mut self, hooks: &mut dyn StepHooks, max_steps: u64) -> Result<u64, SimError> {
        let mut n = 0;
        while n < max_steps {
            self.step_with(hooks)?;
            n += 1;
            if hooks.finished(self) {
                break;
            }
        }
        Ok(n)
    }
}
