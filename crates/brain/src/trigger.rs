//! Schmitt triggers: a threshold with separate enter and leave levels.
//!
//! The paper's robots shook after a sudden stop (body inertia), so a reading near a single
//! threshold flipped the state back and forth and punished the right action. A Schmitt
//! trigger, as in electronics, turns on at the *enter* level and off only when the reading has
//! come back past the *leave* level. Setting `leave == enter` gives the plain single threshold
//! that the E5 comparison runs against.
//!
//! Triggers are stored as single bits in a [`TriggerBank`] so the whole bank costs two bytes.

/// Enter and leave levels of one threshold, in the units of the reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Levels {
    /// The level at which the trigger turns on.
    pub enter: i32,
    /// The level the reading must come back past for the trigger to turn off.
    pub leave: i32,
}

impl Levels {
    /// Enter and leave levels.
    pub const fn new(enter: i32, leave: i32) -> Self {
        Self { enter, leave }
    }

    /// A plain single threshold (no hysteresis).
    pub const fn single(level: i32) -> Self {
        Self {
            enter: level,
            leave: level,
        }
    }

    /// The same threshold with the hysteresis removed (leave moved onto enter).
    pub const fn without_hysteresis(self) -> Self {
        Self::single(self.enter)
    }
}

/// Which way a trigger points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// On when the reading is high: on at `reading >= enter`, off at `reading < leave`
    /// (`leave <= enter`).
    Rising,
    /// On when the reading is low: on at `reading <= enter`, off at `reading > leave`
    /// (`leave >= enter`).
    Falling,
}

/// The next state of one trigger given its current state and a reading.
///
/// Levels given the wrong way round (leave past enter) are not an error: the trigger then
/// behaves as a single threshold at `enter`.
pub const fn schmitt(on: bool, reading: i32, levels: Levels, dir: Direction) -> bool {
    match dir {
        Direction::Rising => {
            let leave = if levels.leave > levels.enter {
                levels.enter
            } else {
                levels.leave
            };
            if on {
                reading >= leave
            } else {
                reading >= levels.enter
            }
        }
        Direction::Falling => {
            let leave = if levels.leave < levels.enter {
                levels.enter
            } else {
                levels.leave
            };
            if on {
                reading <= leave
            } else {
                reading <= levels.enter
            }
        }
    }
}

/// Up to 16 trigger states packed into bits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TriggerBank(u16);

impl TriggerBank {
    /// All triggers off.
    pub const fn new() -> Self {
        Self(0)
    }

    /// The state of trigger `bit` (bits beyond 15 read as off).
    pub const fn get(&self, bit: u8) -> bool {
        match 1_u16.checked_shl(bit as u32) {
            Some(m) => self.0 & m != 0,
            None => false,
        }
    }

    /// Set the state of trigger `bit` (bits beyond 15 are ignored).
    pub fn set(&mut self, bit: u8, on: bool) {
        if let Some(m) = 1_u16.checked_shl(u32::from(bit)) {
            if on {
                self.0 |= m;
            } else {
                self.0 &= !m;
            }
        }
    }

    /// Feed `reading` to trigger `bit` and return its new state (a bit beyond 15 reads as
    /// off and keeps no state, as with [`get`](Self::get) and [`set`](Self::set)).
    pub fn feed(&mut self, bit: u8, reading: i32, levels: Levels, dir: Direction) -> bool {
        // The mask once (an 8-bit chip shifts one place per instruction).
        let Some(m) = 1_u16.checked_shl(u32::from(bit)) else {
            return schmitt(false, reading, levels, dir);
        };
        let on = schmitt(self.0 & m != 0, reading, levels, dir);
        if on {
            self.0 |= m;
        } else {
            self.0 &= !m;
        }
        on
    }

    /// Turn off the triggers in `mask`.
    pub fn clear_mask(&mut self, mask: u16) {
        self.0 &= !mask;
    }

    /// The raw bits.
    pub const fn bits(&self) -> u16 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rising_has_hysteresis() {
        let l = Levels::new(100, 80);
        let mut on = false;
        let seq = [50, 99, 100, 90, 81, 80, 79, 95, 100];
        let want = [false, false, true, true, true, true, false, false, true];
        for (r, w) in seq.iter().zip(want) {
            on = schmitt(on, *r, l, Direction::Rising);
            assert_eq!(on, w, "reading {r}");
        }
    }

    #[test]
    fn falling_has_hysteresis() {
        let l = Levels::new(12, 15);
        let mut on = false;
        let seq = [20, 13, 12, 14, 15, 16, 13];
        let want = [false, false, true, true, true, false, false];
        for (r, w) in seq.iter().zip(want) {
            on = schmitt(on, *r, l, Direction::Falling);
            assert_eq!(on, w, "reading {r}");
        }
    }

    #[test]
    fn single_threshold_flips_on_every_crossing() {
        let l = Levels::new(100, 80).without_hysteresis();
        let mut on = false;
        let mut flips = 0;
        for r in [99, 101, 99, 101, 99, 101] {
            let n = schmitt(on, r, l, Direction::Rising);
            flips += usize::from(n != on);
            on = n;
        }
        assert_eq!(flips, 5);
    }

    #[test]
    fn feed_is_get_schmitt_set() {
        let l = Levels::new(100, 80);
        for bit in 0..20_u8 {
            for start in [0_u16, 0xFFFF, 0x5A5A] {
                for r in [0, 79, 80, 99, 100, 200] {
                    for dir in [Direction::Rising, Direction::Falling] {
                        let (mut a, mut b) = (TriggerBank(start), TriggerBank(start));
                        let on = schmitt(a.get(bit), r, l, dir);
                        a.set(bit, on);
                        assert_eq!(b.feed(bit, r, l, dir), on);
                        assert_eq!(a, b, "bit {bit} start {start:#x} reading {r}");
                    }
                }
            }
        }
    }

    #[test]
    fn bank_bits() {
        let mut b = TriggerBank::new();
        b.set(3, true);
        b.set(15, true);
        b.set(16, true); // ignored
        assert!(b.get(3) && b.get(15) && !b.get(16) && !b.get(2));
        b.clear_mask(1 << 3);
        assert!(!b.get(3));
    }
}
