//! Where robots start (the scenario's poses, or random free spots per trial), and putting a
//! robot somewhere by hand.

use crate::geom::{self, Shape, Vec2};
use crate::rng::{Noise, Stream, at, seed_for};

use super::robot::{Pose, Wheel};
use super::statics::{in_solid, inside};
use super::{SimError, World};

impl World {
    pub(super) fn placement(&self, trial: u32) -> Result<Vec<Pose>, SimError> {
        let s = &self.scenario;
        let r = self.p.radius;
        if !s.placement.random {
            return Ok(s
                .robots
                .iter()
                .map(|rs| {
                    let [x, y, h] =
                        rs.pose
                            .unwrap_or([s.world.width / 2.0, s.world.height / 2.0, 0.0]);
                    Pose {
                        x,
                        y,
                        heading: h.to_radians(),
                    }
                })
                .collect());
        }
        let mut rng = Noise::new(seed_for(s.seed, Stream::Placement, at(trial, 0)));
        let m = self.p.margin;
        let mut placed: Vec<Pose> = Vec::new();
        // The robots placed so far, by cell of a grid whose cells are at least the spacing
        // two robots need: a spot is tested against the 3×3 cells around it, which hold every
        // placed robot closer than the spacing (the same test as against all of them).
        let gap = (2.0 * r + m) * (2.0 * r + m);
        let mut near = Placed::new(s.world.width, s.world.height, 2.0 * r + m);
        const TRIES: u32 = 100_000;
        for (i, rs) in s.robots.iter().enumerate() {
            let mut ok = None;
            for _ in 0..TRIES {
                let x = r + m + rng.uniform() * (s.world.width - 2.0 * (r + m));
                let y = r + m + rng.uniform() * (s.world.height - 2.0 * (r + m));
                let h = rng.uniform() * 2.0 * core::f64::consts::PI;
                let p = Vec2::new(x, y);
                let clear_static = self.free_at(p, m);
                let clear_robots = near.all_around(p, |k| {
                    let q = &placed[k as usize];
                    (Vec2::new(q.x, q.y) - p).len_sq() >= gap
                });
                if clear_static && clear_robots {
                    ok = Some(Pose { x, y, heading: h });
                    break;
                }
            }
            match ok {
                Some(p) => {
                    near.add(Vec2::new(p.x, p.y), placed.len() as u32);
                    placed.push(p);
                }
                None => {
                    return Err(SimError::Placement {
                        index: i,
                        id: rs.id,
                        tries: TRIES,
                    });
                }
            }
        }
        Ok(placed)
    }

    /// Whether a robot's body centred at `p` is clear of every static shape (arena walls,
    /// walls, box edges, cylinders) by at least `clearance` cm, and its centre is neither inside
    /// a box or a cylinder nor outside the arena: the one test of a free spot, used by random
    /// placement, [`place`](Self::place) and the lab's training target. Other robots are not
    /// considered.
    pub fn free_at(&self, p: Vec2, clearance: f64) -> bool {
        let d = self.p.radius + clearance;
        let clear = |sh: &Shape| (sh.closest(p) - p).len_sq() >= d * d && !inside(sh, p);
        // `static_near`'s cell of `p` lists every shape whose box, widened by more than
        // `radius + ds_range`, holds `p`: every shape within `|d|` of `p` or holding it, for
        // `|d|` up to that (with a margin far above rounding). Any other clearance (or NaN)
        // tests every shape.
        if d.abs() <= self.p.radius + self.p.ds_range + 0.25 {
            let (cx, cy) = self.static_near.coords(p);
            !self.in_solid_near(p)
                && self
                    .static_near
                    .cell(cx, cy)
                    .iter()
                    .all(|&k| clear(&self.statics[k as usize]))
        } else {
            !in_solid(&self.scenario, p) && self.statics.iter().all(clear)
        }
    }

