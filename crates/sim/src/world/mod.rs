//! The world: robots, walls and obstacles, stepped in named phases.
//!
//! One control step (32 ms by default), as in Enki's step loop and ARGoS's control interface:
//!
//! 1. **act** — each robot's wheel targets are set from the command its brain returned in the
//!    previous step (a command computed at tick t acts at t+1, as in ARGoS);
//! 2. **physics** — `substeps` sub-steps of wheel dynamics, kinematics and collisions
//!    ([`physics`]);
//! 3. **sense** — distance rays and IR reception fill each robot's `teachbots_brain::Raw`
//!    ([`crate::sensing`]);
//! 4. **control** — every brain steps, unchanged (each on its own state and readings, right
//!    after its robot's IR frame is built; captures are listed in robot index order).
//!
//! Where things are: [`robot`] (one robot: body state, brain, readings, trail), [`physics`]
//! (the act and physics phases: wheel dynamics, kinematics, collisions), [`statics`] (walls,
//! boxes and cylinders as shapes), [`placement`] (where robots start, moving one by hand),
//! [`params`] (numbers derived once from the scenario), and [`crate::sensing`] (distance
//! sensors and IR).

use std::sync::Arc;

use teachbots_brain::{
    AvoidTable, ChaserBrain, Config, FollowAction, FollowTable, Mode, MotorCommand, Payload, Raw,
    TargetBrain, XorShift32,
};

use crate::geom::{self, Shape, Vec2};
use crate::grid::Grid;
use crate::pen::Trail;
use crate::rng::{Noise, Stream, at, seed_for, seed32_for};
use crate::scenario::{Kind, Scenario};

pub mod controller;
pub mod hooks;
pub mod params;
pub mod physics;
pub mod placement;
pub mod robot;
pub mod statics;

pub use controller::{Brain, ControlInput, Controller, ExternalController};
pub use hooks::{Observe, Ran, StepHooks, Until};
use params::{Params, params};
use robot::Wheel;
pub use robot::{Capture, Pose, Robot};
use statics::{Obstacle, obstacle_groups};
pub use statics::{box_corners, static_shapes};

pub use crate::sensing::distance::distance_response;

/// What can go wrong when building or driving a world.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Random placement found no free spot.
    #[error(
        "cannot place robot {index} (ID {id}) clear of walls, obstacles and robots after {tries} tries: the arena is too full"
    )]
    Placement {
        /// Robot index.
        index: usize,
        /// Robot ID.
        id: u8,
        /// Tries made.
        tries: u32,
    },
    /// No robot with this index.
    #[error("no robot with index {0}")]
    NoSuchRobot(usize),
    /// The robot is not a chaser.
    #[error("robot {0} is not a chaser")]
    NotAChaser(usize),
    /// The scenario has no chaser, and the run needs one.
    #[error("the scenario has no chaser robot (kind = \"chaser\")")]
    NoChaser,
    /// The scenario has no target, and the run needs one.
    #[error("the scenario has no target robot (kind = \"target\")")]
    NoTarget,
    /// A pose given by hand that no robot can take.
    #[error(
        "cannot put robot {index} at ({x} cm, {y} cm): its body would overlap a wall, a box or a cylinder, or stand inside one or outside the arena"
    )]
    NotFree {
        /// Robot index.
        index: usize,
        /// x, cm.
        x: f64,
        /// y, cm.
        y: f64,
    },
}

/// Worlds with at least this many robots run their per-robot sense and control work on
/// rayon's thread pool (unless [`World::set_parallel`] forbids it). Each robot's readings and
/// brain step depend only on shared read-only state and write only its own robot, with the
/// same floating-point operations in the same order and its own noise stream, so the result
/// is bit-for-bit the serial one. Smaller worlds stay serial: there the thread hand-offs would
/// cost more than they save.
pub const PARALLEL_MIN_ROBOTS: usize = 128;

