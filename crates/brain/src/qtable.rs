//! Q-tables of `u8` and the three learning rules.
//!
//! * [`QTable::update_compact`] — Algorithm 1, the compact Q-learning of Asadpour & Siegwart
//!   (2004) as SPEC §1 reads it: no α, no γ; the discounted future is replaced by a small step
//!   bonus [`step_bonus`] read from `max_a' Q(s', a')`, and
//!   `Q(s,a) ← clamp(Q(s,a) + m·r + f, 0, Q_MAX)`.
//! * [`QTable::update_teacher`] — Algorithm 2 with the paper's excess-training rule: when
//!   `Q(s,a) + r + f` passes `Q_MAX`, the excess is taken off it *and off every other action of
//!   the state* (floored at 0), so long teaching keeps the actions' order instead of piling
//!   several actions up at `Q_MAX`.
//! * [`QTable::update_plain_cap`] — the same update with a plain clamp, kept for the E5
//!   comparison.
//!
//! All arithmetic is done in `i16` (a `u8` plus a bounded reward cannot overflow it) and the
//! result is clamped, so nothing wraps. Out-of-range state or action indices are refused with
//! [`IndexError`] and leave the table unchanged.

use crate::rng::XorShift32;

/// The highest value a Q-table entry may hold; 15 below 255 leaves headroom for one update.
pub const Q_MAX: u8 = 240;

/// A state or action index outside the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IndexError {
    /// The state index that was asked for.
    pub state: usize,
    /// The action index that was asked for.
    pub action: usize,
}

impl core::fmt::Display for IndexError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "Q-table index out of range: state {} action {}",
            self.state, self.action
        )
    }
}

/// The step bonus `f` that stands in for the discounted future value:
/// `0` if `max ≤ 20`, `1` if `> 20`, `2` if `> 40`, `4` if `> 80`.
pub const fn step_bonus(max_next: u8) -> i16 {
    if max_next > 80 {
        4
    } else if max_next > 40 {
        2
    } else if max_next > 20 {
        1
    } else {
        0
    }
}

/// A Q-table of `S` states and `A` actions, each entry a `u8` in `0..=Q_MAX`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QTable<const S: usize, const A: usize> {
    q: [[u8; A]; S],
}

impl<const S: usize, const A: usize> Default for QTable<S, A> {
    fn default() -> Self {
        Self::zeroed()
    }
}

impl<const S: usize, const A: usize> QTable<S, A> {
    /// Number of states.
    pub const STATES: usize = S;
    /// Number of actions.
    pub const ACTIONS: usize = A;

    /// A table of zeros.
    pub const fn zeroed() -> Self {
        Self { q: [[0; A]; S] }
    }

    /// A table from rows; entries above `Q_MAX` are clamped to it.
    pub fn from_rows(rows: [[u8; A]; S]) -> Self {
        let mut q = rows;
        for row in q.iter_mut() {
            for v in row.iter_mut() {
                if *v > Q_MAX {
                    *v = Q_MAX;
                }
            }
        }
        Self { q }
    }

    /// Replace every entry in place with `value(i)`, `i` counting state-major from 0 (entry
    /// `(s, a)` is `i = s·A + a`), clamped to `Q_MAX` as [`from_rows`](Self::from_rows)
    /// clamps. A firmware fills its tables this way straight from a received frame or its
    /// EEPROM, with no table-sized value on its stack.
    pub fn fill_with(&mut self, mut value: impl FnMut(usize) -> u8) {
        for (i, v) in self.q.as_flattened_mut().iter_mut().enumerate() {
            *v = value(i).min(Q_MAX);
        }
    }

    /// Small random initial values in `0..=max_init` (the compact method starts at 0..9).
    pub fn randomized(rng: &mut XorShift32, max_init: u8) -> Self {
        let mut t = Self::zeroed();
        let span = u16::from(max_init.min(Q_MAX)).saturating_add(1);
        for row in t.q.iter_mut() {
            for v in row.iter_mut() {
                *v = rng.below(span) as u8;
            }
        }
        t
    }

    /// The rows, state-major.
    pub const fn rows(&self) -> &[[u8; A]; S] {
        &self.q
    }

    /// The row of one state.
    pub fn row(&self, state: usize) -> Option<&[u8; A]> {
        self.q.get(state)
    }

    /// One entry.
    pub fn get(&self, state: usize, action: usize) -> Option<u8> {
        self.q.get(state).and_then(|r| r.get(action)).copied()
    }

