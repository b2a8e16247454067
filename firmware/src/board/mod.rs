//! The boards: registers through the `avr-device` crate. Each board module implements the
//! same interface, [`teachbots_onboard::pins::Board`] (set-up, readings, outputs, the UART's
//! transmit start, the EEPROM), as [`This`], and has its own interrupts; its pins are its
//! table in [`teachbots_onboard::pins`].

/// The board's type and its [`Board`](teachbots_onboard::pins::Board) implementation: the
/// module's own `init`, `read`, `output`, `start_tx` and `Eeprom`, with its pin map.
macro_rules! board {
    ($name:ident, $map:expr) => {
        /// The board: the robot program's calls, as [`pins::Board`] says them.
        pub struct $name;

        impl pins::Board for $name {
            const PINS: &'static pins::Map = $map;
            type Eeprom = Eeprom;
            #[inline(always)]
            fn init(id: u8) {
                init(id);
            }
            #[inline(always)]
            fn read(r: &mut Readings) {
                read(r);
            }
            #[inline(always)]
            fn output(m: MotorCommand, l: Lights) {
                output(m, l);
            }
            #[inline(always)]
            fn start_tx() {
                start_tx();
            }
            #[inline(always)]
            fn eeprom() -> Eeprom {
                Eeprom
            }
        }
    };
}
use board;

/// The peripherals a board module uses (`$chip`'s `$p`, ...), as a struct of the chip's
/// zero-sized register blocks, and `dp()`, which steals them one by one: avr-device's
/// `Peripherals::steal` also sets its "taken" flag, a store to SRAM at each of the program's
/// `dp()` calls (40 B of the atmega16 chaser's flash).
macro_rules! peripherals {
    ($chip:ident: $($p:ident),+) => {
        #[allow(non_snake_case)]
        struct Peripherals {
            $($p: avr_device::$chip::$p,)+
        }

        fn dp() -> Peripherals {
            // SAFETY: single-core; each register is used by one context (main loop or one
            // interrupt).
            unsafe {
                Peripherals {
                    $($p: avr_device::$chip::$p::steal(),)+
                }
            }
        }
    };
}
use peripherals;

#[cfg(feature = "atmega16")]
mod atmega16;
#[cfg(feature = "atmega16")]
pub use atmega16::Atmega16 as This;

#[cfg(feature = "atmega328p")]
mod atmega328p;
#[cfg(feature = "atmega328p")]
pub use atmega328p::Atmega328p as This;

pub use teachbots_onboard::wheels::wheels;

/// Sleep (idle: timers and the UART keep running) unless `wake` already holds; an interrupt
/// that makes it hold cannot slip in between the check and the sleep, because `sei` takes
/// effect only after the instruction that follows it (`sleep`).
pub fn sleep_unless(wake: impl Fn() -> bool) {
    avr_device::interrupt::disable();
    if wake() {
        // SAFETY: the main loop runs with interrupts enabled.
        unsafe { avr_device::interrupt::enable() };
    } else {
        // SAFETY: as above; `sei; sleep` is the race-free idiom.
        unsafe { core::arch::asm!("sei", "sleep") };
    }
}