    /// [`in_solid`] from the obstacle groups listed in `p`'s cell of `obst_near` (those whose
    /// bounding circle comes within IR range of the cell, so every one that can hold `p`), with
    /// the same tests on the same numbers: a box's four edges are its corners from
    /// [`super::statics::box_corners`], counter-clockwise, and a cylinder is its circle.
    pub(crate) fn in_solid_near(&self, p: Vec2) -> bool {
        let s = &self.scenario;
        let (w, h) = (s.world.width, s.world.height);
        if !(p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h) {
            return true;
        }
        let (cx, cy) = self.obst_near.coords(p);
        self.obst_near.cell(cx, cy).iter().any(|&k| {
            let o = &self.obstacles[k as usize];
            let shapes = &self.statics[o.first as usize..o.end as usize];
            match shapes {
                // A box: inside is left of every edge.
                [_, _, _, _] => shapes.iter().all(|e| match *e {
                    Shape::Segment { a, b } => (b - a).cross(p - a) > 0.0,
                    Shape::Circle { .. } => false,
                }),
                // A cylinder (a wall, one segment, has no inside).
                [c] => inside(c, p),
                _ => false,
            }
        })
    }

    /// Put a robot at a pose (tests, the teaching UI's drag and drop, the lab's training
    /// target); its wheels stop. The jump is no transition that any action caused, so every
    /// chaser's segment in progress ends unrewarded (`ChaserBrain::interrupt`, and
    /// [`super::ExternalController::interrupt`]). A pose whose body would overlap a wall, a
    /// box or a cylinder, or whose centre is inside one or outside the arena, is refused
    /// ([`SimError::NotFree`]; see [`free_at`](Self::free_at)) and nothing moves.
    pub fn place(&mut self, i: usize, pose: Pose) -> Result<(), SimError> {
        self.robot(i)?;
        let finite = pose.x.is_finite() && pose.y.is_finite() && pose.heading.is_finite();
        if !(finite && self.free_at(Vec2::new(pose.x, pose.y), 0.0)) {
            return Err(SimError::NotFree {
                index: i,
                x: pose.x,
                y: pose.y,
            });
        }
        let r = self.robot_mut(i)?;
        r.pos = Vec2::new(pose.x, pose.y);
        r.dir = geom::unit(pose.heading);
        r.wheels = [Wheel::default(); 2];
        r.trail.push(0, r.pos);
        for r in &mut self.robots {
            r.controller.interrupt();
        }
        self.sense();
        Ok(())
    }
}

/// The robots placed so far, by grid cell: a list per cell, linked through `next`. Not a
/// [`crate::grid::Grid`]: that one is filled in bulk, and placement adds one robot at a time,
/// testing against those before it.
struct Placed {
    inv_cell: f64,
    nx: usize,
    ny: usize,
    head: Vec<u32>,
    next: Vec<u32>,
}

impl Placed {
    const NONE: u32 = u32::MAX;

    /// An empty grid over `0..width × 0..height` of cells at least `cell` wide (at most
    /// 2048 a side: a coarser grid only lists more robots per cell).
    fn new(width: f64, height: f64, cell: f64) -> Self {
        let side = |len: f64| ((len / cell).floor().clamp(1.0, 2048.0)) as usize;
        let (nx, ny) = (side(width), side(height));
        let inv_cell = (nx as f64 / width).min(ny as f64 / height);
        Self {
            inv_cell: if inv_cell.is_finite() { inv_cell } else { 0.0 },
            nx,
            ny,
            head: vec![Self::NONE; nx * ny],
            next: Vec::new(),
        }
    }

    fn coords(&self, p: Vec2) -> (usize, usize) {
        let c = |v: f64, n: usize| ((v * self.inv_cell).max(0.0) as usize).min(n - 1);
        (c(p.x, self.nx), c(p.y, self.ny))
    }

    fn add(&mut self, p: Vec2, k: u32) {
        let (cx, cy) = self.coords(p);
        let c = cy * self.nx + cx;
        self.next.push(self.head[c]);
        self.head[c] = k;
    }

