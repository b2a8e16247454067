//! Neighbour lists kept across steps (Verlet lists): each robot's candidates within the scan
//! radius plus a skin, rebuilt only when some robot has moved more than half the skin since
//! the last build. Robots move well under a centimetre per step, so a list lasts many steps,
//! and a step tests each robot's few candidates instead of every robot in the 3×3 cells of
//! the IR-range grid.
//!
//! Why the result is the same: at a build, a robot's list holds every robot closer than
//! `radius + skin`; until the next build no robot has moved more than `skin / 2`, so every
//! robot now closer than `radius` is in the list. The sense phase then keeps exactly the robots
//! the grid scan kept (closer than the scan radius *and* in the 3×3 cells of the IR-range grid
//! around the robot), and puts the lists whose order matters (IR links, ray candidates) back
//! in the grid scan's order: by the grid cell, then by index.

use crate::geom::Vec2;
use crate::grid::Grid;

/// The lists, their radius and the positions they were built at.
#[derive(Clone, Debug, Default)]
pub(crate) struct Verlet {
    /// Positions at the last build.
    at: Vec<Vec2>,
    /// Each robot's candidates: `items[starts[i]..starts[i + 1]]`, without the robot itself.
    starts: Vec<u32>,
    items: Vec<u32>,
    /// The grid of the builds (cells of at least the list radius).
    grid: Option<Grid>,
    /// Builds so far (for tests and measurements).
    pub(crate) builds: u64,
}

/// How far beyond the scan radius a list reaches, cm.
pub(crate) const SKIN: f64 = 10.0;

impl Verlet {
    /// Make sure every robot's list holds every robot within `radius` of it now (rebuilt when
    /// the robots are not those of the last build or one has moved more than half the skin).
    pub(crate) fn update(&mut self, pos: &[Vec2], radius: f64, bounds: (Vec2, Vec2)) {
        let half = SKIN * 0.5;
        let fresh = self.at.len() == pos.len()
            && self.starts.len() == pos.len() + 1
            && pos
                .iter()
                .zip(&self.at)
                .all(|(p, a)| (*p - *a).len_sq() <= half * half);
        if !fresh {
            self.build(pos, radius, bounds);
        }
    }

    fn build(&mut self, pos: &[Vec2], radius: f64, bounds: (Vec2, Vec2)) {
        self.builds += 1;
        // A little slack over the radius and skin: rounding must never drop a candidate.
        let reach = radius * (1.0 + 1e-9) + SKIN + 1e-3;
        let grid = self
            .grid
            .get_or_insert_with(|| Grid::new(bounds.0, bounds.1, reach));
        grid.rebuild_points(pos.iter().copied());
        self.at.clear();
        self.at.extend_from_slice(pos);
        self.starts.clear();
        self.items.clear();
        self.starts.push(0);
        let r2 = reach * reach;
        for (i, &p) in pos.iter().enumerate() {
            let (rows, _) = grid.around_rows(p);
            for row in rows {
                for &j in row {
                    if j as usize != i && (pos[j as usize] - p).len_sq() < r2 {
                        self.items.push(j);
                    }
                }
            }
            self.starts.push(self.items.len() as u32);
        }
    }

    /// Robot `i`'s candidates.
    #[inline]
    pub(crate) fn list(&self, i: usize) -> &[u32] {
        &self.items[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
}

/// Sort `xs` by `key` (ascending, all keys distinct): insertion sort, for the short and
/// nearly sorted lists of one robot.
#[inline]
pub(crate) fn sort_small<T: Copy>(xs: &mut [T], key: impl Fn(&T) -> u64) {
    for k in 1..xs.len() {
        let x = xs[k];
        let kx = key(&x);
        let mut m = k;
        while m > 0 && key(&xs[m - 1]) > kx {
            xs[m] = xs[m - 1];
            m -= 1;
        }
        xs[m] = x;
    }
}

#[cfg(test)]
mod tests {
    use super::Verlet;
    use crate::world::Pose;

    /// Stepping on kept lists gives the bits of stepping on lists built anew at every step,
    /// through hand placements (a jump across the arena) and a new trial.
    #[test]
    fn kept_lists_step_as_lists_built_every_step() {
        let s = crate::bench::scaled(64).expect("scenario");
        let mut kept = crate::World::new(&s).expect("world");
        let mut fresh = kept.clone();
        let side = s.world.width;
        for t in 0..400u32 {
            if t == 150 || t == 151 {
                for w in [&mut kept, &mut fresh] {
                    // Somewhere free, far from where robot 3 stands.
                    let mut k = 0;
                    while w
                        .place(
                            3,
                            Pose {
                                x: side * (0.1 + 0.01 * f64::from(k)),
                                y: side * 0.9,
                                heading: 1.0,
                            },
                        )
                        .is_err()
                    {
                        k += 1;
                    }
                }
            }
            if t == 300 {
                kept.reset_trial(5).expect("trial");
                fresh.reset_trial(5).expect("trial");
            }
            fresh.verlet = Verlet::default();
            kept.step();
            fresh.step();
            assert_eq!(kept.pose_hash(), fresh.pose_hash(), "step {t}");
            for (a, b) in kept.robots().iter().zip(fresh.robots()) {
                assert_eq!(a.raw(), b.raw(), "step {t}");
            }
        }
        // Built again after each jump and the new trial, and now and then as robots drive;
        // far fewer times than the 400 steps.
        let b = kept.verlet.builds;
        assert!((4..100).contains(&b), "{b} builds");
    }
}
