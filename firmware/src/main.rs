//! The robot program: the teachbots chaser on an ATmega16 (the ATmega8535's budget) or an
//! ATmega328P. See `firmware/README.md` for the pin maps and how to build and flash it.
//!
//! * A 32 ms control tick from a hardware timer; the CPU sleeps between ticks and bytes.
//! * Each tick: read the distance sensors and target sensors, the buttons; run the brain
//!   ([`Robot::control_step`]); drive the wheels and lights; write a byte of a pending EEPROM
//!   save.
//! * Between ticks: bytes received on the UART (interrupt, into a small ring) are fed to the
//!   protocol's receiver; a reply is encoded into the one transmit buffer and sent by the
//!   UART's data-register-empty interrupt.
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
use teachbots_link::wire::{Frame, Message, Receiver};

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

static mut RECEIVER: Receiver = Receiver::new();
/// The one frame in RAM: each request is decoded into it and answered in place.
static mut FRAME: Frame = Frame::new(0, Message::GetState);

#[avr_device::entry]
fn main() -> ! {
    let mut eeprom = board::Eeprom::take();
    let mut robot = Robot::new(&mut eeprom);
    board::init();
    // SAFETY: the receiver is used by the main loop only (never by an interrupt).
    let rx = unsafe { &mut *core::ptr::addr_of_mut!(RECEIVER) };
    // SAFETY: as the receiver.
    let frame = unsafe { &mut *core::ptr::addr_of_mut!(FRAME) };
    let mut ticks_done = shared::ticks();
    unsafe { avr_device::interrupt::enable() };
    loop {
        // Received bytes: only while no reply is being sent (the protocol has one request
        // outstanding at a time, so the host waits for the reply before it sends again).
        while !TX.busy() {
            let Some(b) = RX.pop() else { break };
            if TX.with(|tx| robot.receive(rx, b, frame, tx)) {
                TX.start();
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
