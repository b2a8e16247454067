//! # teachbots-brain — the robot's whole decision code
//!
//! This crate is the firmware of a teachbots robot: what an 8-bit microcontroller (the
//! paper's ATmega8535: 512 B SRAM, 8 KiB flash) runs, and exactly what the simulator runs, so
//! a Q-table learned in simulation is byte for byte the table on the robot.
//!
//! * `#![no_std]`, no allocation, no floating point, no `unsafe`.
//! * Never panics on any input: all arithmetic is checked or saturating and all indexing goes
//!   through `get` (enforced by the clippy lints below, and by the `nostd-check` program that
//!   links this crate with a panic handler that does not exist, so any panic path that the
//!   optimiser cannot remove fails the link).
//! * Explicit integer widths; nothing assumes `usize` is wider than 16 bits.
//!
//! Modules, from the bottom up: [`rng`] (xorshift32), [`trigger`] (Schmitt triggers),
//! [`qtable`] (tables, selection, the three update rules), [`state`] (states, actions,
//! rewards), [`locator`] (the integer target locator), [`sense`] (raw readings → percepts),
//! [`brain`] (behaviours, subsumption arbiter, capture).
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code, missing_docs)]
#![deny(clippy::float_arithmetic)]
// The no-panic lints apply to the firmware code, not to the unit tests (which assert).
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::panic,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented,
        clippy::arithmetic_side_effects
    )
)]

pub mod brain;
pub mod locator;
pub mod qtable;
pub mod rng;
pub mod sense;
pub mod state;
pub mod trigger;

pub use brain::{
    AvoidTable, Behaviour, ChaserBrain, Config, Drive, FollowRule, FollowTable, Lights, Mode,
    MotorCommand, Output, Report, Selection, TargetBrain,
};
pub use locator::LocatorCal;
pub use qtable::{Q_MAX, QTable};
pub use rng::XorShift32;
pub use sense::{
    IrChannel, IrFrame, NO_ID, Payload, Percept, Raw, SenseConfig, SensorModel, ToneCal,
};
pub use state::{
    AvoidAction, AvoidReward, AvoidState, FollowAction, FollowReward, FollowState, Level,
};
pub use trigger::Levels;

/// The firmware's default configuration. Scenario files override every field; the values are
/// written out in `scenarios/*.toml` and the README.
///
/// Units: distance-sensor levels in ADC counts (0..255, higher = nearer); locator distances in
/// cm with receivers ±3 cm from the centre; angle levels in `cos φ × 100`.
pub const DEFAULT_CONFIG: Config = Config {
    sense: SenseConfig {
        proximity: Levels::new(120, 90),
        model: SensorModel::Pair(LocatorCal {
            k: 1 << 26,
            half_sep: 3,
        }),
        angle: Levels::new(45, 25),
        too_close: Levels::new(15, 18),
        too_far: Levels::new(35, 30),
        targets: 0x00F0,
    },
    test_selection: Selection::Greedy,
    follow_rule: FollowRule::Excess,
    follow_reward: FollowReward::StateWeight,
    avoid_reward: AvoidReward::Progress,
    avoid_gain: 3,
    follow_gain: 1,
    capture_hold_ms: 2000,
    lock_limit_ms: 20_000,
    give_way_ms: 10_000,
    escape_ms: 5_000,
    hold_steps: 32,
    advice_grace_steps: 12,
    drive: Drive {
        forward: 100,
        turn: 50,
        follow_turn: 25,
    },
};

/// The RAM a chaser's brain needs: its state plus its random generator (SPEC §1's budget
/// counts these: both tables, triggers, RNG, capture state).
pub const CHASER_RAM_BYTES: usize =
    core::mem::size_of::<ChaserBrain>() + core::mem::size_of::<XorShift32>();
/// The RAM budget of SPEC §1 for the brain's state (an ATmega8535 has 512 B of SRAM in all).
pub const RAM_BUDGET_BYTES: usize = 128;
const _: () = assert!(CHASER_RAM_BYTES <= RAM_BUDGET_BYTES);

/// The readings a control step is handed ([`Raw`]: the distance ADC bytes and up to
/// [`sense::MAX_CHANNELS`] IR channels) are in RAM too while it runs: this many bytes on the
/// build target (136 on x86-64, where `u32`s are aligned to 4).
pub const RAW_BYTES: usize = core::mem::size_of::<Raw>();
/// [`Raw`] on the AVR, where everything is aligned to 1 byte: 4 distance bytes, then per
/// channel a carrier byte, three `u32` strengths and an optional 2-byte payload (a tag byte
/// and the payload), then the channel count. 133 bytes, as
/// `cargo +nightly rustc -Z build-std=core --target avr-none -- -Z print-type-sizes` reports.
pub const RAW_BYTES_AVR: usize = 4 + sense::MAX_CHANNELS * (1 + 3 * 4 + 1 + 2) + 1;
/// All the RAM one chaser control step needs beside its stack, on the AVR: the brain's state,
/// its RNG and the readings (`ChaserBrain` is 112 bytes there as here; 249 bytes of 512).
pub const CHASER_STEP_RAM_BYTES_AVR: usize = CHASER_RAM_BYTES + RAW_BYTES_AVR;
const _: () = assert!(CHASER_STEP_RAM_BYTES_AVR <= 512 / 2);
