//! Calibrations for the real parts: every number a person building a robot may need to change
//! is here (the pins are in the board modules and `firmware/README.md`).
//!
//! The brain's thresholds are those of the simulator's default configuration
//! (`teachbots_brain::DEFAULT_CONFIG`) except where a real part reads in other units: the
//! target locator's magnitudes come from a 10-bit ADC, not from the simulator's
//! `K / L²` with `K = 2^26`.

use teachbots_brain::{Config, DEFAULT_CONFIG, Levels, LocatorCal, SensorModel, ToneCal};

/// The chaser program's robot ID, which is also its IR carrier (0..=15; IDs 4..=7 are
/// targets by default, the others chasers).
pub const CHASER_ID: u8 = 0;

/// The target program's robot ID (and carrier): one of [`CONFIG`]'s target IDs, the one the
/// chasers' receivers are tuned to ([`TARGET_CARRIER`]).
pub const TARGET_ID: u8 = TARGET_CARRIER;

/// The carrier of the target the receivers' band-pass filters are tuned to (the tone
/// detectors, or the receiver pair's filter). It must be in [`CONFIG`]'s target mask.
pub const TARGET_CARRIER: u8 = 4;

const _: () = assert!(CONFIG.sense.targets & (1 << TARGET_CARRIER) != 0);
const _: () = assert!(CONFIG.sense.targets & (1 << CHASER_ID) == 0);

/// Seed of the roulette wheel's xorshift32 (any non-zero value; mixed with the ID).
pub const RNG_SEED: u32 = 0x7EAC_4B07;

/// The control step, ms (the brain's and the protocol's 32 ms).
pub const STEP_MS: u32 = 32;

/// Distance sensors: ADC counts (8 bits, higher = nearer) at which an obstacle is seen and
/// cleared. Sharp GP2Y0A41-style sensors on a 5 V reference give about 120 at 8 cm.
pub const PROXIMITY: Levels = Levels::new(120, 90);

/// Receiver pair: `K` in `S = K / L²` for the 10-bit magnitude `S` (ADC counts) and `L` in
/// cm, and the half separation of the receivers, cm. Measure `K` as the reading at a known
/// distance times its square: 900 counts at 6 cm gives `K = 32 400`. A small `K` is coarse
/// at long range (the locator's error grows as `D³ / (K·d)`), which the thresholds below
/// (15 and 35 cm) tolerate.
pub const PAIR: LocatorCal = LocatorCal {
    k: 32_400,
    half_sep: 3,
};

/// Receiver-pair magnitudes below this (ADC counts) are noise: the receiver hears nothing.
pub const PAIR_FLOOR: u16 = 8;

/// Tone detectors: the averaged magnitude (10-bit ADC counts) of the three receivers at which
/// the target is too close (rising) and too far (falling). Each tone detector's own output is
/// its decision; the firmware hands the brain a strength of at least 1 for each detector that
/// fired, so `detect` only needs to pass 1.
pub const TONES: ToneCal = ToneCal {
    detect: Levels::new(1, 1),
    close: Levels::new(600, 540),
    far: Levels::new(150, 180),
};

/// The target locator this build carries (the `tones` cargo feature selects the tone
/// detectors).
pub const MODEL: SensorModel = if cfg!(feature = "tones") {
    SensorModel::Tones(TONES)
} else {
    SensorModel::Pair(PAIR)
};

/// The brain's configuration on the robot.
pub const CONFIG: Config = config_for(MODEL);

/// [`CONFIG`] as a `tones` build has it (the tone detectors), in any build: the robot probe
/// steps the chaser with it too, so that the differential test covers both sensor models.
pub const TONES_CONFIG: Config = config_for(SensorModel::Tones(TONES));

/// The robot's configuration with a given target locator.
pub const fn config_for(model: SensorModel) -> Config {
    let mut c = DEFAULT_CONFIG;
    c.sense.proximity = PROXIMITY;
    c.sense.model = model;
    c
}

/// The configuration of the chaser for teaching (`<board>-teach.elf`, the `teach` cargo
/// feature, `brains::TeachChaser`): `follow-training`'s brain settings, the world it is taught
/// in. Captures off (`capture_hold_ms` 0): a chaser taught with one target would capture it,
/// know it taken and stop following it, as `follow-training` turns captures off for the same
/// reason. Escape off (`escape_ms` 0), as `follow-training` has it (the lab sets the target
/// down in front of the chaser every 1.5–3 s, so no robot stays caught anywhere): so the
/// image fits the scenario it is taught in, which `teachbots emulate --firmware`, `teach
/// --firmware` and `e3-chip` require.
pub const TEACH_CONFIG: Config = teach_config(CONFIG);

/// `c` as the chaser for teaching has it ([`TEACH_CONFIG`]).
const fn teach_config(mut c: Config) -> Config {
    c.capture_hold_ms = 0;
    c.escape_ms = 0;
    c
}

/// The configuration of a chaser image: with the tone detectors or the receiver pair, the
/// image for teaching or not ([`CONFIG`] of a `tones` build or not, [`TEACH_CONFIG`]). An
/// image names which in absolute symbols of its ELF, `TEACHBOTS_TONES`, `TEACHBOTS_TEACH` and
/// `TEACHBOTS_STEP_MS` (`src/program.rs`: no flash, no RAM), so that a harness knows the
/// settings the chip runs with and refuses a world that does not match them.
pub const fn image_config(tones: bool, teach: bool) -> Config {
    let c = config_for(if tones {
        SensorModel::Tones(TONES)
    } else {
        SensorModel::Pair(PAIR)
    });
    if teach { teach_config(c) } else { c }
}

/// Wheel drive: the PWM compare value (0..=255) of 100 % speed.
pub const PWM_FULL: u16 = 255;

/// Debouncing: a button's reading must be the same in this many consecutive control steps
/// (32 ms apart) before it counts (2 = stable for 32–64 ms).
pub const DEBOUNCE_STEPS: u8 = 2;

/// While the follow table learns, save the tables to EEPROM every this many control steps
/// (938 × 32 ms ≈ 30 s) if they changed; they are also saved on leaving learning mode and
/// after a table write-in. Each cell of the two alternating records is then rewritten at most
/// once a minute: 100,000 EEPROM cycles last about 70 days of continuous teaching.
pub const SAVE_EVERY_STEPS: u16 = 938;

/// Link baud rate (PROTOCOL.md §1: 9600 for common RF serial modules).
pub const BAUD: u32 = 9600;

/// The IR carrier of robot `id`, Hz: one frequency per robot, 55.6 kHz (ID 0) down to
/// 20.8 kHz (ID 15), so the tone detectors of a chaser can be tuned to one target.
pub const fn carrier_hz(id: u8) -> u32 {
    500_000 / (9 + id as u32 % 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings an image's symbols name are those it is built with.
    #[test]
    fn image_config_is_the_builds_own() {
        let tones = cfg!(feature = "tones");
        assert_eq!(image_config(tones, false), CONFIG);
        assert_eq!(image_config(tones, true), TEACH_CONFIG);
        assert_eq!(image_config(true, false), TONES_CONFIG);
        assert_eq!(
            image_config(false, false).sense.model,
            SensorModel::Pair(PAIR)
        );
    }
}
