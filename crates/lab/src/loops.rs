//! Training and test loops: the lab drives the simulator and the brains through them.
//!
//! * [`train_avoidance`]: robots learn avoidance by themselves (roulette + Algorithm 1).
//! * [`teach_follow`]: a [`Teacher`] holds the remote while the chaser learns to follow
//!   (Algorithm 2), in `follow-training` or any scenario with a chaser and a target.
//! * [`TargetDrive`]: the training target's motion while a chaser is taught.
//!
//! Tables can be read out at any time: every loop hands back the brains' tables as they were
//! at the end, and [`teach_follow`] also records when the greedy policy first matched the
//! expert's.

use teachbots_brain::{
    AvoidTable, FollowAction, FollowState, FollowTable, Lights, Mode, QTable, XorShift32,
};
use teachbots_sim::{Kind, Pose, SimError, World};

use crate::teacher::Teacher;

/// Whether the greedy follow policy is the expert's in all 9 states (the follow criterion).
pub fn meets_criterion(t: &FollowTable) -> bool {
    (0..9).all(|s| t.greedy(s) == FollowState::from_index(s).expert_action().index())
}

/// In how many of the 9 states the greedy follow policy is the expert's.
pub fn states_like_expert(t: &FollowTable) -> usize {
    (0..9)
        .filter(|&s| t.greedy(s) == FollowState::from_index(s).expert_action().index())
        .count()
}

/// Small random initial values 0..=9, as the compact method starts (seeded).
pub fn initial_follow(seed: u32) -> FollowTable {
    QTable::randomized(&mut XorShift32::new(seed ^ 0xF011_0000), 9)
}

/// Small random initial avoidance values 0..=9 (seeded).
pub fn initial_avoid(seed: u32) -> AvoidTable {
    QTable::randomized(&mut XorShift32::new(seed ^ 0xA701_0000), 9)
}

/// One robot's reward record: cumulative reward against time.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RewardRecord {
    /// Robot ID.
    pub id: u8,
    /// (seconds, cumulative reward), one point per second.
    pub points: Vec<(f64, i64)>,
}

/// The outcome of avoidance learning.
#[derive(Clone, Debug)]
pub struct AvoidanceRun {
    /// Each learning robot's table at the end, by robot index.
    pub tables: Vec<(usize, AvoidTable)>,
    /// Each learning robot's reward record.
    pub rewards: Vec<RewardRecord>,
    /// Contacts (collisions) per robot during learning.
    pub contacts: Vec<u32>,
}

/// Let the robots at `learners` (indices) learn avoidance from small random tables for
/// `seconds` of simulated time.
pub fn train_avoidance(
    world: &mut World,
    learners: &[usize],
    seconds: f64,
    seed: u32,
) -> Result<AvoidanceRun, SimError> {
    train_avoidance_observed(world, learners, seconds, seed, &mut |_| {})
}

/// [`train_avoidance`], calling `post_step` with the world after every step (as ARGoS's loop
/// functions' PostStep): for measures of the learning the run does not keep itself (the
/// yardstick's count of punishments by cause).
pub fn train_avoidance_observed(
    world: &mut World,
    learners: &[usize],
    seconds: f64,
    seed: u32,
    post_step: &mut dyn FnMut(&World),
) -> Result<AvoidanceRun, SimError> {
    for (k, &i) in learners.iter().enumerate() {
        world.set_tables(i, initial_avoid(seed.wrapping_add(k as u32)), None)?;
        world.set_mode(
            i,
            Mode {
                learn_avoid: true,
                learn_follow: false,
            },
        )?;
    }
    let step_ms = u64::from(world.step_ms());
    let steps = (seconds * 1000.0 / step_ms as f64).round() as u64;
    let per_second = (1000 / step_ms).max(1);
    let mut sums = vec![0_i64; learners.len()];
    let mut rewards: Vec<RewardRecord> = learners
        .iter()
        .map(|&i| RewardRecord {
            id: world.robots()[i].id(),
            points: vec![(0.0, 0)],
        })
        .collect();
    for n in 1..=steps {
        world.step();
        post_step(world);
        for (k, &i) in learners.iter().enumerate() {
            if let Some(r) = world.robots()[i].output().and_then(|o| o.report.reward) {
                sums[k] += i64::from(r);
            }
            if n % per_second == 0 {
                rewards[k]
                    .points
                    .push((world.time_ms() as f64 / 1000.0, sums[k]));
            }
        }
    }
    let tables = learners
        .iter()
        .map(|&i| (i, *world.robots()[i].avoid_table()))
        .collect();
    for &i in learners {
        world.set_mode(i, Mode::TEST)?;
    }
    let contacts = learners
        .iter()
        .map(|&i| world.robots()[i].contacts())
        .collect();
    Ok(AvoidanceRun {
        tables,
        rewards,
        contacts,
    })
}

/// The outcome of a teaching session.
#[derive(Clone, Debug)]
pub struct TeachRun {
    /// The follow table at the end.
    pub table: FollowTable,
    /// Simulated seconds until the greedy policy first equalled the expert's in all 9 states.
    pub criterion_s: Option<f64>,
    /// Which follow states the chaser met.
    pub met: [bool; 9],
    /// Simulated seconds until all 9 states had been met.
    pub all_met_s: Option<f64>,
    /// (seconds, states whose greedy action is the expert's), once a second.
    pub curve: Vec<(f64, usize)>,
    /// Rewards given, and how many of them were punishments of the expert action (false
    /// punishments: the right action blamed, e.g. for the rocking after a stop).
    pub rewards: u64,
    /// Punishments (reward < 0) of the expert action.
    pub false_punishments: u64,
    /// Steps with the target in view.
    pub follow_steps: u64,
    /// Follow-state changes while the target was in view.
    pub state_flips: u64,
    /// Stop commands (the action switching to stop while following).
    pub stops: u64,
    /// Follow-state changes in the second after each stop command.
    pub flips_after_stop: u64,
}

