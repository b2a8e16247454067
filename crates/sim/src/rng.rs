//! The simulator's own deterministic noise source (SplitMix64), and seed derivation.
//!
//! Why our own: 20 lines, no dependency, bit-identical everywhere, and cheap enough to draw a
//! few numbers per sensor per step. Every robot gets its own stream derived from the scenario
//! seed, the trial number and its index, so adding noise to one robot never shifts another's.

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
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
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
        (s as f64 - MEAN) * INV_SD
    }
}

/// The SplitMix64 finaliser: a good 64-bit mixing function.
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed for stream `(trial, index, purpose)` of a scenario seed.
pub const fn derive(seed: u64, trial: u32, index: u32, purpose: u32) -> u64 {
    let a = mix(seed ^ GOLDEN);
    let b = mix(a ^ ((trial as u64) << 32 | index as u64));
    mix(b ^ purpose as u64)
}