/// Worlds with at least this many robots (and on the pool, see [`PARALLEL_MIN_ROBOTS`]) also
/// run the act phase and the wheels and kinematics of every physics sub-step on the pool.
/// Below it these stay serial: in vector code they take about 6 and 20 ns per robot-step, and
/// the pool's five hand-offs a step cost more than they save up to a few thousand robots
/// (timed phase by phase on 2 threads, the fastest of 10 runs: 1 024 robots, act 5.7 ns per
/// robot-step serial against 13.3 on the pool, the sub-steps 20.0 against 48.9; 10 000
/// robots, 6.8 against 5.8 and 19.7 against 13.1).
pub const PHYSICS_PARALLEL_MIN_ROBOTS: usize = 4096;

/// The simulated world.
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) scenario: Arc<Scenario>,
    pub(crate) cfg: Config,
    // The scenario and its fixed parts, derived once and never changed by a step: shared
    // (`Arc`) by a world's clones and siblings ([`World::sibling`]), so a batch of worlds of
    // one scenario keeps one copy of them in the cache.
    pub(crate) p: Arc<Params>,
    pub(crate) statics: Arc<[Shape]>,
    /// The obstacle groups that can cut a line of sight from a point of a cell, per cell.
    pub(crate) obst_near: Arc<Grid>,
    pub(crate) static_near: Arc<Grid>,
    /// Each static shape's bounding box widened by more than ray reach.
    pub(crate) reach_boxes: Arc<[(Vec2, Vec2)]>,
    pub(crate) obstacles: Arc<[Obstacle]>,
    pub(crate) robots: Vec<Robot>,
    pub(crate) noise: Vec<Noise>,
    /// The robots' bodies during the physics sub-steps, four to a block.
    pub(crate) bodies: Vec<physics::Bodies4>,
    /// The IR-range grid: its 3×3 cells around a robot hold every robot it can hear (its cell
    /// coordinates set which robots the sense phase keeps, and in which order).
    pub(crate) ir_grid: Grid,
    /// Each robot's cell in `ir_grid` this step.
    pub(crate) coarse: Vec<(u32, u32)>,
    /// Each robot's neighbour candidates, kept across steps.
    pub(crate) verlet: crate::sensing::verlet::Verlet,
    pub(crate) near_pairs: Vec<(u32, u32)>,
    pub(crate) near_static: Vec<(u32, u32)>,
    pub(crate) pos: Vec<Vec2>,
    /// Each robot's heading, compact (the sense phase's first pass).
    pub(crate) dirs: Vec<Vec2>,
    /// Each robot's carrier and payload, compact (read for every IR link).
    pub(crate) tx: Vec<(u8, Payload)>,
    /// Whether large worlds may use rayon's pool (see [`PARALLEL_MIN_ROBOTS`]).
    pub(crate) parallel: bool,
    pub(crate) steps: u64,
    pub(crate) trial: u32,
    pub(crate) captures: Vec<Capture>,
    pub(crate) bounds: (Vec2, Vec2),
}

