//! The training target: how it moves while a chaser is taught (the scenario's `[training]`,
//! [`TrainingTarget`]) and the lab's hand that moves it ([`Trainer`]): the paper's special
//! training environment, as the target's behaviour rather than walls.

use teachbots_brain::XorShift32;
use teachbots_sim::rng::{Stream, seed32_for};
use teachbots_sim::{Pose, SimError, World};

/// How the training target moves while a chaser is taught (`[training]` of a scenario; the
/// lab's [`Trainer`] runs it, the simulator itself does not). The "special training
/// environment" of the paper, as the target's behaviour rather than walls: it alternates
/// drives, stops and turns on the spot — too close when it stops, left and right when it turns
/// and drives off — and is set down anew in front of the chaser every few seconds, in one of
/// the nine (distance band × side) classes (bands weighted by `relocate_bands`, sides
/// uniform), which also brings the "too far" states that a target slower than the chaser never
/// opens up by driving. Its own avoidance
/// takes over whenever a distance sensor sees something.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainingTarget {
    /// Drive phases last this long, ms (min, max).
    pub drive_ms: [u32; 2],
    /// Stop phases, ms (min, max).
    pub stop_ms: [u32; 2],
    /// Turn phases, ms (min, max).
    pub turn_ms: [u32; 2],
    /// Wheel speed while cruising, % of the target's max speed.
    pub drive_pct: i8,
    /// Wheel speed in a sprint (one drive phase in three), % of the target's max speed.
    pub sprint_pct: i8,
    /// Wheel speed while turning, %.
    pub turn_pct: i8,
    /// Time between relocations of the target, ms (min, max); `[0, 0]` never relocates.
    /// A relocation puts the target down somewhere in front of the chaser, the way a person
    /// picks up the target robot and sets it down elsewhere (a Webots supervisor does the
    /// same): the chaser then meets the state of a target that appears at that distance and
    /// bearing, as after a capture in multi-target tracking, including "too far" states that a
    /// target no faster than the chaser can never open up by driving.
    pub relocate_ms: [u32; 2],
    /// Distance of a relocated target from the chaser, centre to centre, cm (min, max).
    pub relocate_cm: [u32; 2],
    /// Largest bearing of a relocated target off the chaser's heading, degrees (either side).
    pub relocate_deg: u32,
    /// How often a relocation sets the target down too close, in the band and too far
    /// (weights). Following by itself already keeps the chaser in the near and in-band states
    /// much of the time, so the far ones get more weight.
    pub relocate_bands: [u8; 3],
}

impl TrainingTarget {
    /// The training target of the built-in `follow-training` (see the field docs).
    pub const DEFAULT: Self = Self {
        drive_ms: [1000, 3000],
        stop_ms: [500, 2000],
        turn_ms: [300, 900],
        drive_pct: 50,
        sprint_pct: 100,
        turn_pct: 40,
        relocate_ms: [1500, 3000],
        relocate_cm: [8, 55],
        relocate_deg: 50,
        relocate_bands: [1, 1, 2],
    };
}

impl Default for TrainingTarget {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl TrainingTarget {
    /// The same training target for a person who teaches (the teaching page, `teachbots
    /// emulate`): set down anew only every 5 to 10 s, so that someone watching can follow
    /// what happens (the lab's simulated teachers get a new situation every 1.5 to 3 s in
    /// `follow-training`). `[0, 0]` (never) stays never.
    pub fn for_a_person(self) -> Self {
        let relocate_ms = match self.relocate_ms {
            [_, 0] => [0, 0],
            [lo, hi] => [lo.max(5000), hi.max(10_000)],
        };
        Self {
            relocate_ms,
            ..self
        }
    }
}

/// The state of a [`TrainingTarget`] for one target.
#[derive(Clone, Debug)]
pub struct Trainer {
    p: TrainingTarget,
    rng: XorShift32,
    phase_end: u64,
    relocate_at: Option<u64>,
    /// The relocation class being placed: (distance band, side, misses so far).
    class: Option<(u16, u16, u8)>,
    cmd: teachbots_brain::MotorCommand,
}

impl Trainer {
    /// The training target `p` in a session of root seed `root` (its phases and relocations
    /// draw from stream [`Stream::TrainingTarget`]).
    pub fn new(p: TrainingTarget, root: u64) -> Self {
        Self {
            p,
            rng: XorShift32::new(seed32_for(root, Stream::TrainingTarget, 0)),
            phase_end: 0,
            relocate_at: None,
            class: None,
            cmd: Default::default(),
        }
    }

    /// A duration drawn uniformly from `[lo, hi]` ms (either order).
    fn span(&mut self, r: [u32; 2]) -> u64 {
        let (lo, hi) = (r[0].min(r[1]), r[0].max(r[1]));
        let width = u64::from(hi - lo) + 1;
        u64::from(lo) + ((u64::from(self.rng.next_u32()) * width) >> 32)
    }

    /// A distance band for a relocation: 0 too close, 1 in the band, 2 too far, in the
    /// proportions of `relocate_bands`.
    fn band(&mut self) -> u16 {
        let w = self.p.relocate_bands.map(u16::from);
        let total = w.iter().sum::<u16>().max(1);
        let x = self.rng.below(total);
        if x < w[0] {
            0
        } else if x < w[0] + w[1] {
            1
        } else {
            2
        }
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * f64::from(self.rng.below(10_001)) / 10_000.0
    }

