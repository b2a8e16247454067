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
/// `a` and radius `e.x`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayShape {
    seg: bool,
    a: Vec2,
    e: Vec2,
}

/// Every distance ray of a robot in its own frame, one to a lane: ray `k` of sensor `s` in lane
/// `s · rays + k` (the first `4 · rays` lanes used): starting points on the rim and directions.
#[derive(Clone, Debug)]
pub(crate) struct RayLanes {
    ox: [f64; 64],
    oy: [f64; 64],
    dx: [f64; 64],
    dy: [f64; 64],
    /// A box that holds every ray over its whole range, widened by [`CULL_SLACK`]: a shape
    /// wholly outside it cannot be hit.
    lo: Vec2,
    hi: Vec2,
}

/// Slack of the ray box, cm: far above the rounding of a turn into the robot's frame, far
/// below anything a ray could resolve.
const CULL_SLACK: f64 = 1e-9;

impl RayLanes {
    /// The lanes of `frames` (each sensor's directions and starting points, the first `rays`
    /// of them used).
    /// The lanes of `frames` (each sensor's directions and starting points, the first `rays`
    /// of them used), for rays of length `range`.
    pub(crate) fn new(frames: &[([Vec2; 16], [Vec2; 16]); 4], rays: usize, range: f64) -> Self {
        let mut l = Self {
            ox: [0.0; 64],
            oy: [0.0; 64],
            dx: [1.0; 64],
            dy: [0.0; 64],
            lo: Vec2::new(f64::INFINITY, f64::INFINITY),
            hi: Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        let rays = rays.min(16);
        for (s, (d, o)) in frames.iter().enumerate() {
            for k in 0..rays {
                let j = s * rays + k;
                (l.ox[j], l.oy[j], l.dx[j], l.dy[j]) = (o[k].x, o[k].y, d[k].x, d[k].y);
                // A ray is a segment: its ends bound it.
                for q in [o[k], o[k] + d[k] * range] {
                    l.lo = Vec2::new(l.lo.x.min(q.x), l.lo.y.min(q.y));
                    l.hi = Vec2::new(l.hi.x.max(q.x), l.hi.y.max(q.y));
                }
            }
        }
        let m = Vec2::new(CULL_SLACK, CULL_SLACK);
        (l.lo, l.hi) = (l.lo - m, l.hi + m);
        l
    }

    /// Whether a ray may hit `g`: its box meets the rays' box.
    #[inline(always)]
    fn may_reach(&self, g: &RayShape) -> bool {
        let (lo, hi) = if g.seg {
            let b = g.a + g.e;
            (
                Vec2::new(g.a.x.min(b.x), g.a.y.min(b.y)),
                Vec2::new(g.a.x.max(b.x), g.a.y.max(b.y)),
            )
        } else {
            let r = Vec2::new(g.e.x, g.e.x);
            (g.a - r, g.a + r)
        };
        !((hi.x < self.lo.x) | (lo.x > self.hi.x) | (hi.y < self.lo.y) | (lo.y > self.hi.y))
    }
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
        let rl = &p.ray_lanes;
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
                let g = match *s {
                    Shape::Segment { a, b } => RayShape {
                        seg: true,
                        a: to_robot(a - pos, dir),
                        e: to_robot(b - a, dir),
                    },
                    Shape::Circle { c, r } => RayShape {
                        seg: false,
                        a: to_robot(c - pos, dir),
                        e: Vec2::new(r, 0.0),
                    },
                };
                if rl.may_reach(&g) {
                    sc.shapes.push(g);
                }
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
            let g = RayShape {
                seg: false,
                a: to_robot(v, dir),
                e: Vec2::new(radius, 0.0),
            };
            if rl.may_reach(&g) {
                sc.shapes.push(g);
            }
        }
        let mut sum = [0.0f64; 4];
        if !sc.shapes.is_empty() {
            // Every ray against every shape, a vector of rays at a time.
            cast_any(p, &sc.shapes, &mut sum);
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
}

/// [`cast`] with the lane count for the scenario's rays per sensor; the usual counts get
/// their own unrolled copy.
#[inline(always)]
fn cast_any(p: &Params, shapes: &[RayShape], sum: &mut [f64; 4]) {
    let n = p.rays.len().min(16);
    match n {
        1 => cast::<4>(p, n, shapes, sum),
        2 => cast::<8>(p, n, shapes, sum),
        3 => cast::<12>(p, n, shapes, sum),
        4 => cast::<16>(p, n, shapes, sum),
        5 => cast::<20>(p, n, shapes, sum),
        _ => cast::<64>(p, n, shapes, sum),
    }
}

/// Cast every ray (`n` per sensor, in the first `4n ≤ L` lanes) at every shape and add up
/// each sensor's responses. Each ray meets the shapes in their order and keeps the last
/// hit it accepts (nearer than any before): lane by lane the operations of
/// [`geom::ray_segment_e`] and [`geom::ray_circle`], written without a branch so that the
/// compiler makes vector code of them (the same bits).
#[inline(always)]
fn cast<const L: usize>(p: &Params, n: usize, shapes: &[RayShape], sum: &mut [f64; 4]) {
    let rl = &p.ray_lanes;
    let ox: &[f64; L] = rl.ox[..L].try_into().expect("L ≤ 64");
    let oy: &[f64; L] = rl.oy[..L].try_into().expect("L ≤ 64");
    let dx: &[f64; L] = rl.dx[..L].try_into().expect("L ≤ 64");
    let dy: &[f64; L] = rl.dy[..L].try_into().expect("L ≤ 64");
    let mut t = [f64::INFINITY; L];
    let mut tmax = [p.ds_range; L];
    for g in shapes {
        let (a, e) = (g.a, g.e);
        if g.seg {
            for k in 0..L {
                // d × e; t = tn/den and u = un/den, compared before dividing.
                let den = dx[k] * e.y - dy[k] * e.x;
                let (aox, aoy) = (a.x - ox[k], a.y - oy[k]);
                let (tn, un) = (aox * e.y - aoy * e.x, aox * dy[k] - aoy * dx[k]);
                let flip = den < 0.0;
                let tn = if flip { -tn } else { tn };
                let un = if flip { -un } else { un };
                let dp = if flip { -den } else { den };
                let miss = (den == 0.0) | (tn < 0.0) | (un < 0.0) | (un > dp) | (tn > tmax[k] * dp);
                let h = tn / dp;
                t[k] = if miss { t[k] } else { h };
                tmax[k] = if miss { tmax[k] } else { h };
            }
        } else {
            let r = e.x;
            for k in 0..L {
                let (ocx, ocy) = (ox[k] - a.x, oy[k] - a.y);
                let cq = (ocx * ocx + ocy * ocy) - r * r;
                let b = ocx * dx[k] + ocy * dy[k];
                let disc = b * b - cq;
                let far = -b - disc.sqrt();
                // Inside: a hit at 0, whatever came before.
                let inside = cq <= 0.0;
                let hit = inside | ((b < 0.0) & (disc >= 0.0) & (far <= tmax[k]));
                let h = if inside { 0.0 } else { far.max(0.0) };
                t[k] = if hit { h } else { t[k] };
                tmax[k] = if hit { h } else { tmax[k] };
            }
        }
    }
    for (s, sum) in sum.iter_mut().enumerate() {
        for &t in &t[s * n..(s + 1) * n] {
            if t.is_finite() {
                *sum += distance_response(t, p.ds_c, p.ds_max);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;
    use crate::world::params::params;

    /// Each sensor's summed response ray by ray, with `geom`'s scalar ray tests, against every
    /// shape (no box cull).
    fn reference(p: &Params, shapes: &[RayShape]) -> [f64; 4] {
        let n = p.rays.len().min(16);
        core::array::from_fn(|s| {
            let (d, o) = &p.ray_frames[s];
            let mut sum = 0.0;
            for k in 0..n {
                let mut t = None;
                for g in shapes {
                    let tmax = t.unwrap_or(p.ds_range);
                    let hit = if g.seg {
                        geom::ray_segment_e(o[k], d[k], g.a, g.e, tmax)
                    } else {
                        geom::ray_circle(o[k], d[k], g.a, g.e.x, tmax)
                    };
                    t = hit.or(t);
                }
                if let Some(t) = t {
                    sum += distance_response(t, p.ds_c, p.ds_max);
                }
            }
            sum
        })
    }

    /// The lanes and the box cull give, bit for bit, the sums of casting each ray at every
    /// shape with the scalar tests: for 1 to 6 rays per sensor, shapes anywhere around the
    /// robot (in front, behind, across it, around its rays' origins), each copy of the code.
    #[test]
    fn lanes_cast_as_the_scalar_ray_tests() {
        let mut u = {
            let mut noise = crate::rng::Noise::new(11);
            move || noise.uniform()
        };
        let mut culled = 0;
        let mut hits = 0;
        for rays in 1..=6 {
            let mut s = Scenario::builtin("multi-target").expect("scenario");
            s.sensors.rays = rays;
            let p = params(&s);
            for _ in 0..3000 {
                let shapes: Vec<RayShape> = (0..(u() * 6.0) as usize)
                    .map(|_| {
                        let a = Vec2::new((u() - 0.5) * 50.0, (u() - 0.5) * 50.0);
                        if u() < 0.5 {
                            let e = Vec2::new((u() - 0.5) * 60.0, (u() - 0.5) * 60.0);
                            RayShape { seg: true, a, e }
                        } else {
                            let r = 0.5 + u() * 10.0;
                            RayShape {
                                seg: false,
                                a,
                                e: Vec2::new(r, 0.0),
                            }
                        }
                    })
                    .collect();
                let kept: Vec<RayShape> = shapes
                    .iter()
                    .copied()
                    .filter(|g| p.ray_lanes.may_reach(g))
                    .collect();
                culled += shapes.len() - kept.len();
                let want = reference(&p, &shapes);
                hits += want.iter().filter(|&&v| v > 0.0).count();
                for v3 in [false, true] {
                    crate::lanes::force(v3);
                    let mut got = [0.0; 4];
                    two(&p, &kept, &mut got);
                    assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{shapes:?}");
                }
            }
        }
        assert!(culled > 1000 && hits > 1000, "culled {culled}, hits {hits}");
    }

    crate::lanes::two_copies! {
        fn two(p: &Params, shapes: &[RayShape], sum: &mut [f64; 4]) {
            cast_any(p, shapes, sum)
        }
    }
}
