//! A chip served on a serial line: the robot program's UART on the robot's end of a pty (or
//! any serial port), in real time × a speed.

use std::io::{self, ErrorKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::SerialPort;

/// The control step, in ms (Webots' default basic time step, as in the paper; the robot
/// program's `cal::STEP_MS`).
pub const STEP_MS: u32 = teachbots_onboard::cal::STEP_MS;

/// What [`serve`] runs: something that takes a 32 ms control step (the robot program and the
/// world it lives in) and exchanges the bytes of the serial line with the program's UART.
pub trait SerialRobot {
    /// One control step of the robot and its world.
    fn control_step(&mut self);
    /// Bytes received on the line, for the program's UART; the bytes it has sent since the
    /// last call (its replies among them) are appended to `out`.
    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>);
    /// Bytes the program sent by itself since the last call (while it ran its control
    /// step), appended to `out`.
    fn sent(&mut self, _out: &mut Vec<u8>) {}
}

/// Run `robot` in real time × `speed` on a serial port (the robot's end of a pty), answering
/// requests, until `stop` is set or `max_steps` steps have run.
pub fn serve(
    robot: &mut dyn SerialRobot,
    port: &mut dyn SerialPort,
    speed: f64,
    stop: &AtomicBool,
    max_steps: Option<u32>,
) -> io::Result<()> {
    if !(speed.is_finite() && (0.001..=1000.0).contains(&speed)) {
        return Err(io::Error::new(
            ErrorKind::InvalidInput,
            format!("speed {speed} is outside 0.001..=1000"),
        ));
    }
    let period = Duration::from_secs_f64(f64::from(STEP_MS) / 1000.0 / speed);
    let mut next = Instant::now() + period;
    let mut buf = [0_u8; 256];
    let mut out = Vec::new();
    let mut run = 0_u32;
    while !stop.load(Ordering::Relaxed) && max_steps.is_none_or(|m| run < m) {
        let now = Instant::now();
        if now >= next {
            robot.control_step();
            robot.sent(&mut out);
            if !out.is_empty() {
                port.write_all(&out)?;
                out.clear();
            }
            run = run.saturating_add(1);
            next += period;
            // Fell far behind (suspended, overloaded): skip, do not race to catch up.
            if now > next + 4 * period {
                next = now + period;
            }
            continue;
        }
        let wait = (next - now).clamp(Duration::from_micros(200), Duration::from_millis(5));
        port.set_timeout(wait)?;
        match port.read(&mut buf) {
            Ok(n) => {
                robot.receive(buf.get(..n).unwrap_or(&[]), &mut out);
                if !out.is_empty() {
                    port.write_all(&out)?;
                    out.clear();
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// A world with a chip in robot `index`'s controller slot ([`crate::ChipController`]),
/// served as it is: each control step is one step of the world; the line goes to the chip's
/// UART. (`teachbots emulate` serves a teaching session instead, the training target moving
/// as for a person.)
#[derive(Debug)]
pub struct WorldChip {
    /// The world.
    pub world: teachbots_sim::World,
    /// The robot whose slot holds the chip.
    pub index: usize,
}

impl WorldChip {
    /// The chip's controller.
    pub fn controller(&mut self) -> Option<&mut crate::ChipController> {
        self.world.external_mut::<crate::ChipController>(self.index)
    }
}

impl SerialRobot for WorldChip {
    fn control_step(&mut self) {
        if let Err(e) = self.world.run(teachbots_sim::Until::Steps(1), ()) {
            eprintln!("teachbots-chip: the world's step failed: {e}");
        }
    }
    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        if let Some(c) = self.controller() {
            c.chip_mut().uart_send(bytes);
            out.extend(c.chip_mut().uart_take());
        }
    }
    fn sent(&mut self, out: &mut Vec<u8>) {
        if let Some(c) = self.controller() {
            out.extend(c.chip_mut().uart_take());
        }
    }
}