    /// Whether `ok` holds for every robot in the 3×3 cells around `p`.
    fn all_around(&self, p: Vec2, mut ok: impl FnMut(u32) -> bool) -> bool {
        let (cx, cy) = self.coords(p);
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            for x in cx.saturating_sub(1)..=(cx + 1).min(self.nx - 1) {
                let mut k = self.head[y * self.nx + x];
                while k != Self::NONE {
                    if !ok(k) {
                        return false;
                    }
                    k = self.next[k as usize];
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{BoxSpec, CylinderSpec, Scenario};

    /// `free_at` as it was: every static shape, and the scenario's boxes and cylinders.
    fn free_everywhere(w: &World, p: Vec2, clearance: f64) -> bool {
        let d = w.p.radius + clearance;
        !in_solid(&w.scenario, p)
            && w.statics
                .iter()
                .all(|sh| (sh.closest(p) - p).len_sq() >= d * d && !inside(sh, p))
    }

    fn worlds() -> Vec<World> {
        let mut out = Vec::new();
        for (name, _) in crate::scenario::BUILTINS {
            out.push(World::new(&Scenario::builtin(name).expect(name)).expect(name));
        }
        // Wide, turned boxes and a large cylinder: much of the floor is inside something.
        let mut s = Scenario::builtin("multi-target").expect("builtin");
        s.world.boxes = vec![
            BoxSpec {
                center: [60.0, 60.0],
                size: [60.0, 40.0],
                angle_deg: 30.0,
            },
            BoxSpec {
                center: [150.0, 50.0],
                size: [8.0, 70.0],
                angle_deg: -65.0,
            },
        ];
        s.world.cylinder = vec![CylinderSpec {
            center: [140.0, 140.0],
            radius: 25.0,
        }];
        out.push(World::new(&s).expect("crowded"));
        out.push(World::new(&crate::bench::scaled(1024).expect("scaled")).expect("scaled"));
        out
    }

    /// The grid-based test of a free spot gives the full scan's answer: at random points of
    /// the floor and beyond it, points near every obstacle and wall, and every clearance kind
    /// (up to the listed reach, just past it, far past it).
    #[test]
    fn free_at_is_the_full_scan() {
        let mut rng = Noise::new(0x00F4_EE47);
        let mut tested = [0u32; 2];
        for w in worlds() {
            let (wd, ht) = (w.scenario.world.width, w.scenario.world.height);
            let ds = w.p.ds_range;
            let clearances = [
                0.0,
                2.0,
                5.0,
                ds,
                ds + 0.25,
                ds + 0.3,
                3.0 * ds,
                -1.0,
                -40.0,
            ];
            let centres: Vec<Vec2> = w
                .statics
                .iter()
                .map(|s| s.closest(Vec2::new(0.0, 0.0)))
                .collect();
            let near: Vec<Vec2> = w.obstacles.iter().map(|o| o.c).chain(centres).collect();
            for k in 0..20_000 {
                let p = if k % 2 == 0 {
                    Vec2::new(
                        -20.0 + rng.uniform() * (wd + 40.0),
                        -20.0 + rng.uniform() * (ht + 40.0),
                    )
                } else {
                    let c = near[(rng.next_u64() % near.len() as u64) as usize];
                    c + Vec2::new(rng.uniform() - 0.5, rng.uniform() - 0.5) * 60.0
                };
                let c = clearances[k % clearances.len()];
                let free = w.free_at(p, c);
                assert_eq!(
                    free,
                    free_everywhere(&w, p, c),
                    "{} at {p:?}, clearance {c}",
                    w.scenario.name
                );
                tested[usize::from(free)] += 1;
            }
        }
        // Both answers came up often.
        assert!(tested.iter().all(|&n| n > 10_000), "{tested:?}");
    }

    /// Random placement with the grid of placed robots gives the poses of testing every
    /// placed robot, trial after trial.
    #[test]
    fn placement_is_that_of_the_full_scan() {
        for w in worlds() {
            let s = &w.scenario;
            if !s.placement.random {
                continue;
            }
            for trial in 0..5 {
                let got = w.placement(trial).expect("placement");
                // As it was: every placed robot tested, the same draws.
                let (r, m) = (w.p.radius, w.p.margin);
                let mut rng = Noise::new(seed_for(s.seed, Stream::Placement, at(trial, 0)));
                let mut placed: Vec<Pose> = Vec::new();
                for _ in &s.robots {
                    loop {
                        let x = r + m + rng.uniform() * (s.world.width - 2.0 * (r + m));
                        let y = r + m + rng.uniform() * (s.world.height - 2.0 * (r + m));
                        let h = rng.uniform() * 2.0 * core::f64::consts::PI;
                        let p = Vec2::new(x, y);
                        let clear = placed.iter().all(|q| {
                            (Vec2::new(q.x, q.y) - p).len_sq() >= (2.0 * r + m) * (2.0 * r + m)
                        });
                        if free_everywhere(&w, p, m) && clear {
                            placed.push(Pose { x, y, heading: h });
                            break;
                        }
                    }
                }
                assert_eq!(got, placed, "{} trial {trial}", s.name);
            }
        }
    }
}