/// Teach the chaser at index `chaser` to follow for `seconds`, starting from `table`, with
/// `teacher` holding the remote. Stops early once the criterion is met if `stop_at_criterion`.
pub fn teach_follow(
    world: &mut World,
    chaser: usize,
    table: FollowTable,
    teacher: &mut dyn Teacher,
    seconds: f64,
    stop_at_criterion: bool,
    mut target_drive: Option<(usize, TargetDriver)>,
) -> Result<TeachRun, SimError> {
    let avoid = *world.robots()[chaser].avoid_table();
    world.set_tables(chaser, avoid, Some(table))?;
    world.set_mode(
        chaser,
        Mode {
            learn_avoid: false,
            learn_follow: true,
        },
    )?;
    let step_ms = u64::from(world.step_ms());
    let steps = (seconds * 1000.0 / step_ms as f64).round() as u64;
    let per_second = (1000 / step_ms).max(1);
    let mut run = TeachRun {
        table,
        criterion_s: None,
        met: [false; 9],
        all_met_s: None,
        curve: vec![(0.0, states_like_expert(&table))],
        rewards: 0,
        false_punishments: 0,
        follow_steps: 0,
        state_flips: 0,
        stops: 0,
        flips_after_stop: 0,
    };
    let stop = FollowAction::Stop.index() as u8;
    let window = (1000 / step_ms).max(1);
    let mut since_stop: Option<u64> = None;
    let mut last_state: Option<u8> = None;
    let mut prev_followed: Option<(u8, u8)> = None;
    for n in 1..=steps {
        let lights = world.robots()[chaser]
            .output()
            .map(|o| o.lights)
            .unwrap_or(Lights(0));
        let advice = teacher.advise(world.time_ms() as u32, lights);
        world.set_advice(chaser, advice)?;
        if let Some((i, d)) = target_drive.as_mut() {
            d.drive(world, *i, chaser)?;
        }
        world.step();
        let r = &world.robots()[chaser];
        if let Some(o) = r.output() {
            if let Some(rw) = o.report.reward {
                run.rewards += 1;
                if let Some((s, a)) = prev_followed {
                    let expert = FollowState::from_index(s.into()).expert_action().index() as u8;
                    if rw < 0 && a == expert {
                        run.false_punishments += 1;
                    }
                }
            }
            if o.report.behaviour == teachbots_brain::Behaviour::Follow {
                run.follow_steps += 1;
                run.met[usize::from(o.report.state).min(8)] = true;
                let flipped = last_state.is_some_and(|s| s != o.report.state);
                if flipped {
                    run.state_flips += 1;
                }
                if o.report.action == stop && prev_followed.is_some_and(|(_, a)| a != stop) {
                    run.stops += 1;
                    since_stop = Some(0);
                } else if let Some(k) = since_stop {
                    if flipped {
                        run.flips_after_stop += 1;
                    }
                    since_stop = (k + 1 < window).then_some(k + 1);
                }
                last_state = Some(o.report.state);
                prev_followed = Some((o.report.state, o.report.action));
            } else {
                last_state = None;
                prev_followed = None;
            }
        }
        let t = world.time_ms() as f64 / 1000.0;
        if run.all_met_s.is_none() && run.met.iter().all(|&m| m) {
            run.all_met_s = Some(t);
        }
        if n % per_second == 0 {
            let table = *chaser_table(world, chaser);
            let k = states_like_expert(&table);
            run.curve.push((t, k));
            if k == 9 && run.criterion_s.is_none() {
                run.criterion_s = Some(t);
                if stop_at_criterion {
                    break;
                }
            }
        }
    }
    world.set_advice(chaser, None)?;
    world.set_mode(chaser, Mode::TEST)?;
    run.table = *chaser_table(world, chaser);
    Ok(run)
}

fn chaser_table(world: &World, i: usize) -> &FollowTable {
    world.robots()[i]
        .chaser()
        .map(|c| c.follow_table())
        .expect("index is a chaser")
}

/// The index of the first robot of `kind`.
pub fn first_of(world: &World, kind: Kind) -> Option<usize> {
    world.robots().iter().position(|r| r.kind() == kind)
}

pub use teachbots_sim::scenario::TargetDrive;

/// The state of a [`TargetDrive`] for one target.
#[derive(Clone, Debug)]
pub struct TargetDriver {
    p: TargetDrive,
    rng: XorShift32,
    phase_end: u64,
    relocate_at: Option<u64>,
    /// The relocation class being placed: (distance band, side, misses so far).
    class: Option<(u16, u16, u8)>,
    cmd: teachbots_brain::MotorCommand,
}

impl TargetDriver {
    /// A driver with a seed.
    pub fn new(p: TargetDrive, seed: u32) -> Self {
        Self {
            p,
            rng: XorShift32::new(seed ^ 0x7A26_0000),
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
            let clear = world
                .statics()
                .iter()
                .all(|s| (s.closest(p) - p).len() > m && !s.blocks(cp, p));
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

    /// Set the target's wheels for this step (None hands them back to its avoidance), and
    /// relocate it when one is due. `chaser` is the robot being taught.
    pub fn drive(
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
        world.set_manual(target, (!blocked).then_some(self.cmd))
    }
}
