//! Builds only if teachbots-brain and the teachbots-link codec (`wire`, built with
//! `default-features = false`) are really `no_std` and have no panic path.
//!
//! * `#![no_std]`: if the brain (or anything it depends on) pulled in `std`, this crate would
//!   have two panic handlers / a missing `std` for the target and fail to build.
//! * The panic handler calls a function that is declared but defined nowhere. In a release
//!   build (LTO, opt-level 3) every panic path that survives optimisation references it, so the
//!   link fails if the brain can panic on any input the compiler cannot rule out.
//! * The inputs are read through volatile loads so that nothing is constant-folded away —
//!   the configuration too: both sensor models (the receiver pair and the tone detectors),
//!   both follow rules and rewards, both selections and every threshold come from the inputs,
//!   so no branch of the brain is linked only for `DEFAULT_CONFIG`'s values.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use teachbots_brain::{
    AvoidReward, ChaserBrain, Config, Drive, FollowAction, FollowReward, FollowRule,
    FollowTable, IrChannel, Levels, LocatorCal, Mode, Payload, QTable, Raw, Selection,
    SenseConfig, SensorModel, TargetBrain, ToneCal, XorShift32,
};
use teachbots_link::wire::{Frame, Message, Receiver, StateReport, TableImage};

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

const INPUTS: usize = 48;
static mut INPUT: [u32; INPUTS] = [0; INPUTS];
static mut OUTPUT: [i32; 4] = [0; 4];

fn input(i: usize) -> u32 {
    unsafe { read_volatile(addr_of!(INPUT).cast::<u32>().add(i % INPUTS)) }
}

/// Two hysteresis levels from two inputs.
fn levels(i: usize) -> Levels {
    Levels::new(input(i) as i32, input(i + 1) as i32)
}

/// A whole configuration from the inputs (16 to 42).
fn config() -> Config {
    let flags = input(16);
    let model = if flags & 1 != 0 {
        SensorModel::Tones(ToneCal {
            detect: levels(17),
            close: levels(19),
            far: levels(21),
        })
    } else {
        SensorModel::Pair(LocatorCal {
            k: input(17),
            half_sep: input(18) as u8,
        })
    };
    Config {
        sense: SenseConfig {
            proximity: levels(23),
            model,
            angle: levels(25),
            too_close: levels(27),
            too_far: levels(29),
            targets: input(31) as u16,
        },
        test_selection: if flags & 2 != 0 {
            Selection::Roulette
        } else {
            Selection::Greedy
        },
        follow_rule: if flags & 4 != 0 {
            FollowRule::PlainCap
        } else {
            FollowRule::Excess
        },
        follow_reward: if flags & 8 != 0 {
            FollowReward::Plain
        } else {
            FollowReward::StateWeight
        },
        avoid_reward: if flags & 16 != 0 {
            AvoidReward::Front
        } else {
            AvoidReward::Progress
        },
        avoid_gain: input(32) as u8,
        follow_gain: input(33) as u8,
        capture_hold_ms: input(34) as u16,
        lock_limit_ms: input(40) as u16,
        give_way_ms: input(41) as u16,
        escape_ms: input(42) as u16,
        hold_steps: input(35) as u8,
        advice_grace_steps: input(36) as u8,
        drive: Drive {
            forward: input(37) as i8,
            turn: input(38) as i8,
            follow_turn: input(39) as i8,
        },
    }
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
    let cfg = config();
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
        let out = chaser.step(t.wrapping_mul(32), &raw, advice, &cfg, &mut rng);
        let out2 = target.step(t.wrapping_mul(32), &raw, &cfg, &mut rng);
        sum = sum
            .wrapping_add(i32::from(out.motor.left))
            .wrapping_add(i32::from(out2.motor.right))
            .wrapping_add(i32::from(chaser.follow_table().max(t as usize % 9)));
    }
    // The link codec as a firmware runs it: bytes in through a receiver, replies encoded.
    let mut rx = Receiver::new();
    for t in 0..2000_u32 {
        let byte = (input(12) ^ t.wrapping_mul(2_654_435_761)) as u8;
        if let Some(r) = rx.push(byte) {
            let reply = match r {
                Ok(f) => match f.msg {
                    Message::ReadTables => Message::Tables(TableImage::of(
                        chaser.avoid_table(),
                        chaser.follow_table(),
                    )),
                    Message::WriteTables(img) => {
                        let (a, f) = img.tables();
                        chaser.load_tables(a, f);
                        Message::Ack { of: 6, step: t }
                    }
                    Message::SetMode(m) => {
                        chaser.mode = m;
                        Message::Ack { of: 2, step: t }
                    }
                    _ => {
                        let out = chaser.step(t, &raw, None, &cfg, &mut rng);
                        Message::State(StateReport {
                            step: t,
                            mode: chaser.mode,
                            behaviour: out.report.behaviour,
                            state: out.report.state,
                            action: out.report.action,
                            advised: out.report.advised,
                            reward: out.report.reward,
                            captured: out.report.captured,
                            lights: out.lights,
                            motor: out.motor,
                        })
                    }
                },
                Err(e) => match e.reply() {
                    Some((code, detail)) => Message::Error { code, detail },
                    None => continue,
                },
            };
            let enc = Frame::new(rx.refused_seq().unwrap_or(0), reply).encode();
            for &b in enc.as_bytes() {
                sum = sum.wrapping_add(i32::from(b));
            }
        }
    }
    unsafe {
        write_volatile(addr_of_mut!(OUTPUT).cast::<i32>(), sum);
    }
    exit(0)
}
