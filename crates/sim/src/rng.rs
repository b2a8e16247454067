//! The simulator's own deterministic noise source (SplitMix64), and the one seed scheme of
//! the whole project ([`seed_for`]).
//!
//! Why our own: 20 lines, no dependency, bit-identical everywhere, and cheap enough to draw a
//! few numbers per sensor per step.
//!
//! # One seed scheme
//!
//! Every random stream in teachbots — the simulator's, the lab's, the teaching page's, the
//! link's — is seeded by [`seed_for`]`(root, stream, index)`: a root seed (a scenario's
//! seed, or a `reproduce` run's `--seed`), a named [`Stream`] (who draws from it) and an index
//! (which one of them). It is SplitMix64's finaliser ([`mix`]) applied three times, so every
//! bit of each input reaches every bit of the result, streams of different names or indices
//! are unrelated however close their inputs, and adding a stream never shifts another. There
//! is no other way to seed a generator: a generator seeded with a constant or a salted copy of
//! another's seed is a bug (one fixed layout aside: the benchmark's worlds, below).
//!
//! The tree of seeds:
//!
//! ```text
//! reproduce --seed R
//!   └─ each experiment session (E1, E2, E3 per teacher, E3b, E4, E5 seed k):
//!        root = seed_for(R, Stream::Session, part)        (teachbots_lab::settings::Part)
//! a session's root (= its scenario's seed; the page and `emulate` take the scenario's)
//!   ├─ Placement       seed_for(root, Placement,    at(trial, 0))      where robots start
//!   ├─ SensorNoise     seed_for(root, SensorNoise,  at(trial, robot))  sensors, wheel noise
//!   ├─ Brain           seed_for(root, Brain,        at(trial, robot))  roulette wheel (the
//!   │                                              brain's xorshift32; a robot program in a
//!   │                                              controller slot keeps its own, as a robot)
//!   ├─ InitialAvoid    seed_for(root, InitialAvoid,  robot)  small random avoidance table
//!   ├─ InitialFollow   seed_for(root, InitialFollow, robot)  small random follow table
//!   ├─ Teacher         seed_for(root, Teacher,       0)      the simulated person
//!   └─ TrainingTarget  seed_for(root, TrainingTarget, 0)     the training target's phases
//! outside a session
//!   └─ Bootstrap       seed_for(sample size, Bootstrap, 0)   a confidence interval's resampling
//! ```
//!
//! The benchmark's scaled worlds (`crate::bench::scaled`) are not sessions: where their
//! obstacles stand is part of the benchmark's definition, laid from a fixed number per size as
//! before the scheme, so that `bench sim` figures stay comparable across versions (laid by a
//! stream of the scheme, scaled-64 cost 12 % more instructions per robot-step only because its
//! obstacles stood elsewhere).
//!
//! The three world streams are what `derive(seed, trial, index, purpose)` gave before the
//! scheme had a name (the same numbers: golden trajectory hashes did not move).

/// SplitMix64 (Steele, Lea & Flood 2014): one add, two multiplies, three xor-shifts a draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Noise {
    state: u64,
}

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

impl Noise {
    /// A stream from a seed.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        // Below 2^53: through `i64`, one conversion instruction, exact either way.
        ((self.next_u64() >> 11) as i64 as f64) * (1.0 / (1u64 << 53) as f64)
    }

    /// Approximately standard normal: the sum of four 16-bit uniforms cut from one 64-bit
    /// draw, centred and scaled to unit variance (Irwin–Hall; bounded at ±3.46 σ, which is
    /// what a sensor model needs, and one draw instead of four).
    pub fn normal(&mut self) -> f64 {
        let x = self.next_u64();
        // The four 16-bit parts summed pairwise in two 32-bit lanes (no carries cross a lane:
        // each lane's sum is below 2^17), then the lanes: the same sum, fewer operations.
        const LANES: u64 = 0x0000_FFFF_0000_FFFF;
        let pairs = (x & LANES) + ((x >> 16) & LANES);
        let s = (pairs & 0xFFFF_FFFF) + (pairs >> 32);
        // Each part is uniform on 0..=65535 (mean 32767.5, variance (65536² − 1)/12).
        const MEAN: f64 = 4.0 * 32_767.5;
        const INV_SD: f64 = 1.0 / 37_837.228_408_343_2; // 1 / sqrt(4 · (65536² − 1) / 12)
        // `s` is below 2^18: through `u32`, the conversion is one instruction (a `u64` has
        // none on x86-64 without AVX-512) and exact either way.
        (s as u32 as f64 - MEAN) * INV_SD
    }
}

