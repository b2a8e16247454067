//! The robot program of a teachbots **chaser** on an ATmega16 (the ATmega8535's budget) or an
//! ATmega328P; `src/bin/target.rs` is the target's. See `firmware/README.md` for the pin maps
//! and how to build and flash it, and [`program`] for what it does each tick.
//!
//! All board-specific code is in `board/`; this file is the same for both boards.
#![no_std]
#![no_main]
#![cfg_attr(target_arch = "avr", feature(abi_avr_interrupt, asm_experimental_arch))]

#[cfg(not(any(feature = "atmega16", feature = "atmega328p")))]
compile_error!("select a board: --features atmega16 or --features atmega328p");

mod board;
mod program;
mod shared;

#[cfg(not(feature = "teach"))]
use teachbots_brain::ChaserBrain;
use teachbots_firmware::link::Link;
use teachbots_firmware::robot::Robot;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Defined nowhere: a panic path left anywhere in the program fails the link (as in
    // checks/nostd), so the robot provably never panics.
    unsafe extern "C" {
        fn teachbots_firmware_has_a_panic_path() -> !;
    }
    unsafe { teachbots_firmware_has_a_panic_path() }
}

/// The robot's brain: the chaser's, or in the image for teaching (`--features teach`) the
/// chaser with captures and escape off, `follow-training`'s settings.
#[cfg(not(feature = "teach"))]
type ThisBrain = ChaserBrain;
#[cfg(feature = "teach")]
type ThisBrain = teachbots_firmware::brains::TeachChaser;

/// The robot: brain, advice, buttons, save state. All zero, so in `.bss` (no image of it in
/// flash), and made [`Robot::new`] at run time by [`Robot::power_on_from_zero`] (no
/// robot-sized value on the stack).
// SAFETY: every field of a `Robot` is valid all zero (const evaluation checks it).
static mut ROBOT: Robot<ThisBrain> = unsafe { core::mem::zeroed() };
/// The link's receiver: each request is read in its buffer, and the reply encoded and sent
/// from there.
static mut RECEIVER: Link = Link::new();

#[avr_device::entry]
fn main() -> ! {
    // SAFETY: the robot and the receiver are used by the main loop only (never by an
    // interrupt), and this is the only place that takes them.
    let (robot, rx) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(ROBOT),
            &mut *core::ptr::addr_of_mut!(RECEIVER),
        )
    };
    robot.power_on_from_zero();
    program::run(robot, rx)
}
