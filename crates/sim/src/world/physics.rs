//! The act and physics phases: wheel targets from the commands, then sub-steps of wheel
//! dynamics, kinematics and collisions.
//!
//! # Drive dynamics (why robots shake)
//! Each wheel's ground speed `v` follows its command `u` (percent × `max_speed`) through an
//! underdamped second-order response, the lumped model of a torque-limited motor driving a
//! compliant drivetrain and a body that pitches on its wheels:
//!
//! ```text
//! a' = ω²·(u − v) − 2ζω·a,   a = clamp(a, ±max_accel),   v' = a
//! ```
//!
//! with `ω = 2π·natural_hz` and `ζ = damping` (semi-implicit Euler per sub-step). The clamp is
//! the motor's torque limit; `ζ < 1` makes a sudden stop overshoot: the robot rolls back and
//! forth for a moment, the paper's "shaking", which flips a single-threshold follow state.
//! Each control step every wheel also gets a multiplicative slip `1 + speed_noise·n`.
//! Kinematics: `v = (v_l+v_r)/2`, `ω_z = (v_r−v_l)/wheel_base`; the heading is kept as a
//! unit vector and turned with [`geom::turn_small`], so the hot loop has no trigonometry.
//!
//! # Collisions (no tunnelling)
//! After every sub-step, robot pairs are pushed apart (half each), then every robot is pushed
//! out of walls and obstacles. Walls have zero thickness but a sub-step moves a robot by less
//! than a quarter of its radius (checked when a scenario is read), so its centre never crosses
//! a wall. Candidate pairs and shapes are culled once per control step with a uniform grid.
//! A robot's contact counter counts the steps at which it starts touching something.
//!
//! # Bodies in lanes
//! The sub-steps run on copies of the robots' bodies, four robots to a block (`Bodies4`): the
//! act phase copies each robot's pose, wheels, slips and wheel targets in, the sense phase's
//! first pass copies pose and wheels back. A block's lanes do the scalar model's operations in
//! the scalar model's order, so the compiler's vector code (and its AVX2 copy,
//! [`crate::lanes`]) gives the scalar model's bits (`tests` compares them).

use rayon::prelude::*;

use crate::geom::{self, Vec2};
use crate::rng::Noise;

use super::robot::Wheel;
use super::{Robot, World};

impl World {
    // ---- act --------------------------------------------------------------------------

    #[cfg_attr(feature = "profile-stages", inline(never))]
    pub(super) fn act(&mut self) {
        let n = self.robots.len();
        self.bodies.resize(n.div_ceil(4), Bodies4::default());
        if self.physics_parallel_now() {
            return self.act_on_pool();
        }
        let sigma = self.p.speed_noise;
        for ((rs, ns), b) in self
            .robots
            .chunks_mut(4)
            .zip(self.noise.chunks_mut(4))
            .zip(&mut self.bodies)
        {
            act_block(rs, ns, b, sigma);
        }
    }

    /// Whether the act phase and the sub-steps run on the pool now
    /// ([`PHYSICS_PARALLEL_MIN_ROBOTS`](super::PHYSICS_PARALLEL_MIN_ROBOTS)).
    fn physics_parallel_now(&self) -> bool {
        self.robots.len() >= super::PHYSICS_PARALLEL_MIN_ROBOTS && self.parallel_now()
    }

    /// [`act`](Self::act) on rayon's pool: each robot on its own state and noise stream, so
    /// the pool changes no bit.
    #[inline(never)]
    fn act_on_pool(&mut self) {
        let sigma = self.p.speed_noise;
        let cs = self.chunk_len();
        self.robots
            .par_chunks_mut(cs)
            .zip(self.noise.par_chunks_mut(cs))
            .zip(self.bodies.par_chunks_mut(cs / 4))
            .for_each(|((rs, ns), bs)| {
                for ((rs, ns), b) in rs.chunks_mut(4).zip(ns.chunks_mut(4)).zip(bs) {
                    act_block(rs, ns, b, sigma);
                }
            });
    }

    /// Robots per chunk of the per-robot work on the pool (a few chunks per thread; whole
    /// blocks of [`Bodies4`]).
    fn chunk_len(&self) -> usize {
        self.robots
            .len()
            .div_ceil(rayon::current_num_threads() * 4)
            .max(1)
            .next_multiple_of(4)
    }

    // ---- physics ----------------------------------------------------------------------

