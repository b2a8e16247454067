//! Distance sensors: rays cast from the rim, a response curve, noise and 8-bit readings.
//!
//! # Distance sensors
//! Four sensors (front-left, front-right, left, right — the bit order of
//! `teachbots_brain::AvoidState`), each `rays` rays spread evenly over `aperture_deg` around
//! its direction, cast from the body surface. A ray that hits something at `x` cm from the
//! surface (within `range`) responds
//!
//! ```text
//! r(x) = max_adc · (c / (x + c))²      (c = distance_sensors.scale; 0 beyond range)
//! ```
//!
//! The sensor reads the mean response of its rays plus Gaussian noise (`noise` counts),
//! rounded and clamped to `0..=255`: higher = nearer, as the IR proximity ADC.
//!
//! Rays are cast in the robot's own frame (x ahead, y to the left): the few shapes within ray
//! reach are turned into it once per step, so the rays themselves are fixed directions from
//! fixed points on the rim (the same geometry as casting them in the world; only the last bits
//! of a hit distance can differ, far below the 8-bit reading).

use crate::geom::{self, Shape, Vec2};
use crate::rng::Noise;
use crate::world::params::Params;
use crate::world::statics::inside;

use super::{Found, Scratch, SenseCtx, to_robot};

/// A shape a robot's distance rays may reach (a static or another robot), in the robot's frame
/// (x ahead, y to the left, origin at its centre): a segment `a → a + e`, or a circle of centre
/// `a` and radius `e.x`; and the sensors whose sector it may be in ([`sectors`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayShape {
    seg: bool,
    /// Bit `s`: the shape may be in sensor `s`'s sector.
    sensors: u8,
    a: Vec2,
    e: Vec2,
}

/// Slack of the sector culls, cm: far above the rounding of a turn into the robot's frame, far
/// below anything a ray could resolve.
const CULL_SLACK: f64 = 1e-9;

/// Which sensors' sectors a shape may be in: a segment with ends `a`, `b` (`r` = None) or a
/// circle of centre `a` and radius `r`, both in the robot's frame (x ahead, y to the left).
/// Every ray is radial (from the centre, starting on the rim), so a sensor's rays sweep the
/// sector between its first and last ray: a shape wholly outside one of the sector's bounding
/// half-planes (by more than [`CULL_SLACK`]) cannot be hit by any of them.
fn sectors(p: &Params, a: Vec2, b: Vec2, r: Option<f64>) -> u8 {
    let mut mask = 0;
    match r {
        None => {
            let m = -CULL_SLACK;
            // A segment wholly on one side (or behind) misses every sector held by the other.
            let away = u8::from(a.x < m && b.x < m)
                | u8::from(a.y < m && b.y < m) << 1
                | u8::from(a.y > CULL_SLACK && b.y > CULL_SLACK) << 2;
            for (s, &(lo, hi, mid, holds)) in p.sectors.iter().enumerate() {
                let out = holds & away != 0
                    || (lo.cross(a) < m && lo.cross(b) < m)
                    || (a.cross(hi) < m && b.cross(hi) < m)
                    || (mid.dot(a) < m && mid.dot(b) < m);
                mask |= u8::from(!out) << s;
            }
        }
        Some(r) => {
            let m = -r - CULL_SLACK;
            for (s, &(lo, hi, mid, _)) in p.sectors.iter().enumerate() {
                let out = lo.cross(a) < m || a.cross(hi) < m || mid.dot(a) < m;
                mask |= u8::from(!out) << s;
            }
        }
    }
    mask
}

