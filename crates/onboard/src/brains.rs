//! The two robot programs' brains behind one face: a **chaser** (`ChaserBrain`: avoids,
//! follows the target its receivers hear, captures it) and a **target** (`TargetBrain`: only
//! avoids, and stops once a chaser's payload names it as its captive). [`Robot`] is generic
//! over [`Brain`], so both programs share the tick, the buttons, the link protocol and the
//! EEPROM records.
//!
//! Each brain steps with the robot's configuration, [`cal::CONFIG`], a constant the optimiser
//! folds into the code (no configuration in SRAM).
//!
//! [`Robot`]: crate::robot::Robot

use teachbots_brain::{
    ChaserBrain, Config, FollowAction, IrChannel, Mode, Output, QTable, TargetBrain, XorShift32,
};

use crate::cal;
use crate::inputs::{self, Readings};

/// A robot program's brain.
pub trait Brain {
    /// The brain at power-on: zero tables, test mode.
    const NEW: Self;
    /// The robot's ID, which is also its IR carrier.
    const ID: u8;
    /// The mode the remote's learn button sets.
    const LEARN: Mode;
    /// The configuration it steps with.
    const CONFIG: Config;
    /// Whether the receivers hear the target in these readings, and then its strengths
    /// written into `s` (`inputs::target_strengths_into`; a target senses no target).
    fn hears(r: &Readings, s: &mut [u32; 3]) -> bool;
    /// The target's strengths in these readings, if the receivers hear it.
    fn strengths(r: &Readings) -> Option<[u32; 3]> {
        let mut s = [0; 3];
        Self::hears(r, &mut s).then_some(s)
    }
    /// The target channel the robot's receivers hear in these readings.
    fn sense(r: &Readings) -> Option<IrChannel> {
        Some(IrChannel {
            carrier: cal::TARGET_CARRIER,
            strength: Self::strengths(r)?,
            payload: None,
        })
    }
    /// Make a brain whose bytes are all zero (the program's static, in `.bss`) [`NEW`]
    /// (Self::NEW), writing only what is not zero in it: smaller on the 8-bit chip than
    /// `NEW`'s image in `.data`, copied from flash at reset.
    fn power_on_from_zero(&mut self);
    /// The mode now.
    fn mode(&self) -> Mode;
    /// Set the mode.
    fn set_mode(&mut self, m: Mode);
    /// The world jumped: the segment in progress ends unrewarded
    /// ([`ChaserBrain::interrupt`]; a target has no segments).
    fn interrupt(&mut self);
    /// The avoidance table's rows.
    fn avoid_rows(&self) -> &[[u8; 3]; 16];
    /// The follow table's rows (a target has none: all zero).
    fn follow_rows(&self) -> &[[u8; 4]; 9];
    /// Load the tables in place from a table image's bytes in wire order (a target takes
    /// the avoidance part).
    fn load_with(&mut self, value: impl FnMut(usize) -> u8);
    /// One control step: the distance readings, the IR channels heard and the teacher's
    /// advice (a target has no teacher).
    fn step(
        &mut self,
        rng: &mut XorShift32,
        now_ms: u32,
        distance: &[u8; 4],
        heard: &[IrChannel],
        advice: Option<FollowAction>,
    ) -> Output;
}

/// The chaser learns to follow (its learn button teaches the follow table).
const FOLLOW_LEARNS: Mode = Mode {
    learn_avoid: false,
    learn_follow: true,
};

impl Brain for ChaserBrain {
    const NEW: Self = ChaserBrain::new(cal::CHASER_ID, QTable::zeroed(), QTable::zeroed());
    const ID: u8 = cal::CHASER_ID;
    const LEARN: Mode = FOLLOW_LEARNS;
    const CONFIG: Config = cal::CONFIG;

    fn hears(r: &Readings, s: &mut [u32; 3]) -> bool {
        inputs::target_strengths_into(r, &cal::MODEL, s)
    }
    fn power_on_from_zero(&mut self) {
        // The chaser's ID is 0, as in a brain all zero.
        const _: () = assert!(cal::CHASER_ID == 0);
        self.init_from_zero();
    }

    fn mode(&self) -> Mode {
        self.mode
    }
    fn set_mode(&mut self, m: Mode) {
        self.mode = m;
    }
    fn interrupt(&mut self) {
        ChaserBrain::interrupt(self);
    }
    fn avoid_rows(&self) -> &[[u8; 3]; 16] {
        self.avoid_table().rows()
    }
    fn follow_rows(&self) -> &[[u8; 4]; 9] {
        self.follow_table().rows()
    }
    fn load_with(&mut self, value: impl FnMut(usize) -> u8) {
        self.load_tables_with(value);
    }
    // Out of line: on the AVR a stack frame over 63 bytes makes every access to it several
    // instructions long, so the brain's locals get a frame of their own.
    #[inline(never)]
    fn step(
        &mut self,
        rng: &mut XorShift32,
        now_ms: u32,
        distance: &[u8; 4],
        heard: &[IrChannel],
        advice: Option<FollowAction>,
    ) -> Output {
        self.step_from(now_ms, distance, heard, advice, &cal::CONFIG, rng)
    }
}

/// The chaser's step as a `tones` build runs it ([`cal::TONES_CONFIG`]), in any build: the
/// robot probe's steps with the tone detectors. Out of line, as the robot's own step, so that
/// the configuration is folded into its code (none of it in SRAM).
#[inline(never)]
pub fn chaser_step_tones(
    brain: &mut ChaserBrain,
    rng: &mut XorShift32,
    now_ms: u32,
    distance: &[u8; 4],
    heard: &[IrChannel],
    advice: Option<FollowAction>,
) -> Output {
    brain.step_from(now_ms, distance, heard, advice, &cal::TONES_CONFIG, rng)
}

