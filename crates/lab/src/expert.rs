//! The hand-written expert controller (E4's yardstick): proportional steering on the locator's
//! `cos φ × 100` and speed by distance, from the same receivers the brain uses.
//!
//! [`ExpertChaser`] is an external controller in the chaser's slot: the chaser's own brain
//! still perceives, locks on to a target, counts the capture hold and transmits (the capture
//! protocol is the brain's), and whenever a target is locked the expert's command replaces
//! the brain's wheel command. One brain, one output: the robot does and sends what it returns.

use teachbots_brain::{
    ChaserBrain, Config, MotorCommand, NO_ID, Output, Raw, SensorModel, locator,
};
use teachbots_sim::{ControlInput, Controller, ExternalController, Kind, SimError, World};

/// Steering gain: turn (percent, each wheel opposite) per unit of `cos φ × 100`, as a
/// fraction `TURN_NUM / TURN_DEN`.
pub const TURN_NUM: i32 = 2;
/// See [`TURN_NUM`].
pub const TURN_DEN: i32 = 3;
/// The largest turn, percent.
pub const MAX_TURN: i32 = 60;
/// The distance the expert closes in to, cm (it stops there).
pub const STAND_OFF_CM: i32 = 14;
/// Forward speed per cm beyond the stand-off, percent (less while turning).
pub const SPEED_PER_CM: i32 = 6;

/// The expert's wheels for a chaser whose brain is locked on to a target it hears on the
/// pair receivers: None (the brain's own command: its avoidance, or no lock) otherwise.
pub fn expert_command(brain: &ChaserBrain, raw: &Raw, cfg: &Config) -> Option<MotorCommand> {
    let lock = brain.locked();
    if lock == NO_ID {
        return None;
    }
    let SensorModel::Pair(cal) = cfg.sense.model else {
        return None;
    };
    let ch = raw.ir.channels().iter().find(|ch| ch.carrier == lock)?;
    let fix = locator::locate(ch.strength[0], ch.strength[1], &cal)?;
    let turn = (i32::from(fix.cos100) * TURN_NUM / TURN_DEN).clamp(-MAX_TURN, MAX_TURN);
    let fwd = ((i32::from(fix.distance) - STAND_OFF_CM) * SPEED_PER_CM).clamp(0, 100)
        * (100 - turn.abs())
        / 100;
    let left = (fwd - turn).clamp(-100, 100) as i8;
    let right = (fwd + turn).clamp(-100, 100) as i8;
    Some(MotorCommand { left, right })
}

/// A chaser driven by the expert (its own brain inside, for perception and capture).
#[derive(Clone, Debug)]
pub struct ExpertChaser {
    brain: ChaserBrain,
}

impl ExpertChaser {
    /// The expert around this brain.
    pub fn new(brain: ChaserBrain) -> Self {
        Self { brain }
    }

    /// Put the expert in the slot of every chaser of `w` that still runs its own brain.
    pub fn install(w: &mut World) -> Result<(), SimError> {
        for i in 0..w.robots().len() {
            let r = &w.robots()[i];
            if r.kind() != Kind::Chaser {
                continue;
            }
            if let Some(brain) = r.chaser().copied() {
                w.set_controller(i, Controller::External(Box::new(Self::new(brain))))?;
            }
        }
        Ok(())
    }
}

impl ExternalController for ExpertChaser {
    fn control_step(&mut self, input: ControlInput<'_>) -> Output {
        let mut out = self.brain.step(
            input.now_ms,
            input.raw,
            input.advice,
            input.config,
            input.rng,
        );
        if let Some(cmd) = expert_command(&self.brain, input.raw, input.config) {
            out.motor = cmd;
        }
        out
    }
    fn brain(&self) -> Option<&ChaserBrain> {
        Some(&self.brain)
    }
    fn brain_mut(&mut self) -> Option<&mut ChaserBrain> {
        Some(&mut self.brain)
    }
    fn describe(&self) -> String {
        "the hand-written expert (proportional steering; the brain perceives and captures)".into()
    }
}
