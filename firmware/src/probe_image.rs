//! The probe image's mailbox and loop, shared by the two probe images (`src/bin/probe.rs`,
//! the brains with any configuration; `src/bin/probe_robot.rs`, the robot programs' steps).
//!
//! The harness writes a command (`teachbots_onboard::probe`) into `PROBE_IN` and sets
//! `PROBE_STATUS` to 1; the image runs it, writes the answer to `PROBE_OUT`, its length to
//! `PROBE_OUT_LEN`, and sets the status to 3. While the brain's step runs, the status is 2,
//! so the harness counts exactly the step's cycles.

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use core::sync::atomic::{Ordering, compiler_fence};

use teachbots_onboard::probe::{MAX_ANSWER, MAX_COMMAND, Probe};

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

/// The image's loop: `ROBOT` picks the robot programs' steps (7, 8) or the generic ones
/// (4, 5).
pub fn run<const ROBOT: bool>() -> ! {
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
        let n = state.run_marked::<ROBOT>(cmd, out, status);
        unsafe { write_volatile(addr_of_mut!(PROBE_OUT_LEN), n as u8) };
        compiler_fence(Ordering::SeqCst);
        status(3);
    }
}