/// A newtype over [`ChaserBrain`] that steps it with another configuration: its [`Brain`]
/// passes everything through, with `CONFIG` (the first expression) folded into the step
/// (out of line, as [`ChaserBrain`]'s own) and the target heard by the second, a sensor model.
macro_rules! chaser_with {
    ($(#[$attr:meta])* $name:ident, $config:expr, $model:expr) => {
        $(#[$attr])*
        pub struct $name(pub ChaserBrain);

        impl Brain for $name {
            const NEW: Self = $name(ChaserBrain::NEW);
            const ID: u8 = cal::CHASER_ID;
            const LEARN: Mode = FOLLOW_LEARNS;
            const CONFIG: Config = $config;

            fn hears(r: &Readings, s: &mut [u32; 3]) -> bool {
                inputs::target_strengths_into(r, &$model, s)
            }
            fn power_on_from_zero(&mut self) {
                self.0.power_on_from_zero();
            }
            fn mode(&self) -> Mode {
                self.0.mode
            }
            fn set_mode(&mut self, m: Mode) {
                self.0.mode = m;
            }
            fn interrupt(&mut self) {
                self.0.interrupt();
            }
            fn avoid_rows(&self) -> &[[u8; 3]; 16] {
                self.0.avoid_table().rows()
            }
            fn follow_rows(&self) -> &[[u8; 4]; 9] {
                self.0.follow_table().rows()
            }
            fn load_with(&mut self, value: impl FnMut(usize) -> u8) {
                self.0.load_tables_with(value);
            }
            #[inline(never)]
            fn step(
                &mut self,
                rng: &mut XorShift32,
                now_ms: u32,
                distance: &[u8; 4],
                heard: &[IrChannel],
                advice: Option<FollowAction>,
            ) -> Output {
                self.0
                    .step_from(now_ms, distance, heard, advice, &Self::CONFIG, rng)
            }
        }
    };
}

chaser_with!(
    /// The chaser for teaching: a [`ChaserBrain`] stepped with [`cal::TEACH_CONFIG`] (captures
    /// and escape off), the program of `<board>-teach.elf`.
    #[derive(Clone, Debug)]
    TeachChaser,
    cal::TEACH_CONFIG,
    cal::MODEL
);

chaser_with!(
    /// The chaser for teaching as a `tones` build runs it (`<board>-teach-tones.elf`: the tone
    /// detectors, captures and escape off, [`cal::image_config`]`(true, true)`), in any build: the
    /// host build that E3 with the tone detectors holds the AVR image to (`teachbots e3-chip
    /// --model tones`). In a `tones` build it is [`TeachChaser`].
    #[derive(Clone, Debug)]
    TeachChaserTones,
    cal::image_config(true, true),
    Self::CONFIG.sense.model
);

chaser_with!(
    /// The chaser as a `tones` build runs it (`<board>-tones.elf`: the tone detectors,
    /// [`cal::TONES_CONFIG`] = [`cal::image_config`]`(true, false)`), in any build: the host build
    /// that the whole-robot differential test (`harness/tests/whole_robot.rs`) holds that image
    /// to. In a `tones` build it is [`ChaserBrain`].
    #[derive(Clone)]
    ChaserTones,
    cal::TONES_CONFIG,
    Self::CONFIG.sense.model
);

/// As the [`ChaserBrain`] it is: what a `tones` build's `Robot<ChaserBrain>` shows.
impl core::fmt::Debug for ChaserTones {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.0.fmt(f)
    }
}

/// A target has no follow table: the rows it reports.
static NO_FOLLOW: [[u8; 4]; 9] = [[0; 4]; 9];

impl Brain for TargetBrain {
    const NEW: Self = TargetBrain::new(cal::TARGET_ID, QTable::zeroed());
    const ID: u8 = cal::TARGET_ID;
    /// A target learns to avoid (the only table it has).
    const LEARN: Mode = Mode {
        learn_avoid: true,
        learn_follow: false,
    };
    const CONFIG: Config = cal::CONFIG;

    fn hears(_: &Readings, _: &mut [u32; 3]) -> bool {
        false
    }
    fn power_on_from_zero(&mut self) {
        // Its ID is not 0 (the target program keeps its robot in `.data`).
        *self = Self::NEW;
    }

    fn mode(&self) -> Mode {
        self.mode
    }
    fn set_mode(&mut self, m: Mode) {
        self.mode = m;
    }
    /// Its avoidance learns step by step, with no segments to end (as the simulator's
    /// targets, which a jump leaves alone).
    fn interrupt(&mut self) {}
    fn avoid_rows(&self) -> &[[u8; 3]; 16] {
        self.avoid_table().rows()
    }
    fn follow_rows(&self) -> &[[u8; 4]; 9] {
        &NO_FOLLOW
    }
    fn load_with(&mut self, value: impl FnMut(usize) -> u8) {
        self.load_table_with(value);
    }
    #[inline(never)]
    fn step(
        &mut self,
        rng: &mut XorShift32,
        now_ms: u32,
        distance: &[u8; 4],
        heard: &[IrChannel],
        _advice: Option<FollowAction>,
    ) -> Output {
        self.step_from(now_ms, distance, heard, &cal::CONFIG, rng)
    }
}
