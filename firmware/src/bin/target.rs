//! The robot program of a teachbots **target**: it only avoids obstacles (its avoidance table
//! learns in learning mode), transmits its payload, and stops once a chaser's payload names
//! it as its captive. The same boards, pins, tick, link protocol and EEPROM records as the
//! chaser's program (`src/main.rs`); its target sensors and the teacher's buttons are unused.
#![no_std]
#![no_main]
#![cfg_attr(target_arch = "avr", feature(abi_avr_interrupt, asm_experimental_arch))]

#[cfg(not(any(feature = "atmega16", feature = "atmega328p")))]
compile_error!("select a board: --features atmega16 or --features atmega328p");

#[path = "../board/mod.rs"]
mod board;
#[path = "../program.rs"]
mod program;
#[path = "../shared.rs"]
mod shared;

use teachbots_brain::TargetBrain;
use teachbots_onboard::link::Link;
use teachbots_onboard::robot::Robot;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Defined nowhere: a panic path left anywhere in the program fails the link.
    unsafe extern "C" {
        fn teachbots_target_has_a_panic_path() -> !;
    }
    unsafe { teachbots_target_has_a_panic_path() }
}

static mut ROBOT: Robot<TargetBrain> = Robot::new();
static mut RECEIVER: Link = Link::new();

#[avr_device::entry]
fn main() -> ! {
    // SAFETY: used by the main loop only, and taken only here.
    let (robot, rx) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(ROBOT),
            &mut *core::ptr::addr_of_mut!(RECEIVER),
        )
    };
    program::run(robot, rx)
}
