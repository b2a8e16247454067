//! The probe image of the robot programs' steps: the chaser's and the target's brain with
//! the robot's configuration (`cal::CONFIG`) and the firmware's own input conversion, the
//! code the robot programs run each tick (`src/probe_image.rs`, `teachbots_onboard::probe`).
#![no_std]
#![no_main]

#[cfg(not(any(feature = "atmega16", feature = "atmega328p")))]
compile_error!("select a board: --features atmega16 or --features atmega328p");

#[path = "../probe_image.rs"]
mod probe_image;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe extern "C" {
        fn teachbots_probe_has_a_panic_path() -> !;
    }
    unsafe { teachbots_probe_has_a_panic_path() }
}

#[avr_device::entry]
fn main() -> ! {
    probe_image::run::<true>()
}