    /// Set one entry (clamped to `Q_MAX`).
    pub fn set(&mut self, state: usize, action: usize, value: u8) -> Result<(), IndexError> {
        let slot = self
            .q
            .get_mut(state)
            .and_then(|r| r.get_mut(action))
            .ok_or(IndexError { state, action })?;
        *slot = value.min(Q_MAX);
        Ok(())
    }

    /// `max_a Q(state, a)`; 0 for an unknown state.
    pub fn max(&self, state: usize) -> u8 {
        self.q.get(state).map_or(0, |r| row_max(r))
    }

    /// The greedy action: the highest value; **ties go to the lowest action index**
    /// (the first in the paper's order: turn right, turn left, forward, stop).
    /// Returns 0 for an unknown state.
    pub fn greedy(&self, state: usize) -> usize {
        self.q.get(state).map_or(0, |r| row_greedy(r))
    }

    /// How many actions of `state` share the highest value (1 means no tie).
    pub fn ties_at_max(&self, state: usize) -> usize {
        let m = self.max(state);
        self.q
            .get(state)
            .map(|r| r.iter().filter(|&&v| v == m).count())
            .unwrap_or(0)
    }

    /// Roulette-wheel selection: action `a` with probability `(Q(s,a)+1) / Σ_b (Q(s,b)+1)`.
    /// Returns 0 for an unknown state.
    pub fn roulette(&self, state: usize, rng: &mut XorShift32) -> usize {
        self.q.get(state).map_or(0, |r| row_roulette(r, rng))
    }

    /// Algorithm 1 (compact update): `Q(s,a) ← clamp(Q(s,a) + m·r + f(s'), 0, Q_MAX)`.
    pub fn update_compact(
        &mut self,
        state: usize,
        action: usize,
        reward: i8,
        m: u8,
        next: usize,
    ) -> Result<u8, IndexError> {
        let f = step_bonus(self.max(next));
        let delta = i16::from(reward)
            .saturating_mul(i16::from(m))
            .saturating_add(f);
        self.add_clamped(state, action, delta)
    }

    /// Algorithm 2 with the plain cap: `Q(s,a) ← clamp(Q(s,a) + r + f(s'), 0, Q_MAX)`.
    pub fn update_plain_cap(
        &mut self,
        state: usize,
        action: usize,
        reward: i8,
        next: usize,
    ) -> Result<u8, IndexError> {
        let f = step_bonus(self.max(next));
        self.add_clamped(state, action, i16::from(reward).saturating_add(f))
    }

    /// Algorithm 2 with the excess-training rule: `v = Q(s,a) + r + f(s')`; if `v > Q_MAX`
    /// the excess `e = v − Q_MAX` is removed from it (so it becomes `Q_MAX`) and from every
    /// other action of `s` (floored at 0). Returns the new `Q(s,a)`.
    pub fn update_teacher(
        &mut self,
        state: usize,
        action: usize,
        reward: i8,
        next: usize,
    ) -> Result<u8, IndexError> {
        let f = step_bonus(self.max(next));
        let err = IndexError { state, action };
        let row = self.q.get_mut(state).ok_or(err)?;
        row_teacher(row, action, reward, f).ok_or(err)
    }

    fn add_clamped(&mut self, state: usize, action: usize, delta: i16) -> Result<u8, IndexError> {
        let slot = self
            .q
            .get_mut(state)
            .and_then(|r| r.get_mut(action))
            .ok_or(IndexError { state, action })?;
        *slot = clamp_u8(i16::from(*slot).saturating_add(delta));
        Ok(*slot)
    }
}

// The rules on one row, for any number of actions: one copy of the code serves both
// tables (on an 8-bit chip each table's own copy of each rule costs flash).

/// `max_a` of a row; 0 for an empty one.
fn row_max(row: &[u8]) -> u8 {
    row.iter().copied().max().unwrap_or(0)
}

/// The greedy action of a row (ties to the lowest index).
// Out of line on the AVR: one copy for its several callers (the host inlines it).
#[cfg_attr(target_arch = "avr", inline(never))]
fn row_greedy(row: &[u8]) -> usize {
    let mut best = 0_usize;
    let mut best_v = 0_u8;
    for (a, &v) in row.iter().enumerate() {
        if a == 0 || v > best_v {
            best = a;
            best_v = v;
        }
    }
    best
}

