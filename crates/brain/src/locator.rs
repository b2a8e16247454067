//! The integer target locator (paper Eqs. 1–5, with the errata of SPEC §1).
//!
//! Two receivers sit at `±d` from the chaser's centre on its left–right axis (receiver 1 on the
//! left). A transmitter of intensity `I` gives each receiver a strength `S_i = K / L_i²`
//! (inverse square, with `I` and the receiver gain normalised into the calibration constant
//! `K`), so `L_i² = K / S_i`. With φ measured from the receiver axis towards receiver 1:
//!
//! ```text
//! L1² = D² − 2dD·cos φ + d²        L2² = D² + 2dD·cos φ + d²
//! D²    = (L1² + L2²)/2 − d²        (Eq. 2, correct as printed once d is the half separation)
//! cos φ = (L2² − L1²) / (4·d·D)     (Eq. 3; the paper prints + and so loses the angle)
//! ```
//!
//! `cos φ = 0` is straight ahead, `> 0` to the left (receiver 1's side), `< 0` to the right.
//!
//! # Fixed point
//! * Lengths are in the calibration's distance unit (the built-in scenarios use 1 cm).
//! * `L_i²` is computed in 1/16 unit² (`FRAC_BITS = 4`): `L_i²·16 = (16·K) / S_i`, one 32-bit
//!   division. `K` must therefore be at most `2^27` ([`K_MAX`]).
//! * `D` comes from a bitwise search (8 steps) for the largest `k ≤ 250` with `k² ≤ D²`
//!   ([`isqrt_floor`]); each `k²` is computed (one 8 × 8-bit multiply on the megaAVR), not
//!   looked up: a 500-byte table of squares would be copied into the SRAM of a Harvard-machine
//!   microcontroller, which the paper's ATmega8535 (512 B) does not have. The whole-unit
//!   distance is rounded to nearest and saturates at 250.
//! * For the angle a finer `D` in 1/16 unit is taken by interpolating between the two squares
//!   around `D²` (`D ≈ k + (D² − k²)/(2k+1)`), then `cos φ × 100` is rounded to nearest and
//!   clamped to −100..100. All intermediate values fit `i32`/`u32`.
//!
//! # Accuracy
//! With noise-free strengths the formulas are exact geometry, so the only errors are integer
//! rounding. Rounding `S` to an integer moves `L²` by up to `L⁴/(2K)`, which moves `cos×100` by
//! up to about `25·D³/(K·d)`; the 1/16-unit fixed point adds about `3.2/(d·D)` (the squared
//! lengths) and `6.3/D` (the interpolated `D`), and the final rounding ½. The built-in calibration (`K = 2^26`, `d = 3` cm) therefore keeps
//! `|D error| ≤ 1` cm and `|cos×100 error| ≤ 3` wherever `3d ≤ D ≤ 250` cm (measured worst case
//! over a dense sweep: 0.5 cm and 2.2); a smaller `K·d` loosens the angle bound at long range as
//! the formula says. The property tests in `tests/locator.rs` check both against float
//! geometry, with the strengths quantised to integers as the simulator delivers them.

/// The largest whole-unit distance the locator gives: `D` saturates here.
pub const MAX_DISTANCE: u8 = 250;

/// Fractional bits of the squared lengths.
pub const FRAC_BITS: u32 = 4;
/// The largest calibration constant `K` (so that `K << FRAC_BITS` fits `u32`).
pub const K_MAX: u32 = 1 << 27;

/// Calibration of the receiver pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LocatorCal {
    /// `K` in `S = K / L²` (strength at one distance unit), at most [`K_MAX`].
    pub k: u32,
    /// `d`: half the separation of the two receivers, in distance units.
    pub half_sep: u8,
}

/// A located target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fix {
    /// `D` rounded to whole units, 0..=250 (250 means "250 or further").
    pub distance: u8,
    /// `D` in 1/16 unit (not saturated at 250).
    pub distance_q4: u32,
    /// `cos φ × 100`, −100..=100; positive to the left.
    pub cos100: i8,
}