    #[cfg_attr(feature = "profile-stages", inline(never))]
    pub(super) fn physics_substep(&mut self) {
        // The parameters in locals: read once, not through the shared `Params` at every wheel.
        let p = &*self.p;
        let (dt, wn2, two_zeta_wn, max_accel) = (p.dt, p.wn2, p.two_zeta_wn, p.max_accel);
        let (wheel_base, rad) = (p.wheel_base, p.radius);
        let d = Drive {
            dt,
            wn2,
            two_zeta_wn,
            max_accel,
            wheel_base,
        };
        if self.physics_parallel_now() {
            // Each robot on its own state: the pool changes no bit. The collisions below stay
            // serial (a push moves two robots, in pair order).
            let cs = self.chunk_len() / 4;
            self.bodies
                .par_chunks_mut(cs)
                .for_each(|bs| drive_all(bs, d));
        } else {
            drive_all(&mut self.bodies, d);
        }
        let bodies = &mut self.bodies;
        for &(i, j) in &self.near_pairs {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (pos_of(bodies, i), pos_of(bodies, j));
            if let Some(push) = geom::push_apart(a, b, 2.0 * rad) {
                let half = push * 0.5;
                set_pos(bodies, i, a + half);
                set_pos(bodies, j, b - half);
                self.robots[i].touched = true;
                self.robots[j].touched = true;
            }
        }
        for &(i, s) in &self.near_static {
            let i = i as usize;
            let at = pos_of(bodies, i);
            if let Some(push) = self.statics[s as usize].push_out(at, rad) {
                set_pos(bodies, i, at + push);
                self.robots[i].touched = true;
            }
        }
    }
}

/// The parameters of a robot's wheels and kinematics in one sub-step.
#[derive(Clone, Copy)]
struct Drive {
    dt: f64,
    wn2: f64,
    two_zeta_wn: f64,
    max_accel: f64,
    wheel_base: f64,
}

/// Four robots' bodies, one robot to a lane (robot `4b + k` in lane `k` of block `b`): what
/// the physics sub-steps read and write, copied from the robots in the act phase and back in
/// the sense phase's first pass.
///
/// Why lanes: a sub-step does the same arithmetic for every robot, so the compiler turns the
/// four lanes into vector instructions, each lane the same operations in the same order as
/// one robot's scalar code (the same bits). A last block's spare lanes hold a robot at rest
/// facing +x, and nothing reads them.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct Bodies4 {
    px: [f64; 4],
    py: [f64; 4],
    dx: [f64; 4],
    dy: [f64; 4],
    /// Each wheel's ground speed and acceleration: lane `4w + k` is wheel `w` (0 left, 1
    /// right) of the block's robot `k`.
    v: [f64; 8],
    a: [f64; 8],
    /// Each wheel's slip and target speed of this control step (lanes as `v`).
    slip: [f64; 8],
    target: [f64; 8],
}

impl Default for Bodies4 {
    fn default() -> Self {
        Self {
            px: [0.0; 4],
            py: [0.0; 4],
            dx: [1.0; 4],
            dy: [0.0; 4],
            v: [0.0; 8],
            a: [0.0; 8],
            slip: [1.0; 8],
            target: [0.0; 8],
        }
    }
}

/// Robot `i`'s position in the blocks.
#[inline(always)]
fn pos_of(bs: &[Bodies4], i: usize) -> Vec2 {
    let b = &bs[i / 4];
    Vec2::new(b.px[i % 4], b.py[i % 4])
}

#[inline(always)]
fn set_pos(bs: &mut [Bodies4], i: usize, p: Vec2) {
    let b = &mut bs[i / 4];
    b.px[i % 4] = p.x;
    b.py[i % 4] = p.y;
}

/// Robot `i`'s body after the sub-steps, back into the robot: position, heading, wheels.
#[inline(always)]
pub(crate) fn body_back(bs: &[Bodies4], i: usize, r: &mut Robot) {
    let (b, k) = (&bs[i / 4], i % 4);
    r.pos = Vec2::new(b.px[k], b.py[k]);
    r.dir = Vec2::new(b.dx[k], b.dy[k]);
    for w in 0..2 {
        r.wheels[w] = Wheel {
            v: b.v[4 * w + k],
            a: b.a[4 * w + k],
        };
    }
}

crate::lanes::two_copies! {
    /// Every block's [`drive`] (in 2-lane vector instructions on every x86-64, 4-lane ones on
    /// x86-64-v3 processors: [`crate::lanes`]).
    fn drive_all(bs: &mut [Bodies4], d: Drive) {
        for b in bs {
            drive(b, d);
        }
    }
}

