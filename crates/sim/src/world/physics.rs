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

use rayon::prelude::*;

use crate::geom;
use crate::rng::Noise;

use super::robot::Wheel;
use super::{Robot, World};

impl World {
    // ---- act --------------------------------------------------------------------------

    #[cfg_attr(feature = "profile-stages", inline(never))]
    pub(super) fn act(&mut self) {
        if self.parallel_now() {
            return self.act_on_pool();
        }
        let sigma = self.p.speed_noise;
        for (r, noise) in self.robots.iter_mut().zip(&mut self.noise) {
            act_one(r, noise, sigma);
        }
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
            .for_each(|(rs, ns)| {
                for (r, noise) in rs.iter_mut().zip(ns) {
                    act_one(r, noise, sigma);
                }
            });
    }

    /// Robots per chunk of the per-robot work on the pool (a few chunks per thread).
    fn chunk_len(&self) -> usize {
        self.robots
            .len()
            .div_ceil(rayon::current_num_threads() * 4)
            .max(1)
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
        if self.parallel_now() {
            // Each robot on its own state: the pool changes no bit. The collisions below stay
            // serial (a push moves two robots, in pair order).
            let cs = self.chunk_len();
            self.robots
                .par_chunks_mut(cs)
                .for_each(|rs| rs.iter_mut().for_each(|r| drive(r, d)));
        } else {
            for r in &mut self.robots {
                drive(r, d);
            }
        }
        for &(i, j) in &self.near_pairs {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (self.robots[i].pos, self.robots[j].pos);
            if let Some(push) = geom::push_apart(a, b, 2.0 * rad) {
                let half = push * 0.5;
                self.robots[i].pos = a + half;
                self.robots[j].pos = b - half;
                self.robots[i].touched = true;
                self.robots[j].touched = true;
            }
        }
        for &(i, s) in &self.near_static {
            let r = &mut self.robots[i as usize];
            if let Some(push) = self.statics[s as usize].push_out(r.pos, rad) {
                r.pos = r.pos + push;
                r.touched = true;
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

/// One robot's wheel dynamics and kinematics for one sub-step.
#[inline(always)]
fn drive(r: &mut Robot, d: Drive) {
    let Drive {
        dt,
        wn2,
        two_zeta_wn,
        max_accel,
        wheel_base,
    } = d;
    let mut ground = [0.0; 2];
    for (k, g) in ground.iter_mut().enumerate() {
        let u = r.target[k];
        let w = &mut r.wheels[k];
        let jerk = wn2 * (u - w.v) - two_zeta_wn * w.a;
        w.a = (w.a + jerk * dt).clamp(-max_accel, max_accel);
        w.v += w.a * dt;
        // A wheel at rest decays towards 0 forever; flush it before the values turn
        // subnormal (which is slow on every CPU, and nothing physical).
        if u == 0.0 && w.v.abs() < 1e-9 && w.a.abs() < 1e-9 {
            *w = Wheel::default();
        }
        *g = w.v * r.slip[k];
    }
    let lin = (ground[0] + ground[1]) * 0.5;
    let omega = (ground[1] - ground[0]) / wheel_base;
    let old = r.dir;
    r.dir = geom::turn_small(old, omega * dt);
    r.pos = r.pos + (old + r.dir) * (0.5 * lin * dt);
}

/// One robot's act phase: its wheel targets from its command (or the hand's), new slips.
#[inline(always)]
fn act_one(r: &mut Robot, noise: &mut Noise, sigma: f64) {
    if let Some(m) = r.manual {
        r.command = m;
    }
    r.slip = if sigma > 0.0 {
        [1.0 + sigma * noise.normal(), 1.0 + sigma * noise.normal()]
    } else {
        [1.0; 2]
    };
    let cmd = [r.command.left, r.command.right];
    r.target = cmd.map(|c| f64::from(c.clamp(-100, 100)) * 0.01 * r.max_speed);
    r.touched = false;
}
