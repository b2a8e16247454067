//! Why an E4 trial did not finish: each unfinished trial is put down to one cause, looked for
//! in this order over the trial's last [`WINDOW_MS`]:
//!
//! 1. **pile-up**: two or more chasers locked on to one uncaptured target, each within
//!    [`PILE_CM`] of it (the follow band ends at 35 cm), without a break for [`PILE_MS`] or
//!    more;
//! 2. **stuck**: a robot (a chaser, or a target not yet captured) that stayed within
//!    [`STUCK_CM`] of where it was at the start of the window (sampled once a second);
//! 3. **never heard**: an uncaptured target that no chaser was locked on to in any control
//!    step of the window;
//! 4. **other**: none of these (the chasers heard every target, yet did not hold one long
//!    enough).

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use teachbots_sim::geom::Vec2;
use teachbots_sim::{Kind, SimError, StepHooks, World};

/// The stretch at the end of a trial that its cause is looked for in, ms.
pub const WINDOW_MS: u64 = 60_000;
/// How long chasers must crowd one target to count as a pile-up, ms.
pub const PILE_MS: u64 = 30_000;
/// How near the target each crowding chaser is, cm.
pub const PILE_CM: f64 = 40.0;
/// A robot that stays this near its place for the whole window is stuck, cm.
pub const STUCK_CM: f64 = 5.0;

/// Why a trial did not finish.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// Two or more chasers crowding one target for 30 s or more.
    PileUp,
    /// A robot that did not move 5 cm in the last minute.
    Stuck,
    /// A target that no chaser locked on to in the last minute.
    NeverHeard,
    /// None of the above.
    Other,
}

impl Cause {
    /// The name in files (`pile_up`, `stuck`, `never_heard`, `other`).
    pub fn name(self) -> &'static str {
        match self {
            Self::PileUp => "pile_up",
            Self::Stuck => "stuck",
            Self::NeverHeard => "never_heard",
            Self::Other => "other",
        }
    }
}

/// Unfinished trials counted by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CauseCounts {
    /// [`Cause::PileUp`].
    pub pile_up: usize,
    /// [`Cause::Stuck`].
    pub stuck: usize,
    /// [`Cause::NeverHeard`].
    pub never_heard: usize,
    /// [`Cause::Other`].
    pub other: usize,
}

impl CauseCounts {
    /// Count `causes`.
    pub fn of(causes: impl Iterator<Item = Cause>) -> Self {
        let mut c = Self::default();
        for k in causes {
            *match k {
                Cause::PileUp => &mut c.pile_up,
                Cause::Stuck => &mut c.stuck,
                Cause::NeverHeard => &mut c.never_heard,
                Cause::Other => &mut c.other,
            } += 1;
        }
        c
    }

    /// All counted.
    pub fn total(&self) -> usize {
        self.pile_up + self.stuck + self.never_heard + self.other
    }
}

/// A step hook that ends the trial when every target is captured and keeps what is needed to
/// name the cause when it does not end.
pub(crate) struct Watch {
    chasers: Vec<usize>,
    /// (index, ID) of each target.
    targets: Vec<(usize, u8)>,
    /// Per target: the last time a chaser was locked on to it, ms.
    last_locked: Vec<Option<u64>>,
    /// Per target: since when chasers crowd it without a break, ms.
    crowded_since: Vec<Option<u64>>,
    /// The last time a pile-up of [`PILE_MS`] or more was going on, ms.
    last_pile: Option<u64>,
    /// Each robot's position once a second, the last [`WINDOW_MS`] of them and one more.
    positions: VecDeque<(u64, Vec<Vec2>)>,
}

impl Watch {
    pub(crate) fn new(w: &World) -> Self {
        let of = |k: Kind| {
            w.robots()
                .iter()
                .enumerate()
                .filter(move |(_, r)| r.kind() == k)
        };
        let targets: Vec<(usize, u8)> = of(Kind::Target).map(|(i, r)| (i, r.id())).collect();
        Self {
            chasers: of(Kind::Chaser).map(|(i, _)| i).collect(),
            last_locked: vec![None; targets.len()],
            crowded_since: vec![None; targets.len()],
            targets,
            last_pile: None,
            positions: VecDeque::new(),
        }
    }

    fn taken(w: &World, id: u8) -> bool {
        w.captures().iter().any(|c| c.target == id)
    }

    /// The cause of a trial that did not finish, from the world at its end.
    pub(crate) fn cause(&self, w: &World) -> Cause {
        let now = w.time_ms();
        let start = now.saturating_sub(WINDOW_MS);
        if self.last_pile.is_some_and(|t| t >= start) {
            return Cause::PileUp;
        }
        // The positions at the start of the window (the oldest sample kept).
        if let Some((_, first)) = self.positions.front() {
            let moving = |i: usize| match w.robots()[i].kind() {
                Kind::Chaser => true,
                Kind::Target => !Self::taken(w, w.robots()[i].id()),
            };
            let stuck = (0..first.len()).filter(|&i| moving(i)).any(|i| {
                self.positions
                    .iter()
                    .all(|(_, p)| (p[i] - first[i]).len() < STUCK_CM)
            });
            if stuck {
                return Cause::Stuck;
            }
        }
        let unheard = self
            .targets
            .iter()
            .zip(&self.last_locked)
            .any(|(&(_, id), t)| !Self::taken(w, id) && !t.is_some_and(|t| t >= start));
        if unheard {
            Cause::NeverHeard
        } else {
            Cause::Other
        }
    }
}

impl StepHooks for Watch {
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        let now = w.time_ms();
        for (k, &(ti, id)) in self.targets.iter().enumerate() {
            if Self::taken(w, id) {
                self.crowded_since[k] = None;
                continue;
            }
            let at = w.robots()[ti].position();
            let mut locked = 0;
            let mut near = 0;
            for &c in &self.chasers {
                let r = &w.robots()[c];
                if r.chaser().is_some_and(|b| b.locked() == id) {
                    locked += 1;
                    near += usize::from((r.position() - at).len() <= PILE_CM);
                }
            }
            if locked > 0 {
                self.last_locked[k] = Some(now);
            }
            if near >= 2 {
                let since = *self.crowded_since[k].get_or_insert(now);
                if now - since >= PILE_MS {
                    self.last_pile = Some(now);
                }
            } else {
                self.crowded_since[k] = None;
            }
        }
        if now % 1000 < u64::from(w.step_ms()) {
            self.positions
                .push_back((now, w.robots().iter().map(|r| r.position()).collect()));
            while self
                .positions
                .front()
                .is_some_and(|(t, _)| now - t > WINDOW_MS)
            {
                self.positions.pop_front();
            }
        }
        Ok(())
    }

    fn finished(&self, w: &World) -> bool {
        w.all_captured()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_are_counted_each_in_its_own_field() {
        let c =
            CauseCounts::of([Cause::PileUp, Cause::Stuck, Cause::PileUp, Cause::Other].into_iter());
        assert_eq!((c.pile_up, c.stuck, c.never_heard, c.other), (2, 1, 0, 1));
        assert_eq!(c.total(), 4);
        assert_eq!(Cause::NeverHeard.name(), "never_heard");
    }
}
