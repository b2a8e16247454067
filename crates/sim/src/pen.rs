//! Pens: every robot's trail, kept for rendering.
//!
//! Why decimate: a 16-minute run at 32 ms is 30 000 steps per robot; a point every few
//! millimetres is already finer than any picture shows, and a cap with halving keeps memory
//! bounded for runs of any length (the spacing doubles each time the cap is reached).

use crate::geom::Vec2;

/// One trail point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailPoint {
    /// Simulated time, ms.
    pub t_ms: u64,
    /// Position, cm.
    pub p: Vec2,
}

/// A robot's trail.
#[derive(Clone, Debug)]
pub struct Trail {
    points: Vec<TrailPoint>,
    /// The newest point's position, kept beside the list: every step compares with it, and
    /// here it is in the robot's own cache lines, not at the far end of the list.
    last: Option<Vec2>,
    min_step: f64,
    base_step: f64,
    max_points: usize,
}

impl Trail {
    /// An empty trail keeping a point each `min_step` cm, at most `max_points` points.
    pub fn new(min_step: f64, max_points: usize) -> Self {
        Self {
            points: Vec::new(),
            last: None,
            min_step,
            base_step: min_step,
            max_points: max_points.max(16),
        }
    }

    /// Forget every point.
    pub fn clear(&mut self) {
        self.points.clear();
        self.last = None;
        self.min_step = self.base_step;
    }

    /// Record a position: kept if far enough from the last kept point.
    #[inline]
    pub fn push(&mut self, t_ms: u64, p: Vec2) {
        if let Some(last) = self.last {
            if (p - last).len_sq() < self.min_step * self.min_step {
                return;
            }
        }
        self.keep(t_ms, p);
    }

    /// Keep a point (the rarer path of [`push`](Self::push)).
    #[inline(never)]
    fn keep(&mut self, t_ms: u64, p: Vec2) {
        self.points.push(TrailPoint { t_ms, p });
        self.last = Some(p);
        if self.points.len() > self.max_points {
            // Keep every other point (and the newest), double the spacing.
            let last = *self.points.last().unwrap_or(&TrailPoint { t_ms, p });
            let mut k = 0;
            self.points.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            if self.points.last() != Some(&last) {
                self.points.push(last);
            }
            self.min_step *= 2.0;
        }
    }

    /// The kept points, oldest first.
    pub fn points(&self) -> &[TrailPoint] {
        &self.points
    }
}