/// The SplitMix64 finaliser: a good 64-bit mixing function.
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Who draws from a random stream (see the module docs for the tree). The discriminants are
/// part of every seed: never renumber one (add new streams at the end).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Stream {
    /// Where the robots are set down at the start of a trial (index [`at`]`(trial, 0)`).
    Placement = 1,
    /// A robot's sensor and wheel noise (index [`at`]`(trial, robot)`).
    SensorNoise = 2,
    /// A robot's brain generator, the roulette wheel (index [`at`]`(trial, robot)`). A robot
    /// program in a controller slot (`teachbots-chip`) keeps its own, as a robot does.
    Brain = 3,
    /// A robot's small random starting avoidance table (index: the robot).
    InitialAvoid = 4,
    /// A chaser's small random starting follow table (index: the robot).
    InitialFollow = 5,
    /// The simulated person who teaches (index 0).
    Teacher = 6,
    /// The training target's phases and relocations (index 0).
    TrainingTarget = 7,
    /// The root seed of each session of a `reproduce` run (index: which part of the run).
    Session = 8,
    /// The resampling of a bootstrap interval (root: the sample size, index 0: the same data
    /// give the same interval).
    Bootstrap = 9,
}

/// The index of a per-trial, per-robot stream.
pub const fn at(trial: u32, robot: u32) -> u64 {
    (trial as u64) << 32 | robot as u64
}

/// The seed of stream `stream`, number `index`, of root seed `root`: the one seed scheme
/// (module docs).
pub const fn seed_for(root: u64, stream: Stream, index: u64) -> u64 {
    let a = mix(root ^ GOLDEN);
    let b = mix(a ^ index);
    mix(b ^ stream as u64)
}

/// [`seed_for`] for a 32-bit generator (the brain's xorshift32): its low 32 bits
/// (`XorShift32::new` turns a zero into a fixed non-zero state).
pub const fn seed32_for(root: u64, stream: Stream, index: u64) -> u32 {
    seed_for(root, stream, index) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The world's streams are what the simulator derived before the scheme had a name
    /// (`mix(mix(mix(seed ^ GOLDEN) ^ (trial << 32 | robot)) ^ purpose)` with purposes 1, 2,
    /// 3): the golden trajectory hashes rest on it.
    #[test]
    fn world_streams_are_the_old_derivation() {
        let old = |seed: u64, trial: u32, index: u32, purpose: u32| {
            let a = mix(seed ^ GOLDEN);
            let b = mix(a ^ (u64::from(trial) << 32 | u64::from(index)));
            mix(b ^ u64::from(purpose))
        };
        for (seed, trial, robot) in [(0, 0, 0), (1, 0, 3), (42, 7, 1), (u64::MAX, 999, 7)] {
            let i = at(trial, robot);
            assert_eq!(
                seed_for(seed, Stream::Placement, i),
                old(seed, trial, robot, 1)
            );
            assert_eq!(
                seed_for(seed, Stream::SensorNoise, i),
                old(seed, trial, robot, 2)
            );
            assert_eq!(seed_for(seed, Stream::Brain, i), old(seed, trial, robot, 3));
        }
    }

    /// Golden seeds: every seeded number in the project rests on these. Renew only if the
    /// scheme is changed on purpose (print them and paste; summary.json and the session
    /// fixtures move with them).
    #[test]
    fn golden_seeds() {
        let got = [
            seed_for(1, Stream::Session, 30),
            seed_for(1, Stream::InitialFollow, 0),
            seed_for(1, Stream::Teacher, 0),
            seed_for(1, Stream::TrainingTarget, 0),
        ];
        println!("{got:#018x?}");
        assert_eq!(got, GOLDEN_SEEDS);
        assert_eq!(seed32_for(1, Stream::Teacher, 0), got[2] as u32);
    }

    const GOLDEN_SEEDS: [u64; 4] = [
        0x6227_7397_dd72_7f3b,
        0xcaea_c9b0_70c0_31f2,
        0x8116_eb8e_6681_e0aa,
        0x879f_6685_ad9f_3837,
    ];

    /// Streams of neighbouring names, indices and roots share no obvious structure.
    #[test]
    fn neighbouring_streams_differ_in_about_half_their_bits() {
        let base = seed_for(5, Stream::Teacher, 0);
        for other in [
            seed_for(5, Stream::TrainingTarget, 0),
            seed_for(5, Stream::Teacher, 1),
            seed_for(6, Stream::Teacher, 0),
        ] {
            let d = (base ^ other).count_ones();
            assert!((16..=48).contains(&d), "{d} bits differ");
        }
    }
}