impl World {
    /// Build a world from a scenario, placing the robots for trial 0.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let p = params(scenario);
        let statics = static_shapes(scenario);
        let mut lo = Vec2::new(0.0, 0.0);
        let mut hi = Vec2::new(scenario.world.width, scenario.world.height);
        let boxes: Vec<(Vec2, Vec2)> = statics.iter().map(Shape::bbox).collect();
        for (a, b) in &boxes {
            lo = Vec2::new(lo.x.min(a.x), lo.y.min(a.y));
            hi = Vec2::new(hi.x.max(b.x), hi.y.max(b.y));
        }
        let pad = Vec2::new(p.radius, p.radius);
        let (lo, hi) = (lo - pad, hi + pad);
        let obstacles = obstacle_groups(scenario, &statics);
        // Every obstacle that can cut a line of sight from a point of a cell (whose bounding
        // circle comes within IR range of the cell), listed in that cell: one lookup per robot.
        let mut obst_near = Grid::new(lo, hi, 20.0);
        let discs: Vec<(Vec2, f64)> = obstacles.iter().map(|o| (o.c, p.ir_range + o.r)).collect();
        obst_near.rebuild_discs(&discs);
        // Every shape a distance ray (or a collision) of a robot in a cell could reach, listed
        // in that cell: one lookup per robot, no de-duplication.
        let m = Vec2::new(p.radius + p.ds_range + 0.5, p.radius + p.ds_range + 0.5);
        let inflated: Vec<(Vec2, Vec2)> = boxes.iter().map(|(a, b)| (*a - m, *b + m)).collect();
        let mut static_near = Grid::new(lo, hi, 20.0);
        static_near.rebuild_boxes(&inflated);
        let reach_boxes = inflated;
        // Robot grid: the 3×3 cells around a robot hold every robot it can hear, and every
        // robot a distance ray or a collision can reach.
        let reach = 2.0 * p.radius + p.ds_range + 2.0;
        let robots = Vec::new();
        let mut w = Self {
            scenario: Arc::new(scenario.clone()),
            cfg: scenario.brain,
            ir_grid: Grid::new(lo, hi, p.ir_range.max(reach)),
            p: Arc::new(p),
            statics: statics.into(),
            obst_near: Arc::new(obst_near),
            static_near: Arc::new(static_near),
            reach_boxes: reach_boxes.into(),
            obstacles: obstacles.into(),
            robots,
            noise: Vec::new(),
            bodies: Vec::new(),
            coarse: Vec::new(),
            verlet: Default::default(),
            near_pairs: Vec::new(),
            near_static: Vec::new(),
            pos: Vec::new(),
            dirs: Vec::new(),
            tx: Vec::new(),
            parallel: true,
            steps: 0,
            trial: 0,
            captures: Vec::new(),
            bounds: (lo, hi),
        };
        w.build_robots();
        w.reset_trial(0)?;
        Ok(w)
    }

    /// Trial `trial` of this world's scenario, as `World::new` then `reset_trial(trial)`
    /// would build it (the scenario's robots, tables and brain configuration, whatever this
    /// world learned or was set to), but sharing this world's fixed parts: its scenario, static shapes,
    /// obstacle groups, their grids and the derived parameters. A batch of worlds built this
    /// way (the Python `VecWorld`) keeps one copy of them in the cache instead of one per world.
    pub fn sibling(&self, trial: u32) -> Result<Self, SimError> {
        // A clone shares the fixed parts (their `Arc`s); what a step or a setter changes is
        // set anew: the brain configuration and the pool switch here, the robots by
        // `build_robots`, and the noise, time, captures and sense buffers by `reset_trial`.
        let mut w = Self {
            cfg: self.scenario.brain,
            parallel: true,
            ..self.clone()
        };
        w.build_robots();
        w.reset_trial(trial)?;
        Ok(w)
    }

    fn build_robots(&mut self) {
        let s = &self.scenario;
        self.robots = s
            .robots
            .iter()
            .map(|r| {
                let mut brain = match r.kind {
                    Kind::Chaser => Brain::Chaser(ChaserBrain::new(r.id, r.avoid, r.follow)),
                    Kind::Target => Brain::Target(TargetBrain::new(r.id, r.avoid)),
                };
                match &mut brain {
                    Brain::Chaser(b) => b.mode = r.mode,
                    Brain::Target(b) => b.mode = r.mode,
                }
                Robot {
                    kind: r.kind,
                    id: r.id,
                    pos: Vec2::default(),
                    dir: Vec2::new(1.0, 0.0),
                    wheels: [Wheel::default(); 2],
                    max_speed: r.max_speed.unwrap_or(s.dynamics.max_speed),
                    controller: Controller::Onboard(brain),
                    rng: XorShift32::new(1),
                    advice: None,
                    manual: None,
                    command: MotorCommand::default(),
                    output: None,
                    raw: Raw::default(),
                    payload: Payload::plain(r.id),
                    contacts: 0,
                    contact_steps: 0,
                    touching: false,
                    touched: false,
                    trail: Trail::new(s.pen.min_step, s.pen.max_points),
                }
            })
            .collect();
    }

    /// Start trial `trial`: new placement (random, or the scenario's poses), brains' episodes
    /// reset (tables and modes kept), time, contacts, trails and captures cleared. Every random
    /// stream is derived from `(seed, trial, robot index)` by [`seed_for`], so a trial can be re-run alone.
    pub fn reset_trial(&mut self, trial: u32) -> Result<(), SimError> {
        self.trial = trial;
        self.steps = 0;
        self.captures.clear();
        let seed = self.scenario.seed;
        self.noise = (0..self.robots.len())
            .map(|i| Noise::new(seed_for(seed, Stream::SensorNoise, at(trial, i as u32))))
            .collect();
        let poses = self.placement(trial)?;
        for (i, (r, pose)) in self.robots.iter_mut().zip(poses).enumerate() {
            r.pos = Vec2::new(pose.x, pose.y);
            r.dir = geom::unit(pose.heading);
            r.wheels = [Wheel::default(); 2];
            r.rng = XorShift32::new(seed32_for(seed, Stream::Brain, at(trial, i as u32)));
            r.command = MotorCommand::default();
            r.output = None;
            r.raw = Raw::default();
            r.payload = Payload::plain(r.id);
            r.contacts = 0;
            r.contact_steps = 0;
            r.touching = false;
            r.touched = false;
            r.trail.clear();
            r.trail.push(0, r.pos);
            r.controller.reset_episode();
        }
        self.sense();
        Ok(())
    }

    /// One control step: act → physics sub-steps → sense → control. Returns how many captures
    /// happened in it (read them with [`captures`](Self::captures)).
    pub fn step(&mut self) -> usize {
        self.act();
        // The collision candidates of this step (robot pairs, robot–shape pairs) were listed
        // by the last sense phase at these very positions, while it gathered the neighbours
        // of the distance rays (whose reach is far larger than a step's motion).
        for _ in 0..self.p.substeps {
            self.physics_substep();
        }
        self.steps += 1;
        // Each robot's contacts and pen point are settled in the sense phase's first pass over
        // the robots, and its controller steps in the same pass as its IR frame.
        self.sense_and_control();
        self.control()
    }
}

