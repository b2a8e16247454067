//! Pacing: run the simulation at real time × a speed factor, for a person watching.
//!
//! Why a separate pacer: the world itself knows nothing of wall-clock time (that is what makes
//! it deterministic). The pacer only sleeps between steps so that simulated time tracks
//! `wall time × speed`; the teaching page uses the same API.

use std::time::{Duration, Instant};

/// Keeps simulated time at `speed` × wall time.
#[derive(Clone, Debug)]
pub struct Pacer {
    start: Instant,
    sim_start_ms: u64,
    speed: f64,
}

impl Pacer {
    /// A pacer starting now at simulated time `sim_ms`, running `speed` times real time
    /// (1.0 = real time; must be > 0).
    pub fn new(sim_ms: u64, speed: f64) -> Self {
        Self {
            start: Instant::now(),
            sim_start_ms: sim_ms,
            speed: if speed > 0.0 { speed } else { 1.0 },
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

    /// How long to wait before simulated time `sim_ms` is due (zero if late).
    pub fn due_in(&self, sim_ms: u64) -> Duration {
        let sim = sim_ms.saturating_sub(self.sim_start_ms) as f64 / 1000.0 / self.speed;
        Duration::from_secs_f64(sim).saturating_sub(self.start.elapsed())
    }

    /// Sleep until simulated time `sim_ms` is due.
    pub fn wait(&self, sim_ms: u64) {
        let d = self.due_in(sim_ms);
        if !d.is_zero() {
            std::thread::sleep(d);
        }
    }
}
