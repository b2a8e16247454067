//! The wheels' drive: a speed in percent to a PWM compare value and a direction pin, the
//! same for both boards (`board/` writes them to the registers; processor in the loop reads
//! them back with this very function's inverse, `teachbots_simavr::pil::wheel_speed`).

use teachbots_brain::MotorCommand;

use crate::cal;

/// A wheel's PWM compare value and direction (true = backwards) for a speed in percent.
pub fn wheel(v: i8) -> (u8, bool) {
    let duty = u16::from(v.unsigned_abs().min(100)) * cal::PWM_FULL / 100;
    (duty.min(255) as u8, v < 0)
}

/// Both wheels.
pub fn wheels(m: MotorCommand) -> ((u8, bool), (u8, bool)) {
    (wheel(m.left), wheel(m.right))
}