impl SenseCtx<'_> {
    #[cfg_attr(feature = "profile-stages", inline(never))]
    #[cfg_attr(not(feature = "profile-stages"), inline(always))]
    pub(super) fn distance_readings(
        &self,
        i: usize,
        pos: Vec2,
        dir: Vec2,
        noise: &mut Noise,
        sc: &mut Scratch,
        f: &mut Found,
    ) -> [u8; 4] {
        let p = self.p;
        let (radius, reach) = (p.radius, p.radius + p.ds_range);
        let (sx, sy) = self.static_near.coords(pos);
        // Keep only the shapes a ray can reach (a wall's box spans many cells).
        let touch = (radius + 1.0) * (radius + 1.0);
        f.statics.clear();
        sc.shapes.clear();
        for &k in self.static_near.cell(sx, sy) {
            // Outside the shape's box widened by ray reach (and then some): out of reach.
            let (lo, hi) = self.reach_boxes[k as usize];
            if (pos.x < lo.x) | (pos.x > hi.x) | (pos.y < lo.y) | (pos.y > hi.y) {
                continue;
            }
            let s = &self.statics[k as usize];
            let d2 = (s.closest(pos) - pos).len_sq();
            let inside = inside(s, pos);
            if d2 < touch || inside {
                // A collision candidate for the next control step.
                f.statics.push(k);
            }
            if d2 < reach * reach || inside {
                // Statics list segments before circles, so rays test them in the same order.
                // In the robot's frame.
                sc.shapes.push(match *s {
                    Shape::Segment { a, b } => {
                        let (a, e) = (to_robot(a - pos, dir), to_robot(b - a, dir));
                        // For the sector culls: the part a ray can reach at all.
                        let (ra, rb) = clip_to_disk(a, a + e, reach + 1e-6);
                        RayShape {
                            seg: true,
                            sensors: sectors(p, ra, rb, None),
                            a,
                            e,
                        }
                    }
                    Shape::Circle { c, r } => {
                        let rc = to_robot(c - pos, dir);
                        RayShape {
                            seg: false,
                            sensors: sectors(p, rc, rc, Some(r)),
                            a: rc,
                            e: Vec2::new(r, 0.0),
                        }
                    }
                });
            }
        }
        let pair_reach = (2.0 * radius + 2.0) * (2.0 * radius + 2.0);
        f.pairs.clear();
        for &(j, _, l2) in &sc.ray_robots {
            if j as usize > i && l2 < pair_reach {
                f.pairs.push(j);
            }
        }
        if f.pairs.len() > 1 {
            f.pairs.sort_unstable();
        }
        // Robots a ray can reach, after the statics: the order in which rays test them.
        for &(_, v, _) in &sc.ray_robots {
            let rv = to_robot(v, dir);
            sc.shapes.push(RayShape {
                seg: false,
                sensors: sectors(p, rv, rv, Some(radius)),
                a: rv,
                e: Vec2::new(radius, 0.0),
            });
        }
        let mut sum = [0.0f64; 4];
        let seen = sc.shapes.iter().fold(0u8, |m, g| m | g.sensors);
        if seen != 0 {
            // The usual ray counts get their own unrolled copy.
            match p.rays.len() {
                1 => self.cast::<1>(seen, &sc.shapes, &mut sum),
                2 => self.cast::<2>(seen, &sc.shapes, &mut sum),
                3 => self.cast::<3>(seen, &sc.shapes, &mut sum),
                4 => self.cast::<4>(seen, &sc.shapes, &mut sum),
                5 => self.cast::<5>(seen, &sc.shapes, &mut sum),
                _ => self.cast::<16>(seen, &sc.shapes, &mut sum),
            }
        }
        let inv_n = 1.0 / p.rays.len() as f64;
        let mut out = [0u8; 4];
        for (o, v) in out.iter_mut().zip(sum) {
            let n = if p.ds_noise > 0.0 {
                p.ds_noise * noise.normal()
            } else {
                0.0
            };
            // Round half up; `as` saturates to 0..=255 (and NaN to 0).
            *o = (v * inv_n + n + 0.5) as u8;
        }
        out
    }

    /// Cast the rays (at most `N`) of every sensor in `seen` (a bit per sensor) at the shapes
    /// in its sector and add up their responses. Shape by shape, each shape against every ray
    /// of the sensor: each ray still meets the shapes in their order, keeping the last hit it
    /// accepts (nearer than any before), so the sums are those of casting ray by ray.
    #[inline(always)]
    fn cast<const N: usize>(&self, seen: u8, shapes: &[RayShape], sum: &mut [f64; 4]) {
        let p = self.p;
        let nr = p.rays.len().min(N);
        for (s, sum) in sum.iter_mut().enumerate() {
            let bit = 1u8 << s;
            if seen & bit == 0 {
                continue;
            }
            // In the robot's frame: fixed directions, from fixed points on the rim.
            let (d, o) = &p.ray_frames[s];
            let mut t = [f64::INFINITY; N];
            let mut tmax = [p.ds_range; N];
            for g in shapes {
                if g.sensors & bit == 0 {
                    continue;
                }
                for k in 0..nr {
                    let hit = if g.seg {
                        geom::ray_segment_e(o[k], d[k], g.a, g.e, tmax[k])
                    } else {
                        geom::ray_circle(o[k], d[k], g.a, g.e.x, tmax[k])
                    };
                    if let Some(h) = hit {
                        t[k] = h;
                        tmax[k] = h;
                    }
                }
            }
            for &t in &t[..nr] {
                if t.is_finite() {
                    *sum += distance_response(t, p.ds_c, p.ds_max);
                }
            }
        }
    }
}

