//! The robot program: the teachbots chaser on an ATmega16 (the ATmega8535's budget) or an
//! ATmega328P. See `firmware/README.md` for the pin maps and how to build and flash it.
//!
//! * A 32 ms control tick from a hardware timer; the CPU sleeps between ticks and bytes.
//! * Each tick: read the distance sensors and target sensors, the buttons; run the brain
//!   ([`Robot::control_step`]); drive the wheels and lights; write a byte of a pending EEPROM
//!   save.
//! * Between ticks: bytes received on the UART (interrupt, into a small ring) are fed to the
//!   protocol's receiver, which decodes each request into the one frame in RAM; the robot
//!   answers it in place, the reply is encoded into the receiver's own buffer and sent from
//!   there by the UART's data-register-empty interrupt (no byte is taken from the ring until
//!   it has gone: the protocol has one request outstanding at a time).
//!
//! All board-specific code is in `board/`; this file is the same for both boards.
#![no_std]
#![no_main]
#![cfg_attr(target_arch = "avr", feature(abi_avr_interrupt, asm_experimental_arch))]

#[cfg(not(any(feature = "atmega16", feature = "atmega328p")))]
compile_error!("select a board: --features atmega16 or --features atmega328p");

mod board;
mod shared;

use teachbots_firmware::robot::Robot;
use teachbots_link::wire::Receiver;

use shared::{RX, TX};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Defined nowhere: a panic path left anywhere in the program fails the link (as in
    // checks/nostd), so the robot provably never panics.
    unsafe extern "C" {
        fn teachbots_firmware_has_a_panic_path() -> !;
    }
    unsafe { teachbots_firmware_has_a_panic_path() }
}

/// The robot: brain, advice, buttons, save state (static, built at compile time: no
/// robot-sized value on the stack).
static mut ROBOT: Robot = Robot::new();
/// The link's receiver: each request is read in its buffer, and the reply encoded and sent
/// from there.
static mut RECEIVER: Receiver = Receiver::new();

#[avr_device::entry]
fn main() -> ! {
    let mut eeprom = board::Eeprom::take();
    // SAFETY: the robot and the receiver are used by the main loop only (never by an
    // interrupt), and this is the only place that takes them.
    let (robot, rx) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(ROBOT),
            &mut *core::ptr::addr_of_mut!(RECEIVER),
        )
    };
    robot.restore(&mut eeprom);
    board::init();
    let mut ticks_done = shared::ticks();
    unsafe { avr_device::interrupt::enable() };
    loop {
        // Received bytes: only while no reply is being sent (the protocol has one request
        // outstanding at a time, so the host waits for the reply before it sends again).
        while !TX.busy() {
            let Some(b) = RX.pop() else { break };
            if let Some(reply) = robot.receive(rx, b) {
                // The reply goes out of the receiver's own buffer (free until the next frame).
                TX.start(reply);
                board::start_tx();
            }
        }
        let now = shared::ticks();
        if now != ticks_done {
            ticks_done = now;
            let readings = board::read();
            let out = robot.control_step(&readings);
            board::output(out.motor, out.lights);
            robot.eeprom_work(&mut eeprom);
            shared::mark_step(robot.step_number());
        }
        board::sleep_unless(|| shared::ticks() != ticks_done || (!TX.busy() && !RX.is_empty()));
    }
}
