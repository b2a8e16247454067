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
use teachbots_onboard::link::Link;
use teachbots_onboard::robot::Robot;

// The interrupt vectors and the start-up code (the program is linked with `-nostartfiles`,
// `build.rs`, in place of avr-libc's `crt<mcu>.o`): the vector table ends at the last
// interrupt the program enables (the tick's timer, the UART's receive and data-register-empty
// interrupts), so the program's code starts where the unused vectors after it would be
// (atmega16: 8 of 21 vectors, 32 B; atmega328p: 6 of 26, 24 B). Each unused vector below the
// last jumps to the reset vector, as avr-libc's do (straight, not through a `__bad_interrupt`);
// the ones cut off are never enabled. The start-up is avr-libc's own (`.init2`: the zero
// register, SREG and the stack pointer; libgcc's `.init4` clears `.bss`; `.init9` enters
// `main`), without its `exit`, and without copying `.data`: the program has none (its statics
// start at zero, `.bss`).
#[cfg(target_arch = "avr")]
macro_rules! vectors_and_start_up {
    ($ramend:expr, $($vector:literal),+) => {
        core::arch::global_asm!(
            ".section .vectors,\"ax\",@progbits",
            ".global __vectors",
            "__vectors:",
            "jmp __init",
            $(concat!("jmp ", $vector),)+
            ".section .init0,\"ax\",@progbits",
            ".weak __init",
            "__init:",
            ".section .init2,\"ax\",@progbits",
            "clr r1",
            "out 0x3f, r1",
            "ldi r28, {lo}",
            "ldi r29, {hi}",
            "out 0x3e, r29",
            "out 0x3d, r28",
            // No `.data` to copy (`build.rs` fails the link if there is any): this empty
            // `__do_copy_data` keeps libgcc's copy loop, which compiler-builtins asks for,
            // out of the image.
            ".section .init4,\"ax\",@progbits",
            ".global __do_copy_data",
            "__do_copy_data:",
            ".section .init9,\"ax\",@progbits",
            "jmp main",
            lo = const ($ramend as u16) & 0xFF,
            hi = const ($ramend as u16) >> 8,
        );
    };
}
// ATmega16: TIMER2_COMP is vector 3, USART_RXC 11, USART_UDRE 12.
#[cfg(all(target_arch = "avr", feature = "atmega16"))]
vectors_and_start_up!(
    0x045F,
    "__vectors",
    "__vectors",
    "__vector_3",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vector_11",
    "__vector_12"
);
// ATmega328P: TIMER2_COMPA is vector 7, USART_RX 18, USART_UDRE 19.
#[cfg(all(target_arch = "avr", feature = "atmega328p"))]
vectors_and_start_up!(
    0x08FF,
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vector_7",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vectors",
    "__vector_18",
    "__vector_19"
);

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
type ThisBrain = teachbots_onboard::brains::TeachChaser;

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
