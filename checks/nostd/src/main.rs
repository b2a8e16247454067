//! Builds only if teachbots-brain is really `no_std` and has no panic path.
//!
//! * `#![no_std]`: if the brain (or anything it depends on) pulled in `std`, this crate would
//!   have two panic handlers / a missing `std` for the target and fail to build.
//! * The panic handler calls a function that is declared but defined nowhere. In a release
//!   build (LTO, opt-level 3) every panic path that survives optimisation references it, so the
//!   link fails if the brain can panic on any input the compiler cannot rule out.
//! * The inputs are read through volatile loads so that nothing is constant-folded away.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use teachbots_brain::{
    ChaserBrain, DEFAULT_CONFIG, FollowAction, FollowTable, IrChannel, Mode, Payload, QTable, Raw,
    TargetBrain, XorShift32,
};

unsafe extern "C" {
    /// Defined nowhere: any reference to it is a panic path left in the brain.
    fn teachbots_brain_has_a_panic_path() -> !;
}

/// Leave through the Linux `exit` system call (no C library is linked).
fn exit(code: i32) -> ! {
    unsafe {
        core::arch::asm!("syscall", in("rax") 60_usize, in("rdi") code as usize, options(noreturn))
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe { teachbots_brain_has_a_panic_path() }
}

static mut INPUT: [u32; 16] = [0; 16];
static mut OUTPUT: [i32; 4] = [0; 4];

fn input(i: usize) -> u32 {
    unsafe { read_volatile(addr_of!(INPUT).cast::<u32>().add(i % 16)) }
}

// The process entry: align the stack as the System V ABI expects at a call, then run.
core::arch::global_asm!(
    ".globl _start",
    "_start:",
    "xor rbp, rbp",
    "and rsp, -16",
    "call teachbots_check_main",
    "ud2",
);

#[unsafe(no_mangle)]
pub extern "C" fn teachbots_check_main() -> ! {
    let mut rng = XorShift32::new(input(0));
    let mut chaser = ChaserBrain::new(input(1) as u8, QTable::zeroed(), FollowTable::zeroed());
    chaser.mode = Mode {
        learn_avoid: input(2) & 1 != 0,
        learn_follow: input(2) & 2 != 0,
    };
    let mut target = TargetBrain::new(input(3) as u8, QTable::zeroed());
    let mut raw = Raw::default();
    let mut sum = 0_i32;
    for t in 0..1000_u32 {
        raw.distance = (input(4) ^ t).to_le_bytes();
        raw.ir.clear();
        let _ = raw.ir.push(IrChannel {
            carrier: input(5) as u8,
            strength: [input(6), input(7), input(8)],
            payload: Some(Payload {
                from: input(9) as u8,
                captive: input(10) as u8,
            }),
        });
        let advice = FollowAction::from_index(input(11) as usize);
        let out = chaser.step(t.wrapping_mul(32), &raw, advice, &DEFAULT_CONFIG, &mut rng);
        let out2 = target.step(t.wrapping_mul(32), &raw, &DEFAULT_CONFIG, &mut rng);
        sum = sum
            .wrapping_add(i32::from(out.motor.left))
            .wrapping_add(i32::from(out2.motor.right))
            .wrapping_add(i32::from(chaser.follow_table().max(t as usize % 9)));
    }
    unsafe {
        write_volatile(addr_of_mut!(OUTPUT).cast::<i32>(), sum);
    }
    exit(0)
}
