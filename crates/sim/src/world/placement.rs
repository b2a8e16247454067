//! Where robots start (the scenario's poses, or random free spots per trial), and putting a
//! robot somewhere by hand.

use crate::geom::{self, Vec2};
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
        const TRIES: u32 = 100_000;
        for (i, rs) in s.robots.iter().enumerate() {
            let mut ok = None;
            for _ in 0..TRIES {
                let x = r + m + rng.uniform() * (s.world.width - 2.0 * (r + m));
                let y = r + m + rng.uniform() * (s.world.height - 2.0 * (r + m));
                let h = rng.uniform() * 2.0 * core::f64::consts::PI;
                let p = Vec2::new(x, y);
                let clear_static = self.free_at(p, m);
                let clear_robots = placed
                    .iter()
                    .all(|q| (Vec2::new(q.x, q.y) - p).len_sq() >= (2.0 * r + m) * (2.0 * r + m));
                if clear_static && clear_robots {
                    ok = Some(Pose { x, y, heading: h });
                    break;
                }
            }
            match ok {
                Some(p) => placed.push(p),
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
        !in_solid(&self.scenario, p)
            && self
                .statics
                .iter()
                .all(|sh| (sh.closest(p) - p).len_sq() >= d * d && !inside(sh, p))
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
