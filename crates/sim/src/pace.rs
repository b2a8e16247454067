//! Pacing: run the simulation at real time × a speed factor, for a person watching.
//!
//! Why a separate pacer: the world itself knows nothing of wall-clock time (that is what makes
//! it deterministic). The pacer only sleeps between steps so that simulated time tracks
//! `wall time × speed`; the teaching page uses the same API.

use std::time::{Duration, Instant};

/// The slowest speed a pacer runs at (100 s of wall time per simulated second).
pub const MIN_SPEED: f64 = 0.01;
/// The fastest (beyond it pacing is pointless: a step takes longer than its wall share).
pub const MAX_SPEED: f64 = 10_000.0;

/// Keeps simulated time at `speed` × wall time.
#[derive(Clone, Debug)]
pub struct Pacer {
    start: Instant,
    sim_start_ms: u64,
    speed: f64,
}

impl Pacer {
    /// A pacer starting now at simulated time `sim_ms`, running `speed` times real time
    /// (1.0 = real time). A speed outside [`MIN_SPEED`]`..=`[`MAX_SPEED`] is clamped into it
    /// (NaN runs at real time): callers that take a speed from a person check it first.
    pub fn new(sim_ms: u64, speed: f64) -> Self {
        Self {
            start: Instant::now(),
            sim_start_ms: sim_ms,
            speed: if speed.is_nan() {
                1.0
            } else {
                speed.clamp(MIN_SPEED, MAX_SPEED)
            },
        }
    }

    /// The speed factor.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Change the speed from now on (keeps the current time as the new origin).
    pub fn set_speed(&mut self, sim_ms: u64, speed: f64) {
        *self = Self::new(sim_ms, speed);
    }

    /// How long to wait before simulated time `sim_ms` is due (zero if late). The float
    /// seconds are converted with a check: a wait too long for a `Duration` is `Duration::MAX`.
    pub fn due_in(&self, sim_ms: u64) -> Duration {
        let sim = sim_ms.saturating_sub(self.sim_start_ms) as f64 / 1000.0 / self.speed;
        Duration::try_from_secs_f64(sim)
            .unwrap_or(Duration::MAX)
            .saturating_sub(self.start.elapsed())
    }

    /// Sleep until simulated time `sim_ms` is due.
    pub fn wait(&self, sim_ms: u64) {
        let d = self.due_in(sim_ms);
        if !d.is_zero() {
            std::thread::sleep(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_speed_gives_a_duration_not_a_panic() {
        for speed in [1e-300, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            let p = Pacer::new(0, speed);
            assert!((MIN_SPEED..=MAX_SPEED).contains(&p.speed()), "{speed}");
            let _due: Duration = p.due_in(u64::MAX);
        }
        // At the slowest speed a simulated second is 100 s of wall time.
        let d = Pacer::new(0, MIN_SPEED).due_in(1000);
        assert!(
            d > Duration::from_secs(99) && d <= Duration::from_secs(100),
            "{d:?}"
        );
    }
}
