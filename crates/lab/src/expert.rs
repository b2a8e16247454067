//! The hand-written expert controller (E4's yardstick): proportional steering on the locator's
//! `cos φ × 100` and speed by distance, from the same receivers the brain uses.

use teachbots_brain::{MotorCommand, NO_ID, SensorModel, locator};
use teachbots_sim::World;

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