impl World {
    // ---- control ----------------------------------------------------------------------

    /// The control phase's captures (the controllers stepped in `sense_and_control`), in robot
    /// index order. A target is captured once: a chaser that reports a target already taken
    /// (by a lower-indexed chaser in the same step, or by another one in an earlier step whose
    /// announcement it had not heard yet: IR payloads are heard one step late) is not listed.
    fn control(&mut self) -> usize {
        let now = self.time_ms() as u32;
        // Captures in robot index order: in one step the lowest index wins.
        let mut new = 0;
        for (i, r) in self.robots.iter().enumerate() {
            if let Some(t) = r.output.as_ref().and_then(|o| o.report.captured) {
                if self.captures.iter().any(|c| c.target == t) {
                    continue;
                }
                self.captures.push(Capture {
                    time_ms: u64::from(now),
                    chaser_index: i,
                    chaser: r.id,
                    target: t,
                    at: r.pos,
                });
                new += 1;
            }
        }
        new
    }

    // ---- the API for lab, web and link ------------------------------------------------

    /// The scenario this world was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The brain configuration in force.
    pub fn config(&self) -> &Config {
        &self.cfg
    }
    /// Replace the brain configuration (e.g. an E5 switch) from the next control step on.
    pub fn set_config(&mut self, cfg: Config) {
        self.cfg = cfg;
    }
    /// Allow (the default) or forbid running the per-robot work of a world with at least
    /// [`PARALLEL_MIN_ROBOTS`] robots on rayon's pool. The trajectories are the same either way.
    pub fn set_parallel(&mut self, allow: bool) {
        self.parallel = allow;
    }
    /// How many threads a step uses: rayon's pool size for worlds with at least
    /// [`PARALLEL_MIN_ROBOTS`] robots (when allowed), else 1.
    pub fn threads(&self) -> usize {
        if self.parallel_now() {
            rayon::current_num_threads()
        } else {
            1
        }
    }
    /// The robots, in index order.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }
    /// One robot.
    pub fn robot(&self, i: usize) -> Result<&Robot, SimError> {
        self.robots.get(i).ok_or(SimError::NoSuchRobot(i))
    }
    fn robot_mut(&mut self, i: usize) -> Result<&mut Robot, SimError> {
        self.robots.get_mut(i).ok_or(SimError::NoSuchRobot(i))
    }
    /// The index of the robot with this ID.
    pub fn index_of(&self, id: u8) -> Option<usize> {
        self.robots.iter().position(|r| r.id == id)
    }
    /// Set a chaser's teacher advice; it stays until changed (a held button).
    pub fn set_advice(&mut self, i: usize, advice: Option<FollowAction>) -> Result<(), SimError> {
        let r = self.robot_mut(i)?;
        if r.kind != Kind::Chaser {
            return Err(SimError::NotAChaser(i));
        }
        r.advice = advice;
        Ok(())
    }
    /// Hold a robot's wheels at this command (the lab's hand on a training target), or give
    /// them back to its controller with None. The controller still steps: its lights, its IR
    /// payload and its captures go on, and it takes the wheels back whenever they are given.
    pub fn override_wheels(&mut self, i: usize, cmd: Option<MotorCommand>) -> Result<(), SimError> {
        self.robot_mut(i)?.manual = cmd;
        Ok(())
    }
    /// Set which tables learn.
    pub fn set_mode(&mut self, i: usize, mode: Mode) -> Result<(), SimError> {
        self.robot_mut(i)?.controller.set_mode(mode);
        Ok(())
    }
    /// Replace a robot's tables (a target ignores `follow`).
    pub fn set_tables(
        &mut self,
        i: usize,
        avoid: AvoidTable,
        follow: Option<FollowTable>,
    ) -> Result<(), SimError> {
        self.robot_mut(i)?.controller.load_tables(avoid, follow);
        Ok(())
    }
    /// Put a controller in robot `i`'s slot and hand back the one it replaces (the robot's
    /// own brain, the first time). From the next control step on, the new controller decides
    /// what the robot does; nothing else of the robot changes.
    pub fn set_controller(
        &mut self,
        i: usize,
        controller: Controller,
    ) -> Result<Controller, SimError> {
        Ok(std::mem::replace(
            &mut self.robot_mut(i)?.controller,
            controller,
        ))
    }
    /// Robot `i`'s external controller as its own type (None: another type, or its own
    /// brain).
    pub fn external<T: 'static>(&self, i: usize) -> Option<&T> {
        match &self.robots.get(i)?.controller {
            Controller::External(x) => x.as_ref().as_any().downcast_ref(),
            Controller::Onboard(_) => None,
        }
    }
    /// Robot `i`'s external controller as its own type, mutably (the owner of a controller
    /// reaches it between steps this way: `teachbots emulate` passes its serial line to a chip).
    pub fn external_mut<T: 'static>(&mut self, i: usize) -> Option<&mut T> {
        match &mut self.robots.get_mut(i)?.controller {
            Controller::External(x) => x.as_mut().as_any_mut().downcast_mut(),
            Controller::Onboard(_) => None,
        }
    }
    /// Simulated time, ms.
    pub fn time_ms(&self) -> u64 {
        self.steps * u64::from(self.p.step_ms)
    }
    /// Control steps since the trial began.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The control step, ms.
    pub fn step_ms(&self) -> u32 {
        self.p.step_ms
    }
    /// The current trial.
    pub fn trial(&self) -> u32 {
        self.trial
    }
    /// Captures of this trial, in order.
    pub fn captures(&self) -> &[Capture] {
        &self.captures
    }
    /// Whether every target has been captured in this trial.
    pub fn all_captured(&self) -> bool {
        let mut any = false;
        let all = self
            .robots
            .iter()
            .filter(|r| r.kind == Kind::Target)
            .all(|t| {
                any = true;
                self.captures.iter().any(|c| c.target == t.id)
            });
        any && all
    }
    /// The static shapes (arena walls, walls, box edges, cylinders).
    pub fn statics(&self) -> &[Shape] {
        &self.statics
    }
    /// The bounds of everything, padded.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        self.bounds
    }
    /// FNV-1a hash of every robot's position and heading bits: a trajectory fingerprint.
    pub fn pose_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for r in &self.robots {
            for v in [r.pos.x, r.pos.y, r.dir.x, r.dir.y] {
                for b in v.to_bits().to_le_bytes() {
                    h ^= u64::from(b);
                    h = h.wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        h
    }
}

/// The control phase for one robot: its controller steps on its readings (the onboard brain
/// unchanged); the command acts at the next step.
#[cfg_attr(feature = "profile-stages", inline(never))]
#[cfg_attr(not(feature = "profile-stages"), inline(always))]
pub(crate) fn control_step(r: &mut Robot, now: u32, cfg: &Config) {
    let out = r.controller.step(now, &r.raw, r.advice, cfg, &mut r.rng);
    r.command = out.motor;
    r.payload = out.payload;
    r.output = Some(out);
}