/// Roulette-wheel selection in a row.
fn row_roulette(row: &[u8], rng: &mut XorShift32) -> usize {
    // Each weight is at most 256, so the sum fits u16 for up to 255 actions (the tables have
    // 3 and 4): it wraps nowhere, nor does `pick − w` once `pick ≥ w`.
    let total = row.iter().fold(0_u16, |acc, &v| {
        acc.wrapping_add(u16::from(v)).wrapping_add(1)
    });
    let mut pick = rng.below(total);
    for (a, &v) in row.iter().enumerate() {
        let w = u16::from(v).wrapping_add(1);
        if pick < w {
            return a;
        }
        pick = pick.wrapping_sub(w);
    }
    row.len().saturating_sub(1)
}

/// Algorithm 2 with the excess-training rule on a row, the step bonus `f` given; None for an
/// action outside the row (nothing changed).
fn row_teacher(row: &mut [u8], action: usize, reward: i8, f: i16) -> Option<u8> {
    let old = *row.get(action)?;
    let v = i16::from(old)
        .saturating_add(i16::from(reward))
        .saturating_add(f);
    let qmax = i16::from(Q_MAX);
    if v > qmax {
        let excess = v.saturating_sub(qmax);
        for (b, q) in row.iter_mut().enumerate() {
            if b == action {
                *q = Q_MAX;
            } else {
                *q = clamp_u8(i16::from(*q).saturating_sub(excess));
            }
        }
        Some(Q_MAX)
    } else {
        let slot = row.get_mut(action)?;
        *slot = clamp_u8(v);
        Some(*slot)
    }
}

/// Clamp an `i16` into `0..=Q_MAX`.
const fn clamp_u8(v: i16) -> u8 {
    if v <= 0 {
        0
    } else if v >= Q_MAX as i16 {
        Q_MAX
    } else {
        v as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_bonus_levels() {
        assert_eq!(
            [0, 20, 21, 40, 41, 80, 81, 240].map(step_bonus),
            [0, 0, 1, 1, 2, 2, 4, 4]
        );
    }

    #[test]
    fn greedy_ties_go_to_lowest_index() {
        let t = QTable::<2, 4>::from_rows([[5, 9, 9, 1], [0, 0, 0, 0]]);
        assert_eq!(t.greedy(0), 1);
        assert_eq!(t.greedy(1), 0);
        assert_eq!(t.ties_at_max(0), 2);
        assert_eq!(t.greedy(7), 0);
    }

    #[test]
    fn compact_update_fixture() {
        let mut t = QTable::<2, 3>::from_rows([[10, 0, 0], [90, 0, 0]]);
        // r = 1, m = 3, max Q(s') = 90 > 80 → f = 4: 10 + 3 + 4 = 17
        assert_eq!(t.update_compact(0, 0, 1, 3, 1), Ok(17));
        // r = -2: 17 - 6 + f(max row 1 = 90 → 4) = 15
        assert_eq!(t.update_compact(0, 0, -2, 3, 1), Ok(15));
        // a punishment cannot go below 0
        assert_eq!(t.update_compact(0, 1, -10, 3, 0), Ok(0));
        assert_eq!(
            t.update_compact(5, 0, 1, 3, 0),
            Err(IndexError {
                state: 5,
                action: 0
            })
        );
    }

    #[test]
    fn excess_rule_fixture() {
        let mut t = QTable::<2, 4>::from_rows([[238, 200, 3, 100], [100, 0, 0, 0]]);
        // 238 + 2 + 4 = 244 → excess 4 off the others
        assert_eq!(t.update_teacher(0, 0, 2, 1), Ok(240));
        assert_eq!(t.rows()[0], [240, 196, 0, 96]);
        let mut p = QTable::<2, 4>::from_rows([[238, 239, 3, 100], [100, 0, 0, 0]]);
        assert_eq!(p.update_plain_cap(0, 0, 2, 1), Ok(240));
        assert_eq!(p.update_plain_cap(0, 1, 2, 1), Ok(240));
        assert_eq!(p.ties_at_max(0), 2, "the plain cap piles up ties");
    }

    #[test]
    fn fill_with_is_from_rows_in_place() {
        let rows = [[255, 3, 241], [7, 240, 0]];
        let mut t = QTable::<2, 3>::zeroed();
        t.fill_with(|i| rows.as_flattened()[i]);
        assert_eq!(t, QTable::from_rows(rows));
    }

    #[test]
    fn from_rows_clamps() {
        let t = QTable::<1, 2>::from_rows([[255, 241]]);
        assert_eq!(t.rows()[0], [240, 240]);
    }
}
