//! The probe image: the brain behind a mailbox in SRAM, for the simulator harness
//! (`firmware/harness`): the differential test against the host and the cycle counts.
//!
//! The harness writes a command (`teachbots_firmware::probe`) into `PROBE_IN` and sets
//! `PROBE_STATUS` to 1; the image runs it, writes the answer to `PROBE_OUT`, its length to
//! `PROBE_OUT_LEN`, and sets the status to 3. While the brain's step runs, the status is 2,
//! so the harness counts exactly the step's cycles.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use core::sync::atomic::{Ordering, compiler_fence};

use teachbots_firmware::probe::{MAX_ANSWER, MAX_COMMAND, Probe};

#[cfg(not(any(feature = "atmega16", feature = "atmega328p")))]
compile_error!("select a board: --features atmega16 or --features atmega328p");

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe extern "C" {
        fn teachbots_probe_has_a_panic_path() -> !;
    }
    unsafe { teachbots_probe_has_a_panic_path() }
}

/// 0 idle, 1 command written (harness), 2 brain step running, 3 answer ready.
#[unsafe(no_mangle)]
static mut PROBE_STATUS: u8 = 0;
#[unsafe(no_mangle)]
static mut PROBE_IN: [u8; MAX_COMMAND] = [0; MAX_COMMAND];
#[unsafe(no_mangle)]
static mut PROBE_OUT: [u8; MAX_ANSWER] = [0; MAX_ANSWER];
#[unsafe(no_mangle)]
static mut PROBE_OUT_LEN: u8 = 0;

static mut STATE: Probe = Probe::new();

fn status(s: u8) {
    // SAFETY: a byte the harness reads between instructions.
    unsafe { write_volatile(addr_of_mut!(PROBE_STATUS), s) }
}

#[avr_device::entry]
fn main() -> ! {
    // SAFETY: only this loop uses the probe state and the buffers, between the harness's
    // writes (status 1) and reads (status 3).
    let (state, cmd, out) = unsafe {
        (
            &mut *addr_of_mut!(STATE),
            &*addr_of!(PROBE_IN),
            &mut *addr_of_mut!(PROBE_OUT),
        )
    };
    loop {
        while unsafe { read_volatile(addr_of!(PROBE_STATUS)) } != 1 {}
        // The harness wrote the command before the status: read it only now (and the answer
        // is complete before the status says so). The buffers are used where they are, with
        // no copy on the stack.
        compiler_fence(Ordering::SeqCst);
        let n = state.run_marked(cmd, out, status);
        unsafe { write_volatile(addr_of_mut!(PROBE_OUT_LEN), n as u8) };
        compiler_fence(Ordering::SeqCst);
        status(3);
    }
}