/// Four robots' wheel dynamics and kinematics for one sub-step (lane by lane the scalar
/// model of the module docs; [`geom::turn_small`] written out per lane).
#[inline(always)]
fn drive(b: &mut Bodies4, d: Drive) {
    let Drive {
        dt,
        wn2,
        two_zeta_wn,
        max_accel,
        wheel_base,
    } = d;
    let (lo, hi) = (-max_accel, max_accel);
    // Lane `4w + k`: wheel `w` (0 left, 1 right) of robot `k`.
    let mut ground = [0.0; 8];
    for (j, g) in ground.iter_mut().enumerate() {
        let u = b.target[j];
        let (v, a) = (b.v[j], b.a[j]);
        let jerk = wn2 * (u - v) - two_zeta_wn * a;
        // `f64::clamp`'s two comparisons (without its check of the bounds, which are a
        // checked scenario's: no branch in the lanes).
        let a = a + jerk * dt;
        let a = if a < lo { lo } else { a };
        let a = if a > hi { hi } else { a };
        let v = v + a * dt;
        // A wheel at rest decays towards 0 forever; flush it before the values turn
        // subnormal (which is slow on every CPU, and nothing physical). `&`: no branch.
        let rest = (u == 0.0) & (v.abs() < 1e-9) & (a.abs() < 1e-9);
        let v = if rest { 0.0 } else { v };
        b.v[j] = v;
        b.a[j] = if rest { 0.0 } else { a };
        *g = v * b.slip[j];
    }
    for k in 0..4 {
        let lin = (ground[k] + ground[4 + k]) * 0.5;
        let omega = (ground[4 + k] - ground[k]) / wheel_base;
        let (ox, oy) = (b.dx[k], b.dy[k]);
        // geom::turn_small(old, omega · dt), the same operations.
        let delta = omega * dt;
        let d2 = delta * delta;
        let c = 1.0 - d2 * 0.5 + d2 * d2 / 24.0;
        let s = delta * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);
        let (nx, ny) = (ox * c - oy * s, ox * s + oy * c);
        let inv = 1.0 / (nx * nx + ny * ny).sqrt();
        let (dx, dy) = (nx * inv, ny * inv);
        b.dx[k] = dx;
        b.dy[k] = dy;
        let h = 0.5 * lin * dt;
        b.px[k] += (ox + dx) * h;
        b.py[k] += (oy + dy) * h;
    }
}