/// `⌊√x⌋` for `x` up to 62 500 (= 250²), one result bit at a time; 250 for anything larger.
///
/// The squares are computed as the search goes (8 steps), so no table is needed: the same
/// results as a search in a table of the squares 1..=250, proven for every `x` in
/// `0..=70 000` and for random and boundary `x` up to `u32::MAX` by the tests.
pub fn isqrt_floor(x: u32) -> u8 {
    // Every x from 250² on gives 250, so the search runs on x capped there, in 16 bits
    // (an 8-bit chip compares two bytes instead of four).
    let x = x.min(62_500) as u16;
    // Invariant: r² ≤ x, and r is ⌊√x⌋ in its bits above `bit`. Each candidate is at most
    // 255, so its square (≤ 65 025) fits u16 and is one 8 × 8-bit multiply on the megaAVR.
    let mut r = 0_u8;
    let mut bit = 0x80_u8;
    while bit != 0 {
        let c = r | bit;
        if u16::from(c).wrapping_mul(u16::from(c)) <= x {
            r = c;
        }
        bit >>= 1;
    }
    r
}

/// `L² · 16 = 16·K / S`; None for a zero strength or an out-of-range `K`.
fn len_sq_q4(k: u32, s: u32) -> Option<u32> {
    let num = k.checked_mul(1 << FRAC_BITS)?;
    num.checked_div(s)
}

/// `n / d` (0 for `d = 0`), in 16-bit arithmetic when both fit. The interpolation took its
/// quotient this way until one 32-bit division proved 42 B smaller on the 8-bit chip (and a
/// few hundred cycles slower); kept as the reference of the tests.
#[cfg(test)]
fn div_narrow(n: u32, d: u32) -> u32 {
    match (u16::try_from(n), u16::try_from(d)) {
        (Ok(n), Ok(d)) => n.checked_div(d).map_or(0, u32::from),
        _ => n.checked_div(d).unwrap_or(0),
    }
}

/// Whole-unit and 1/16-unit distance from `D²` in 1/16 unit².
///
/// No step can overflow, so the arithmetic wraps (8-bit code is smaller than saturating):
/// `k ≤ 250`, so `16·k²` ≤ 1 000 000 and `16·k + 4` fit easily; `k² ≤ ⌊D²⌋` (the search's
/// invariant), so `16·k² ≤ dd_q4` and the remainder `r = dd_q4 − 16·k²` does not underflow;
/// and `16·k + frac ≤ 4 000 + u32::MAX / 501`. `D² > (k + ½)² = k² + k + ¼` is
/// `r > 16·k + 4`; rounding up never passes 250 below 250² (there `k ≤ 249`), and from 250²
/// on the distance saturates at 250.
fn distance_from_sq_q4(dd_q4: u32) -> (u8, u32) {
    let k = isqrt_floor(dd_q4 >> FRAC_BITS);
    let k16 = u16::from(k);
    let rem = dd_q4.wrapping_sub(u32::from(k16.wrapping_mul(k16)) << FRAC_BITS);
    let k_q4 = k16 << FRAC_BITS;
    let up = rem > u32::from(k_q4.wrapping_add(4));
    let rounded = k.wrapping_add(u8::from(up)).min(MAX_DISTANCE);
    // The divisor 2k + 1 is odd, so never zero (and the zero check compiles away).
    let frac = rem
        .checked_div(u32::from(k16.wrapping_shl(1) | 1))
        .unwrap_or(0);
    (rounded, u32::from(k_q4).wrapping_add(frac))
}