/// The response of one distance ray that hits at `x` cm from the body surface:
/// `max_adc · (c / (x + c))²`.
pub fn distance_response(x: f64, c: f64, max_adc: f64) -> f64 {
    let q = c / (x.max(0.0) + c);
    max_adc * q * q
}

/// The part of the segment `a → b` inside the circle of radius `r` around the origin, or the
/// whole segment if rounding leaves that in doubt (a cull must never drop a reachable part).
fn clip_to_disk(a: Vec2, b: Vec2, r: f64) -> (Vec2, Vec2) {
    let e = b - a;
    let ee = e.len_sq();
    let half_b = a.dot(e);
    let c = a.len_sq() - r * r;
    let disc = half_b * half_b - ee * c;
    if !(ee > 0.0 && disc > 0.0) {
        return (a, b);
    }
    let sq = disc.sqrt();
    let t0 = ((-half_b - sq) / ee).max(0.0);
    let t1 = ((-half_b + sq) / ee).min(1.0);
    // (`max`/`min` turned a NaN into a bound.)
    if t0 > t1 {
        return (a, b);
    }
    (a + e * t0, a + e * t1)
}

/// What one distance sensor's rays see, split by what they hit: the summed responses (the
/// reading before noise, rounding and the mean over rays) of the rays whose nearest hit is a
/// static shape (a wall, a box edge, a cylinder) and of those whose nearest hit is another
/// robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sighting {
    /// Summed response of the rays that hit a static shape first.
    pub statics: f64,
    /// Summed response of the rays that hit another robot first.
    pub robots: f64,
}

impl crate::World {
    /// What each of robot `i`'s four distance sensors sees now, by what its rays hit first
    /// (sensor order as `teachbots_brain::AvoidState`'s bits: front-left, front-right, left,
    /// right): the sensors' own rays, from the same points of the rim in the same directions,
    /// against every shape and robot (no culling: for measures, not for the step).
    pub fn sightings(&self, i: usize) -> Result<[Sighting; 4], crate::SimError> {
        let me = self.robot(i)?;
        let p = &*self.p;
        let (pos, dir) = (me.pos, me.dir);
        let nr = p.rays.len().min(16);
        let mut out = [Sighting::default(); 4];
        for (s, sight) in out.iter_mut().enumerate() {
            let (d, o) = &p.ray_frames[s];
            for k in 0..nr {
                let (mut t, mut robot) = (p.ds_range, None);
                for sh in self.statics.iter() {
                    let hit = match *sh {
                        Shape::Segment { a, b } => geom::ray_segment(
                            o[k],
                            d[k],
                            to_robot(a - pos, dir),
                            to_robot(b - pos, dir),
                            t,
                        ),
                        Shape::Circle { c, r } => {
                            geom::ray_circle(o[k], d[k], to_robot(c - pos, dir), r, t)
                        }
                    };
                    if let Some(h) = hit {
                        (t, robot) = (h, Some(false));
                    }
                }
                for (j, other) in self.robots.iter().enumerate() {
                    if j == i {
                        continue;
                    }
                    let c = to_robot(other.pos - pos, dir);
                    if let Some(h) = geom::ray_circle(o[k], d[k], c, p.radius, t) {
                        (t, robot) = (h, Some(true));
                    }
                }
                let r = distance_response(t, p.ds_c, p.ds_max);
                match robot {
                    Some(true) => sight.robots += r,
                    Some(false) => sight.statics += r,
                    None => {}
                }
            }
        }
        Ok(out)
    }
}