    /// A free pose for the target in front of the chaser: inside the arena, clear of every
    /// obstacle and robot, with nothing between it and the chaser. The distance band (too
    /// close, in the band, too far) is drawn with the weights `relocate_bands`, the side (left,
    /// centre, right) uniformly; within a class, distance and bearing are uniform and kept
    /// clear of both levels of the scenario's thresholds.
    fn relocation(&mut self, world: &World, target: usize, chaser: usize) -> Option<Pose> {
        let c = &world.robots()[chaser];
        let (cp, ch) = (c.position(), c.pose().heading);
        let (lo, hi) = world.bounds();
        let r = world.scenario().body.radius;
        // The scenario's levels (not an E5 arm's switched ones: every arm gets the same
        // training target). Each class keeps clear of both levels of its thresholds, so it
        // reads the same whatever the chaser saw before the jump.
        let sense = &world.scenario().brain.sense;
        let (c, f) = (sense.too_close, sense.too_far);
        let (close_in, close_out) = (c.enter.min(c.leave), c.enter.max(c.leave));
        let (far_out, far_in) = (f.enter.min(f.leave), f.enter.max(f.leave));
        let [d0, d1] = self.p.relocate_cm;
        let (dmin, dmax) = (
            f64::from(d0.min(d1)).max(2.0 * r + 1.0),
            f64::from(d0.max(d1)),
        );
        // cos(phi) x 100 levels as angles off the heading: "left/right" beyond the larger
        // level, "centre" inside the smaller.
        let angle = |level: i32| libm::asin((f64::from(level) / 100.0).clamp(0.0, 1.0));
        let a = sense.angle;
        let (side, centre) = (angle(a.enter.max(a.leave)), angle(a.enter.min(a.leave)));
        let max_b = f64::from(self.p.relocate_deg).to_radians().max(side + 0.1);
        // The class is drawn once and kept until it could be placed (the chaser may face a
        // wall for a while); after four misses a new class is drawn.
        let (band, lr) = match self.class {
            Some((b, l, misses)) if misses < 4 => (b, l),
            _ => (self.band(), self.rng.below(3)),
        };
        let (a, b) = match band {
            0 => (dmin, f64::from(close_in) - 1.0),
            1 => (f64::from(close_out) + 1.5, f64::from(far_out) - 1.5),
            _ => (f64::from(far_in) + 1.0, dmax),
        };
        for _ in 0..24 {
            if a >= b {
                break;
            }
            let d = self.uniform(a, b);
            let bearing = match lr {
                0 => self.uniform(-centre * 0.8, centre * 0.8),
                1 => self.uniform(side + 0.05, max_b),
                _ => -self.uniform(side + 0.05, max_b),
            };
            let heading = self.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            let p = cp + teachbots_sim::geom::unit(ch + bearing) * d;
            let m = r + 2.0;
            let in_arena = p.x > lo.x + m && p.y > lo.y + m && p.x < hi.x - m && p.y < hi.y - m;
            let clear = world.free_at(p, 2.0) && world.statics().iter().all(|s| !s.blocks(cp, p));
            let apart = world
                .robots()
                .iter()
                .enumerate()
                .all(|(j, o)| j == target || (o.position() - p).len() > 2.0 * r + 2.0);
            if in_arena && clear && apart {
                self.class = None;
                return Some(Pose {
                    x: p.x,
                    y: p.y,
                    heading,
                });
            }
        }
        let misses = match self.class {
            Some((b, l, m)) if b == band && l == lr => m + 1,
            _ => 1,
        };
        self.class = Some((band, lr, misses));
        None
    }

    /// Before a control step: relocate the target when a relocation is due, and set its
    /// wheels for the step (None hands them back to its avoidance). `chaser` is the robot
    /// being taught.
    pub fn before_step(
        &mut self,
        world: &mut World,
        target: usize,
        chaser: usize,
    ) -> Result<(), SimError> {
        let now = world.time_ms();
        if self.p.relocate_ms[1] > 0 {
            let due = match self.relocate_at {
                Some(t) => now >= t,
                None => {
                    self.relocate_at = Some(now + self.span(self.p.relocate_ms));
                    false
                }
            };
            if due {
                if let Some(pose) = self.relocation(world, target, chaser) {
                    // `place` ends the chaser's segment unrewarded: the jump is no
                    // transition that an action caused.
                    world.place(target, pose)?;
                    // Set down and left still for a stop phase, then its usual phases.
                    self.cmd = Default::default();
                    self.phase_end = now + self.span(self.p.stop_ms);
                    self.relocate_at = Some(now + self.span(self.p.relocate_ms));
                } else {
                    self.relocate_at = Some(now + 250);
                }
            }
        }
        if now >= self.phase_end {
            use teachbots_brain::MotorCommand as M;
            let drive = |pct: i8| M {
                left: pct,
                right: pct,
            };
            // Phases: cruise 2/6, sprint 1/6, stop 1/6, turn on the spot 2/6.
            let (cmd, span) = match self.rng.below(6) {
                0 | 1 => (drive(self.p.drive_pct), self.p.drive_ms),
                2 => (drive(self.p.sprint_pct), self.p.drive_ms),
                3 => (M::default(), self.p.stop_ms),
                _ => {
                    let t = self.p.turn_pct;
                    let c = if self.rng.below(2) == 0 {
                        M { left: t, right: -t }
                    } else {
                        M { left: -t, right: t }
                    };
                    (c, self.p.turn_ms)
                }
            };
            self.cmd = cmd;
            self.phase_end = now + self.span(span);
        }
        let blocked = world.robots()[target]
            .raw()
            .distance
            .iter()
            .any(|&d| d > 100);
        world.override_wheels(target, (!blocked).then_some(self.cmd))
    }
}