/// Locate a target from the two strengths (receiver 1 left, receiver 2 right).
///
/// When only one receiver hears the target (the other is outside its aperture or blocked),
/// the target is taken to be fully on that side (`cos×100 = ±100`) at `D ≈ L_i`. None when
/// neither hears it.
pub fn locate(s1: u32, s2: u32, cal: &LocatorCal) -> Option<Fix> {
    let l1 = len_sq_q4(cal.k, s1);
    let l2 = len_sq_q4(cal.k, s2);
    let (l1, l2) = match (l1, l2) {
        (None, None) => return None,
        (Some(l), None) | (None, Some(l)) => {
            let (distance, distance_q4) = distance_from_sq_q4(l);
            let cos100 = if s1 != 0 { 100 } else { -100 };
            return Some(Fix {
                distance,
                distance_q4,
                cos100,
            });
        }
        (Some(a), Some(b)) => (a, b),
    };
    // No step below can overflow, so the arithmetic wraps (smaller 8-bit code than
    // saturating): d ≤ 255, so d² fits u16; each half of a u32 is below 2^31, so their sum
    // fits; |diff| ≤ 2^24, so 100·|diff| < 2^31; 4·d·min(D, 2^20) ≤ 1020·2^20 < 2^31.
    let d = u16::from(cal.half_sep);
    let d_sq_q4 = u32::from(d.wrapping_mul(d)) << FRAC_BITS;
    let dd_q4 = (l1 >> 1).wrapping_add(l2 >> 1).saturating_sub(d_sq_q4);
    let (distance, distance_q4) = distance_from_sq_q4(dd_q4);
    // Keep the difference small enough that ×100 cannot overflow i32.
    const DIFF_LIMIT: u32 = 1 << 24;
    let (a, b) = (l1.min(DIFF_LIMIT), l2.min(DIFF_LIMIT));
    // cos φ ≥ 0 (to the left) when L2 ≥ L1. The quotient is taken on the magnitudes, in
    // unsigned arithmetic, and capped where the signed rounding `num ± den/2` saturated
    // (i32::MAX, or 2^31 below zero): the same value as the signed form for every input.
    let left = b >= a;
    let mag = if left {
        b.wrapping_sub(a)
    } else {
        a.wrapping_sub(b)
    };
    let num = mag.wrapping_mul(100);
    let den = u32::from(d)
        .wrapping_mul(4)
        .wrapping_mul(distance_q4.min(1 << 20));
    let cap = if left { i32::MAX as u32 } else { 1 << 31 };
    let q = match num.wrapping_add(den >> 1).min(cap).checked_div(den) {
        Some(q) => q,
        // den = 0: ±100 by the sign of the difference, 0 for none.
        None if mag == 0 => 0,
        None => 100,
    };
    let q = q.min(100) as i8;
    Some(Fix {
        distance,
        distance_q4,
        cos100: if left { q } else { q.wrapping_neg() },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAL: LocatorCal = LocatorCal {
        k: 1 << 26,
        half_sep: 3,
    };

    /// The search of the original firmware: a binary search in a table of the squares
    /// 1..=250 (`SQUARES[i] = (i+1)²`). The table-free search must agree with it everywhere.
    /// [`isqrt_floor`] as it was before the bitwise search (a binary search on `lo..hi`,
    /// 9 steps): the new one must equal it for every `x`.
    fn isqrt_binary_search(x: u32) -> u8 {
        let x = x.min(62_500) as u16;
        let mut lo = 0_u8;
        let mut hi = 251_u16;
        while hi - u16::from(lo) > 1 {
            let mid = u16::from(lo) + (hi - u16::from(lo)) / 2;
            if mid * mid <= x {
                lo = mid as u8;
            } else {
                hi = mid;
            }
        }
        lo
    }

    fn isqrt_by_table(x: u32) -> u8 {
        let squares: Vec<u32> = (1..=250_u32).map(|k| k * k).collect();
        let (mut lo, mut hi) = (0_usize, squares.len());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if squares[mid] <= x {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo as u8
    }

    /// The locator as it was before its arithmetic was narrowed for the 8-bit chip (signed
    /// and saturating, the distance by the table search): the reference the narrowed
    /// [`locate`] must equal for every input.
    fn locate_signed(s1: u32, s2: u32, cal: &LocatorCal) -> Option<Fix> {
        let l1 = len_sq_q4(cal.k, s1);
        let l2 = len_sq_q4(cal.k, s2);
        let (l1, l2) = match (l1, l2) {
            (None, None) => return None,
            (Some(l), None) | (None, Some(l)) => {
                let (distance, distance_q4) = distance_reference(l);
                let cos100 = if s1 != 0 { 100 } else { -100 };
                return Some(Fix {
                    distance,
                    distance_q4,
                    cos100,
                });
            }
            (Some(a), Some(b)) => (a, b),
        };
        let d = u32::from(cal.half_sep);
        let d_sq_q4 = d.saturating_mul(d) << FRAC_BITS;
        let dd_q4 = (l1 / 2).saturating_add(l2 / 2).saturating_sub(d_sq_q4);
        let (distance, distance_q4) = distance_reference(dd_q4);
        // Keep the difference small enough that ×100 cannot overflow i32.
        const DIFF_LIMIT: i32 = 1 << 24;
        let diff =
            (l2.min(DIFF_LIMIT as u32) as i32).saturating_sub(l1.min(DIFF_LIMIT as u32) as i32);
        let num = diff.saturating_mul(100);
        let den = (d as i32)
            .saturating_mul(4)
            .saturating_mul(distance_q4.min(1 << 20) as i32);
        let cos = if den == 0 {
            diff.signum().saturating_mul(100)
        } else {
            let half = den / 2;
            let rounded = if num >= 0 {
                num.saturating_add(half)
            } else {
                num.saturating_sub(half)
            };
            rounded.checked_div(den).unwrap_or(0)
        };
        Some(Fix {
            distance,
            distance_q4,
            cos100: cos.clamp(-100, 100) as i8,
        })
    }

    fn distance_reference(dd_q4: u32) -> (u8, u32) {
        let whole_sq = dd_q4 >> FRAC_BITS;
        let k = isqrt_by_table(whole_sq);
        let k32 = u32::from(k);
        let k_sq_q4 = u32::from(u16::from(k).wrapping_mul(u16::from(k))) << FRAC_BITS;
        let rounded = if whole_sq >= 62_500 {
            250
        } else if dd_q4 > k_sq_q4.wrapping_add(k32 << FRAC_BITS).wrapping_add(4) {
            // D² > (k + ½)² = k² + k + ¼
            k.wrapping_add(1)
        } else {
            k
        };
        let frac = div_narrow(
            dd_q4.wrapping_sub(k_sq_q4),
            k32.wrapping_mul(2).wrapping_add(1),
        );
        let fine = (k32 << FRAC_BITS).wrapping_add(frac);
        (rounded, fine)
    }

    #[test]
    fn narrowed_distance_equals_the_old_one() {
        for dd in (0..=1_100_000_u32).chain(u32::MAX - 100_000..=u32::MAX) {
            assert_eq!(distance_from_sq_q4(dd), distance_reference(dd), "{dd}");
        }
        let mut rng = crate::XorShift32::new(0xD15);
        for _ in 0..200_000 {
            let dd = rng.next_u32() >> (rng.next_u32() % 32);
            assert_eq!(distance_from_sq_q4(dd), distance_reference(dd), "{dd}");
        }
    }

    #[test]
    fn narrowed_locator_equals_the_signed_one() {
        let mut rng = crate::XorShift32::new(0x10CA7E);
        let cals = [
            CAL,
            LocatorCal {
                k: 32_400,
                half_sep: 3,
            },
            LocatorCal {
                k: K_MAX,
                half_sep: 255,
            },
            LocatorCal { k: 1, half_sep: 0 },
            LocatorCal {
                k: u32::MAX,
                half_sep: 200,
            },
        ];
        let edges = [0, 1, 2, 3, 7, 100, 1 << 16, 1 << 24, u32::MAX / 2, u32::MAX];
        for cal in cals {
            for s1 in edges {
                for s2 in edges {
                    assert_eq!(
                        locate(s1, s2, &cal),
                        locate_signed(s1, s2, &cal),
                        "{s1} {s2} {cal:?}"
                    );
                }
            }
        }
        for _ in 0..300_000 {
            let cal = LocatorCal {
                k: rng.next_u32() >> (rng.next_u32() % 32),
                half_sep: rng.next_u16() as u8,
            };
            let s1 = rng.next_u32() >> (rng.next_u32() % 32);
            let s2 = rng.next_u32() >> (rng.next_u32() % 32);
            assert_eq!(
                locate(s1, s2, &cal),
                locate_signed(s1, s2, &cal),
                "{s1} {s2} {cal:?}"
            );
        }
    }

    #[test]
    fn narrow_division_is_division() {
        let edges = [
            0,
            1,
            2,
            3,
            15,
            16,
            501,
            8015,
            65_535,
            65_536,
            1 << 20,
            u32::MAX,
        ];
        for n in edges {
            for d in edges {
                assert_eq!(div_narrow(n, d), n.checked_div(d).unwrap_or(0), "{n} / {d}");
            }
        }
        for n in 0..=9000_u32 {
            for d in [1, 3, 7, 249, 499, 501] {
                assert_eq!(div_narrow(n, d), n / d, "{n} / {d}");
            }
        }
    }

    #[test]
    fn isqrt_fixture() {
        for (x, r) in [
            (0, 0),
            (1, 1),
            (3, 1),
            (4, 2),
            (99, 9),
            (100, 10),
            (62_499, 249),
            (62_500, 250),
            (62_501, 250),
            (99_999, 250),
            (u32::MAX, 250),
        ] {
            assert_eq!(isqrt_floor(x), r, "x = {x}");
        }
        for x in 0..=62_500_u32 {
            let r = u32::from(isqrt_floor(x));
            assert!(r * r <= x && (r + 1) * (r + 1) > x, "x = {x}");
        }
    }

    /// Every `u32`: both searches start from `x.min(62 500)`, so every `x` above 62 500 is the
    /// case `x = 62 500`, and the 62 501 capped values are all compared; the whole range is
    /// also swept (every 65 537th value, and the first and last million) without the cap's
    /// help.
    #[test]
    fn bitwise_isqrt_equals_the_old_binary_search_for_every_input() {
        for x in 0..=62_500_u32 {
            assert_eq!(isqrt_floor(x), isqrt_binary_search(x), "x = {x}");
        }
        let sweep = (0..=u32::MAX / 65_537).map(|i| i * 65_537);
        for x in sweep
            .chain(0..1_000_000)
            .chain(u32::MAX - 1_000_000..=u32::MAX)
        {
            assert_eq!(isqrt_floor(x), isqrt_binary_search(x), "x = {x}");
        }
    }

    #[test]
    fn isqrt_equals_the_table_search_exhaustively() {
        for x in 0..=70_000_u32 {
            assert_eq!(isqrt_floor(x), isqrt_by_table(x), "x = {x}");
        }
        // Every square and its neighbours, and the top of the u32 range.
        for k in 0..=300_u32 {
            for x in [k * k, (k * k).saturating_sub(1), k * k + 1] {
                assert_eq!(isqrt_floor(x), isqrt_by_table(x), "x = {x}");
            }
        }
        for x in (u32::MAX - 1000)..=u32::MAX {
            assert_eq!(isqrt_floor(x), isqrt_by_table(x), "x = {x}");
        }
    }

    /// A target straight ahead at 50 cm: both receivers at L² = 50² + 3² = 2509 cm².
    #[test]
    fn straight_ahead_fixture() {
        let s = (1_u32 << 26) / 2509;
        let f = locate(s, s, &CAL).unwrap();
        assert_eq!((f.distance, f.cos100), (50, 0));
    }

    #[test]
    fn one_receiver_only() {
        let f = locate(1000, 0, &CAL).unwrap();
        assert_eq!(f.cos100, 100);
        assert_eq!(locate(0, 1000, &CAL).unwrap().cos100, -100);
        assert_eq!(locate(0, 0, &CAL), None);
    }

    #[test]
    fn garbage_never_panics() {
        for s1 in [0, 1, 2, 7, 1000, u32::MAX / 2, u32::MAX] {
            for s2 in [0, 1, 3, 999, u32::MAX] {
                for cal in [
                    CAL,
                    LocatorCal {
                        k: u32::MAX,
                        half_sep: 0,
                    },
                    LocatorCal {
                        k: 1,
                        half_sep: 255,
                    },
                ] {
                    if let Some(f) = locate(s1, s2, &cal) {
                        assert!((-100..=100).contains(&f.cos100));
                        assert!(f.distance <= 250);
                    }
                }
            }
        }
    }
}