/// Up to four robots' act phase (a block of [`Bodies4`]): each robot's wheel targets from its
/// command (or the hand's), new slips, and its body into the block.
#[inline(always)]
fn act_block(rs: &mut [Robot], ns: &mut [Noise], b: &mut Bodies4, sigma: f64) {
    for (k, (r, noise)) in rs.iter_mut().zip(ns).enumerate() {
        if let Some(m) = r.manual {
            r.command = m;
        }
        let slip = if sigma > 0.0 {
            [1.0 + sigma * noise.normal(), 1.0 + sigma * noise.normal()]
        } else {
            [1.0; 2]
        };
        let cmd = [r.command.left, r.command.right];
        let target = cmd.map(|c| f64::from(c.clamp(-100, 100)) * 0.01 * r.max_speed);
        r.touched = false;
        (b.px[k], b.py[k]) = (r.pos.x, r.pos.y);
        (b.dx[k], b.dy[k]) = (r.dir.x, r.dir.y);
        for w in 0..2 {
            b.v[4 * w + k] = r.wheels[w].v;
            b.a[4 * w + k] = r.wheels[w].a;
            b.slip[4 * w + k] = slip[w];
            b.target[4 * w + k] = target[w];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One robot's sub-step as the scalar code before the lanes (heading turned by
    /// `geom::turn_small`): position, heading, wheels `(v, a)` after it.
    fn scalar(
        mut pos: Vec2,
        mut dir: Vec2,
        mut wheels: [(f64, f64); 2],
        slip: [f64; 2],
        target: [f64; 2],
        d: Drive,
    ) -> (Vec2, Vec2, [(f64, f64); 2]) {
        let mut ground = [0.0; 2];
        for (k, g) in ground.iter_mut().enumerate() {
            let u = target[k];
            let (v, a) = &mut wheels[k];
            let jerk = d.wn2 * (u - *v) - d.two_zeta_wn * *a;
            *a = (*a + jerk * d.dt).clamp(-d.max_accel, d.max_accel);
            *v += *a * d.dt;
            if u == 0.0 && v.abs() < 1e-9 && a.abs() < 1e-9 {
                (*v, *a) = (0.0, 0.0);
            }
            *g = *v * slip[k];
        }
        let lin = (ground[0] + ground[1]) * 0.5;
        let omega = (ground[1] - ground[0]) / d.wheel_base;
        let old = dir;
        dir = geom::turn_small(old, omega * d.dt);
        pos = pos + (old + dir) * (0.5 * lin * d.dt);
        (pos, dir, wheels)
    }

    /// Blocks of robots in every regime of the wheel model: driving, braking into the torque
    /// limit, at rest (flushed) and nearly at rest (not flushed), turning either way.
    fn blocks(n: usize) -> Vec<Bodies4> {
        let mut noise = Noise::new(7);
        let mut u = move || noise.uniform();
        (0..n)
            .map(|_| {
                let mut b = Bodies4::default();
                for k in 0..4 {
                    let h = u() * std::f64::consts::TAU;
                    (b.px[k], b.py[k]) = (u() * 200.0, u() * 200.0);
                    (b.dx[k], b.dy[k]) = (h.cos(), h.sin());
                    for w in 0..2 {
                        let j = 4 * w + k;
                        let regime = (u() * 4.0) as u32;
                        b.target[j] = if regime == 0 { 0.0 } else { (u() - 0.5) * 26.0 };
                        (b.v[j], b.a[j]) = match regime {
                            0 => ((u() - 0.5) * 4e-9, (u() - 0.5) * 4e-9),
                            1 => ((u() - 0.5) * 26.0, (u() - 0.5) * 400.0),
                            _ => ((u() - 0.5) * 26.0, (u() - 0.5) * 100.0),
                        };
                        b.slip[j] = 1.0 + (u() - 0.5) * 0.1;
                    }
                }
                b
            })
            .collect()
    }

    const D: Drive = Drive {
        dt: 0.008,
        wn2: 246.74,
        two_zeta_wn: 4.712,
        max_accel: 120.0,
        wheel_base: 5.3,
    };

    fn bits(b: &Bodies4) -> Vec<u64> {
        [b.px, b.py, b.dx, b.dy]
            .iter()
            .flatten()
            .chain(b.v.iter().chain(&b.a))
            .map(|x| x.to_bits())
            .collect()
    }

    /// Each lane of a block steps as one robot in the scalar code, bit for bit, over many
    /// sub-steps (the vector code on this processor, whichever it picks).
    #[test]
    fn lanes_step_as_the_scalar_model() {
        let mut bs = blocks(64);
        let mut flushed = 0;
        for _ in 0..50 {
            let before = bs.clone();
            drive_all(&mut bs, D);
            for (b0, b1) in before.iter().zip(&bs) {
                for k in 0..4 {
                    let (pos, dir, wheels) = scalar(
                        Vec2::new(b0.px[k], b0.py[k]),
                        Vec2::new(b0.dx[k], b0.dy[k]),
                        [(b0.v[k], b0.a[k]), (b0.v[4 + k], b0.a[4 + k])],
                        [b0.slip[k], b0.slip[4 + k]],
                        [b0.target[k], b0.target[4 + k]],
                        D,
                    );
                    let got = [
                        b1.px[k],
                        b1.py[k],
                        b1.dx[k],
                        b1.dy[k],
                        b1.v[k],
                        b1.a[k],
                        b1.v[4 + k],
                        b1.a[4 + k],
                    ];
                    let want = [
                        pos.x,
                        pos.y,
                        dir.x,
                        dir.y,
                        wheels[0].0,
                        wheels[0].1,
                        wheels[1].0,
                        wheels[1].1,
                    ];
                    assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits));
                    flushed += usize::from(b0.v[k] != 0.0 && b1.v[k] == 0.0);
                }
            }
        }
        // Both sides of the flush are taken.
        assert!(
            (1..1000).contains(&flushed),
            "{flushed} wheels came to rest: the flush is not tested both ways"
        );
    }

    /// The baseline and the x86-64-v3 copies give the same bits.
    #[test]
    fn both_copies_agree() {
        let mut a = blocks(64);
        let mut b = a.clone();
        for _ in 0..50 {
            for x in &mut a {
                drive(x, D);
            }
            drive_all(&mut b, D);
        }
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(bits(x), bits(y));
        }
    }
}
