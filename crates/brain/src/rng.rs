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
    // Out of line on the AVR: its 32-bit shifts are long there, and it has several callers.
    #[cfg_attr(target_arch = "avr", inline(never))]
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
        // Draws from the largest multiple of n that fits in 0..=65535 on are rejected: from
        // 65536 − (65536 mod n), none when n divides 65536. All in 16-bit arithmetic (an
        // 8-bit chip's 32-bit division is slow and large): 65536 mod n is
        // ((65535 mod n) + 1) mod n, and 65535 mod n + 1 ≤ n fits.
        // ((65535 mod n) + 1) mod n without a second division: the sum is at most n, and
        // only n itself wraps to 0.
        let r = u16::MAX.checked_rem(n).unwrap_or(0).wrapping_add(1);
        let rem = if r == n { 0 } else { r };
        let reject_from = 0_u16.wrapping_sub(rem);
        let rejected = |d: u16| rem != 0 && d >= reject_from;
        // One draw site (an 8-bit chip inlines the generator once): a draw, and up to four
        // more while rejected.
        let mut tries = 0_u8;
        let draw = loop {
            let d = self.next_u16();
            if !rejected(d) || tries >= 4 {
                break d;
            }
            tries = tries.saturating_add(1);
        };
        draw.checked_rem(n).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    /// `below` as it was written first, in 32-bit arithmetic: the 16-bit one must equal it.
    fn below_u32(rng: &mut super::XorShift32, n: u16) -> u16 {
        if n == 0 {
            return 0;
        }
        let span = 65_536_u32;
        let limit = span - span % u32::from(n);
        let mut draw = u32::from(rng.next_u16());
        let mut tries = 0_u8;
        while draw >= limit && tries < 4 {
            draw = u32::from(rng.next_u16());
            tries += 1;
        }
        (draw % u32::from(n)) as u16
    }

    #[test]
    fn below_in_16_bits_is_below_in_32() {
        for n in 0..=u16::MAX {
            let (mut a, mut b) = (
                super::XorShift32::new(u32::from(n) | 1),
                super::XorShift32::new(u32::from(n) | 1),
            );
            for _ in 0..8 {
                assert_eq!(a.below(n), below_u32(&mut b, n), "n = {n}");
            }
            assert_eq!(a, b);
        }
    }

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
