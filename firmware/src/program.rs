//! The robot program's main loop, the same for the chaser (`src/main.rs`) and the target
//! (`src/bin/target.rs`) and for both boards:
//!
//! * a 32 ms control tick from a hardware timer; the CPU sleeps between ticks and bytes;
//! * each tick: read the distance sensors, target sensors and buttons, and take the IR
//!   payload heard ([`shared::ir_heard`]); run the brain ([`Robot::control_step`]); drive
//!   the wheels and lights and publish the payload to transmit ([`shared::ir_publish`]);
//!   write a byte of a pending EEPROM save;
//! * between ticks: bytes received on the UART (interrupt, into a small ring) are fed to the
//!   protocol's receiver, which reads each request in its own buffer; the robot answers it,
//!   the reply is encoded into the same buffer and sent from there by the UART's
//!   data-register-empty interrupt (no byte is taken from the ring until it has gone: the
//!   protocol has one request outstanding at a time).

use teachbots_onboard::brains::Brain;
use teachbots_onboard::inputs::Readings;
use teachbots_onboard::link::Link;
use teachbots_onboard::pins::Board;
use teachbots_onboard::robot::Robot;

use crate::board::{self, This};
use crate::shared::{self, RX, TX};

// What this image is built as, for a harness to read from the ELF: absolute symbols, which
// take no flash and no RAM (`cal::image_config` gives the settings they name).
#[cfg(target_arch = "avr")]
core::arch::global_asm!(
    ".globl TEACHBOTS_TONES",
    ".set TEACHBOTS_TONES, {tones}",
    ".globl TEACHBOTS_TEACH",
    ".set TEACHBOTS_TEACH, {teach}",
    ".globl TEACHBOTS_STEP_MS",
    ".set TEACHBOTS_STEP_MS, {step}",
    tones = const cfg!(feature = "tones") as u8,
    teach = const cfg!(feature = "teach") as u8,
    step = const teachbots_onboard::cal::STEP_MS,
);

/// Run the robot program (never returns). `robot` and `rx` are the program's statics,
/// used by the main loop only (never by an interrupt).
pub fn run<B: Brain>(robot: &mut Robot<B>, rx: &mut Link) -> ! {
    shared::no_step_yet();
    let mut eeprom = This::eeprom();
    robot.restore(&mut eeprom, rx);
    shared::ir_publish(robot.last().payload);
    This::init(B::ID);
    let mut ticks_done = shared::ticks();
    let mut readings = Readings::default();
    unsafe { avr_device::interrupt::enable() };
    loop {
        // Received bytes: only while no reply is being sent (the protocol has one request
        // outstanding at a time, so the host waits for the reply before it sends again).
        while !TX.busy() {
            let Some(b) = RX.pop() else { break };
            if let Some(reply) = robot.receive(rx, b) {
                // The reply goes out of the receiver's own buffer (free until the next frame).
                TX.start(reply);
                This::start_tx();
            }
        }
        let now = shared::ticks();
        if now != ticks_done {
            ticks_done = now;
            This::read(&mut readings);
            let out = robot.control_step(&readings, shared::ir_heard());
            This::output(out.motor, out.lights);
            shared::ir_publish(out.payload);
            robot.report_with(shared::publish_report);
            robot.eeprom_work(&mut eeprom);
            shared::mark_step(robot.step_number());
        }
        board::sleep_unless(|| shared::ticks() != ticks_done || (!TX.busy() && !RX.is_empty()));
    }
}
