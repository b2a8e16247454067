//! A tiny seedable PRNG that an 8-bit MCU can run: Marsaglia's xorshift32 (13, 17, 5).
//!
//! Four bytes of state, three shifts and three XORs per draw: no multiplication at all, so it
//! costs a few dozen cycles on an AVR. Its period is 2^32 − 1 and every non-zero state is on the
//! cycle. Quality is far from a cryptographic generator but ample for roulette-wheel
//! exploration; the chi-square test in `qtable` checks the frequencies it produces.

/// Marsaglia xorshift32. Never holds the (absorbing) zero state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XorShift32 {
    state: u32,
}

/// The state used when a seed of zero is given (zero is the one state xorshift cannot leave).
const ZERO_SEED_REPLACEMENT: u32 = 0x9E37_79B9;

impl XorShift32 {
    /// A generator from a seed. Seed 0 is replaced by a fixed non-zero constant.
    pub const fn new(seed: u32) -> Self {
        let state = if seed == 0 {
            ZERO_SEED_REPLACEMENT
        } else {
            seed
        };
        Self { state }
    }

    /// The raw state, for checkpoints.
    pub const fn state(&self) -> u32 {
        self.state
    }

    /// The next 32-bit output.
    pub fn next_u32(&mut self) -> u32 {
        let mut x = self.state;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.state = x;
        x
    }

    /// The next 16-bit output (the high half, which mixes better than the low half).
    pub fn next_u16(&mut self) -> u16 {
        (self.next_u32() >> 16) as u16
    }

    /// A uniform integer in `0..n`; returns 0 when `n` is 0.
    ///
    /// Rejection sampling on 16-bit draws removes the modulo bias. It is bounded to four
    /// rejections (the chance of each is below `n / 65536`), after which the plain remainder is
    /// used, so the call always finishes in bounded time on a microcontroller.
    pub fn below(&mut self, n: u16) -> u16 {
        if n == 0 {
            return 0;
        }
        // Largest multiple of n that fits in 0..=65535 (as a u32 so 65536 is representable).
        let span = 65_536_u32;
        let limit = span.saturating_sub(span.checked_rem(u32::from(n)).unwrap_or(0));
        let mut draw = u32::from(self.next_u16());
        let mut tries = 0_u8;
        while draw >= limit && tries < 4 {
            draw = u32::from(self.next_u16());
            tries = tries.saturating_add(1);
        }
        draw.checked_rem(u32::from(n)).unwrap_or(0) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Golden outputs: renew them only if the generator is changed on purpose
    /// (print `XorShift32::new(1)` outputs and paste them here).
    #[test]
    fn golden_sequence_from_seed_one() {
        let mut r = XorShift32::new(1);
        let got: [u32; 4] = [r.next_u32(), r.next_u32(), r.next_u32(), r.next_u32()];
        assert_eq!(got, [270_369, 67_634_689, 2_647_435_461, 307_599_695]);
    }

    #[test]
    fn zero_seed_is_not_absorbing() {
        let mut r = XorShift32::new(0);
        assert_ne!(r.next_u32(), 0);
        assert_ne!(r.state(), 0);
    }

    #[test]
    fn below_stays_in_range() {
        let mut r = XorShift32::new(7);
        for n in [1_u16, 2, 3, 7, 964, 65_535] {
            for _ in 0..1000 {
                assert!(r.below(n) < n);
            }
        }
        assert_eq!(r.below(0), 0);
    }
}
