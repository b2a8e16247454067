//! The world: robots, walls and obstacles, stepped in named phases.
//!
//! One control step (32 ms by default), as in Enki's step loop and ARGoS's control interface:
//!
//! 1. **act** — each robot's wheel targets are set from the command its brain returned in the
//!    previous step (a command computed at tick t acts at t+1, as in ARGoS);
//! 2. **physics** — `substeps` sub-steps of drive dynamics, kinematics and collisions;
//! 3. **sense** — distance rays and IR reception fill each robot's `teachbots_brain::Raw`;
//! 4. **control** — every brain steps, unchanged (each on its own state and readings, right
//!    after its robot's IR frame is built; captures are listed in robot index order).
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
//!
//! # IR
//! Every robot transmits omnidirectionally on its own carrier (its ID) the payload its brain
//! returned last. A receiver at `p` hears a transmitter at distance `L` with strength
//! `S = K/L² · (1 + noise·n)` (`K` from the brain's `LocatorCal`, so the brain's locator
//! `L² = K/S` inverts exactly this law), if the transmitter is within its aperture (half-angle
//! `ir.aperture_deg` around the receiver's facing) and the line of sight from the robot's
//! centre is not blocked by a wall, an obstacle or another robot. Receivers on the same
//! carrier add up (band-pass by carrier); a sum below `ir.floor` is 0 (not heard). A carrier
//! any receiver hears becomes one `IrChannel` with the payload of its strongest transmitter;
//! the 8 loudest are kept (ties to the lower carrier). Chasers carry the pair model (two
//! receivers at ±`half_sep` on the left–right axis facing forward, `strength = [left, right,
//! 0]`) or the tone model (three detectors on the rim facing `ir.tone_angles_deg`, each with the
//! half-angle `ir.tone_aperture_deg`, `[left, middle, right]`); targets carry
//! one omnidirectional receiver (`[S, 0, 0]`), enough to hear that they are captured.

use teachbots_brain::{
    AvoidTable, ChaserBrain, Config, FollowAction, FollowTable, IrChannel, IrFrame, Mode,
    MotorCommand, Output, Payload, Raw, SensorModel, TargetBrain, XorShift32,
};

use rayon::prelude::*;

use crate::geom::{self, Shape, Vec2};
use crate::grid::Grid;
use crate::pen::Trail;
use crate::rng::{Noise, derive};
use crate::scenario::{Kind, Scenario};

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
}

/// A robot pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// x, cm.
    pub x: f64,
    /// y, cm.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

/// A capture event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capture {
    /// Simulated time, ms.
    pub time_ms: u64,
    /// Index of the chaser.
    pub chaser_index: usize,
    /// Chaser ID.
    pub chaser: u8,
    /// Target ID.
    pub target: u8,
    /// Where the chaser was.
    pub at: Vec2,
}

/// A robot's brain.
#[derive(Clone, Debug)]
pub enum Brain {
    /// A chaser's.
    Chaser(ChaserBrain),
    /// A target's.
    Target(TargetBrain),
}

#[derive(Clone, Copy, Debug, Default)]
struct Wheel {
    v: f64,
    a: f64,
}

/// One robot of the world.
#[derive(Clone, Debug)]
pub struct Robot {
    kind: Kind,
    id: u8,
    pos: Vec2,
    dir: Vec2,
    wheels: [Wheel; 2],
    slip: [f64; 2],
    /// Wheel targets of this control step, cm/s (from `command`, set in the act phase).
    target: [f64; 2],
    max_speed: f64,
    brain: Brain,
    rng: XorShift32,
    advice: Option<FollowAction>,
    manual: Option<MotorCommand>,
    command: MotorCommand,
    output: Option<Output>,
    raw: Raw,
    payload: Payload,
    contacts: u32,
    contact_steps: u32,
    touching: bool,
    touched: bool,
    trail: Trail,
}

impl Robot {
    /// Kind.
    pub fn kind(&self) -> Kind {
        self.kind
    }
    /// ID (= IR carrier).
    pub fn id(&self) -> u8 {
        self.id
    }
    /// Position, cm.
    pub fn position(&self) -> Vec2 {
        self.pos
    }
    /// Heading as a unit vector.
    pub fn heading_vec(&self) -> Vec2 {
        self.dir
    }
    /// Pose (heading through `libm::atan2`).
    pub fn pose(&self) -> Pose {
        Pose {
            x: self.pos.x,
            y: self.pos.y,
            heading: libm::atan2(self.dir.y, self.dir.x),
        }
    }
    /// Wheel ground speeds `[left, right]` before slip, cm/s.
    pub fn wheel_speeds(&self) -> [f64; 2] {
        [self.wheels[0].v, self.wheels[1].v]
    }
    /// Forward speed (mean of the wheels), cm/s.
    pub fn speed(&self) -> f64 {
        (self.wheels[0].v + self.wheels[1].v) * 0.5
    }
    /// The brain.
    pub fn brain(&self) -> &Brain {
        &self.brain
    }
    /// The chaser brain, if a chaser.
    pub fn chaser(&self) -> Option<&ChaserBrain> {
        match &self.brain {
            Brain::Chaser(b) => Some(b),
            Brain::Target(_) => None,
        }
    }
    /// The target brain, if a target.
    pub fn target(&self) -> Option<&TargetBrain> {
        match &self.brain {
            Brain::Target(b) => Some(b),
            Brain::Chaser(_) => None,
        }
    }
    /// Learning mode.
    pub fn mode(&self) -> Mode {
        match &self.brain {
            Brain::Chaser(b) => b.mode,
            Brain::Target(b) => b.mode,
        }
    }
    /// The avoidance table.
    pub fn avoid_table(&self) -> &AvoidTable {
        match &self.brain {
            Brain::Chaser(b) => b.avoid_table(),
            Brain::Target(b) => b.avoid_table(),
        }
    }
    /// The brain's output of the last control step (None before the first).
    pub fn output(&self) -> Option<&Output> {
        self.output.as_ref()
    }
    /// The raw readings given to the brain in the last control step.
    pub fn raw(&self) -> &Raw {
        &self.raw
    }
    /// The teacher's current advice.
    pub fn advice(&self) -> Option<FollowAction> {
        self.advice
    }
    /// Contacts started (steps at which the robot began touching something).
    pub fn contacts(&self) -> u32 {
        self.contacts
    }
    /// Steps spent touching something.
    pub fn contact_steps(&self) -> u32 {
        self.contact_steps
    }
    /// Whether it touched something in the last step.
    pub fn touching(&self) -> bool {
        self.touching
    }
    /// Its pen's trail.
    pub fn trail(&self) -> &Trail {
        &self.trail
    }
}

/// Parameters derived once from the scenario.
#[derive(Clone, Debug)]
struct Params {
    step_ms: u32,
    substeps: u32,
    dt: f64,
    wn2: f64,
    two_zeta_wn: f64,
    max_accel: f64,
    speed_noise: f64,
    radius: f64,
    wheel_base: f64,
    rays: Vec<[Vec2; 4]>,
    /// Each sensor's sector in the robot's frame: first ray, last ray, middle, and the
    /// half-planes that hold it whole (bit 0: ahead, x ≥ 0; bit 1: left, y ≥ 0; bit 2: right,
    /// y ≤ 0).
    sectors: [(Vec2, Vec2, Vec2, u8); 4],
    /// Each sensor's rays in the robot's frame: directions and starting points on the rim
    /// (16 slots, the first `rays` used).
    ray_frames: [([Vec2; 16], [Vec2; 16]); 4],
    ds_range: f64,
    ds_c: f64,
    ds_max: f64,
    ds_noise: f64,
    ir_k: f64,
    ir_floor: f64,
    ir_noise: f64,
    ir_range: f64,
    ir_cos_ap: f64,
    half_sep: f64,
    tones: Option<[Vec2; 3]>,
    tone_radius: f64,
    tone_cos_ap: f64,
    margin: f64,
}

/// Worlds with at least this many robots run their per-robot sense and control work on
/// rayon's thread pool (unless [`World::set_parallel`] forbids it). Each robot's readings and
/// brain step depend only on shared read-only state and write only its own robot, with the
/// same floating-point operations in the same order and its own noise stream, so the result
/// is bit-for-bit the serial one. Smaller worlds stay serial: there the thread hand-offs would
/// cost more than they save.
pub const PARALLEL_MIN_ROBOTS: usize = 128;

const PURPOSE_PLACE: u32 = 1;
const PURPOSE_NOISE: u32 = 2;
const PURPOSE_BRAIN: u32 = 3;

/// The simulated world.
#[derive(Clone, Debug)]
pub struct World {
    scenario: Scenario,
    cfg: Config,
    p: Params,
    statics: Vec<Shape>,
    /// Obstacle groups (their centres) for line of sight, in a grid of cells at least IR
    /// range plus the largest group radius.
    obst_grid: Grid,
    static_near: Grid,
    /// Each static shape's bounding box widened by more than ray reach.
    reach_boxes: Vec<(Vec2, Vec2)>,
    obstacles: Vec<Obstacle>,
    robots: Vec<Robot>,
    noise: Vec<Noise>,
    ir_grid: Grid,
    near_pairs: Vec<(u32, u32)>,
    near_static: Vec<(u32, u32)>,
    pos: Vec<Vec2>,
    /// Each robot's carrier and payload, compact (read for every IR link).
    tx: Vec<(u8, Payload)>,
    /// Per-robot results of the sense work, and per-chunk scratch buffers.
    found: Vec<Found>,
    scratches: Vec<Scratch>,
    /// Whether large worlds may use rayon's pool (see [`PARALLEL_MIN_ROBOTS`]).
    parallel: bool,
    steps: u64,
    trial: u32,
    captures: Vec<Capture>,
    bounds: (Vec2, Vec2),
}

/// The static shapes of a scenario: arena walls, extra walls, box edges, cylinders.
pub fn static_shapes(s: &Scenario) -> Vec<Shape> {
    let (w, h) = (s.world.width, s.world.height);
    let v = |x: f64, y: f64| Vec2::new(x, y);
    let mut out = vec![
        Shape::Segment {
            a: v(0.0, 0.0),
            b: v(w, 0.0),
        },
        Shape::Segment {
            a: v(w, 0.0),
            b: v(w, h),
        },
        Shape::Segment {
            a: v(w, h),
            b: v(0.0, h),
        },
        Shape::Segment {
            a: v(0.0, h),
            b: v(0.0, 0.0),
        },
    ];
    for wall in &s.world.wall {
        out.push(Shape::Segment {
            a: v(wall.from[0], wall.from[1]),
            b: v(wall.to[0], wall.to[1]),
        });
    }
    for b in &s.world.boxes {
        let c = box_corners(b.center, b.size, b.angle_deg);
        for i in 0..4 {
            out.push(Shape::Segment {
                a: c[i],
                b: c[(i + 1) % 4],
            });
        }
    }
    for c in &s.world.cylinder {
        out.push(Shape::Circle {
            c: v(c.center[0], c.center[1]),
            r: c.radius,
        });
    }
    out
}

/// A group of static shapes (a wall, a box's four edges, a cylinder) inside one circle.
#[derive(Clone, Copy, Debug)]
struct Obstacle {
    c: Vec2,
    r: f64,
    /// The bounding circle's box, widened by rounding (`c ∓ (r + 1e-6)`).
    lo: Vec2,
    hi: Vec2,
    first: u32,
    end: u32,
}

/// The obstacle groups of [`static_shapes`], in the same order, without the arena walls.
fn obstacle_groups(s: &Scenario, statics: &[Shape]) -> Vec<Obstacle> {
    let mut out = Vec::new();
    let mut k = 4;
    let mut push = |first: usize, n: usize, c: Vec2, r: f64| {
        let r = r + 1e-9;
        let m = r + 1e-6;
        out.push(Obstacle {
            c,
            r,
            lo: Vec2::new(c.x - m, c.y - m),
            hi: Vec2::new(c.x + m, c.y + m),
            first: first as u32,
            end: (first + n) as u32,
        });
    };
    for _ in &s.world.wall {
        if let Shape::Segment { a, b } = statics[k] {
            push(k, 1, (a + b) * 0.5, (b - a).len() * 0.5);
        }
        k += 1;
    }
    for b in &s.world.boxes {
        let half = Vec2::new(b.size[0], b.size[1]).len() * 0.5;
        push(k, 4, Vec2::new(b.center[0], b.center[1]), half);
        k += 4;
    }
    for c in &s.world.cylinder {
        push(k, 1, Vec2::new(c.center[0], c.center[1]), c.radius);
        k += 1;
    }
    out
}

/// The corners of a box, counter-clockwise.
pub fn box_corners(center: [f64; 2], size: [f64; 2], angle_deg: f64) -> [Vec2; 4] {
    let r = geom::unit(angle_deg.to_radians());
    let c = Vec2::new(center[0], center[1]);
    let (hx, hy) = (size[0] * 0.5, size[1] * 0.5);
    [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| c + Vec2::new(x, y).rotate(r))
}

fn params(s: &Scenario) -> Params {
    let ds = &s.sensors;
    let rays: Vec<[Vec2; 4]> = (0..ds.rays)
        .map(|k| {
            let off = if ds.rays == 1 {
                0.0
            } else {
                -ds.aperture_deg * 0.5 + ds.aperture_deg * f64::from(k) / f64::from(ds.rays - 1)
            };
            ds.angles_deg.map(|a| geom::unit((a + off).to_radians()))
        })
        .collect();
    let (k, half_sep) = (s.pair_cal.k, s.pair_cal.half_sep);
    let tones = match s.brain.sense.model {
        SensorModel::Pair(_) => None,
        SensorModel::Tones(_) => Some(s.ir.tone_angles_deg.map(|a| geom::unit(a.to_radians()))),
    };
    let ir_k = f64::from(k);
    let wn = 2.0 * core::f64::consts::PI * s.dynamics.natural_hz;
    let dt = f64::from(s.physics.control_step_ms) / 1000.0 / f64::from(s.physics.substeps);
    let sensor_dirs = ds.angles_deg.map(|a| geom::unit(a.to_radians()));
    let s_radius = s.body.radius;
    let sectors = core::array::from_fn(|s| {
        let (lo, hi) = (rays[0][s], rays[rays.len() - 1][s]);
        // The sector is the cone between its first and last ray (less than a half-turn), so it
        // lies in a half-plane through the centre if both its edges do.
        let holds = u8::from(lo.x >= 0.0 && hi.x >= 0.0)
            | u8::from(lo.y >= 0.0 && hi.y >= 0.0) << 1
            | u8::from(lo.y <= 0.0 && hi.y <= 0.0) << 2;
        (lo, hi, sensor_dirs[s], holds)
    });
    let ray_frames = core::array::from_fn(|s| {
        let (mut d, mut o) = ([Vec2::default(); 16], [Vec2::default(); 16]);
        for (k, ray) in rays.iter().enumerate() {
            d[k] = ray[s];
            o[k] = ray[s] * s_radius;
        }
        (d, o)
    });
    Params {
        sectors,
        ray_frames,
        step_ms: s.physics.control_step_ms,
        substeps: s.physics.substeps,
        dt,
        wn2: wn * wn,
        two_zeta_wn: 2.0 * s.dynamics.damping * wn,
        max_accel: s.dynamics.max_accel,
        speed_noise: s.dynamics.speed_noise,
        radius: s.body.radius,
        wheel_base: s.body.wheel_base,
        rays,
        ds_range: ds.range,
        ds_c: ds.scale,
        ds_max: ds.max_adc,
        ds_noise: ds.noise,
        ir_k,
        ir_floor: s.ir.floor,
        ir_noise: s.ir.noise,
        // The floor at the noise peak (+3.5 σ) sets the farthest anything can be heard.
        ir_range: (ir_k * (1.0 + 3.5 * s.ir.noise) / s.ir.floor).sqrt() + s.body.radius,
        ir_cos_ap: libm::cos(s.ir.aperture_deg.to_radians()),
        half_sep: f64::from(half_sep),
        tones,
        tone_radius: s.ir.tone_radius,
        tone_cos_ap: libm::cos(s.ir.tone_aperture_deg.to_radians()),
        margin: s.placement.margin,
    }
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
        // Obstacle centres in cells of IR range plus the largest radius: every obstacle that
        // can cut a line of sight from a point is in the 3×3 cells around it.
        let max_r = obstacles.iter().map(|o| o.r).fold(0.0, f64::max);
        let mut obst_grid = Grid::new(lo, hi, p.ir_range + max_r + 1.0);
        obst_grid.rebuild_points(obstacles.iter().map(|o| o.c));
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
            scenario: scenario.clone(),
            cfg: scenario.brain,
            ir_grid: Grid::new(lo, hi, p.ir_range.max(reach)),
            p,
            statics,
            obst_grid,
            static_near,
            reach_boxes,
            obstacles,
            robots,
            noise: Vec::new(),
            near_pairs: Vec::new(),
            near_static: Vec::new(),
            pos: Vec::new(),
            tx: Vec::new(),
            found: Vec::new(),
            scratches: Vec::new(),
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
                    slip: [1.0; 2],
                    target: [0.0; 2],
                    max_speed: r.max_speed.unwrap_or(s.dynamics.max_speed),
                    brain,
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
    /// stream is derived from `(seed, trial, robot index)`, so a trial can be re-run alone.
    pub fn reset_trial(&mut self, trial: u32) -> Result<(), SimError> {
        self.trial = trial;
        self.steps = 0;
        self.captures.clear();
        let seed = self.scenario.seed;
        self.noise = (0..self.robots.len())
            .map(|i| Noise::new(derive(seed, trial, i as u32, PURPOSE_NOISE)))
            .collect();
        let poses = self.placement(trial)?;
        for (i, (r, pose)) in self.robots.iter_mut().zip(poses).enumerate() {
            r.pos = Vec2::new(pose.x, pose.y);
            r.dir = geom::unit(pose.heading);
            r.wheels = [Wheel::default(); 2];
            r.slip = [1.0; 2];
            r.rng = XorShift32::new(derive(seed, trial, i as u32, PURPOSE_BRAIN) as u32);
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
            match &mut r.brain {
                Brain::Chaser(b) => b.reset_episode(),
                Brain::Target(b) => b.reset_episode(),
            }
        }
        self.sense();
        Ok(())
    }

    fn placement(&self, trial: u32) -> Result<Vec<Pose>, SimError> {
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
        let mut rng = Noise::new(derive(s.seed, trial, 0, PURPOSE_PLACE));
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
                let clear_static = self
                    .statics
                    .iter()
                    .all(|sh| (sh.closest(p) - p).len_sq() >= (r + m) * (r + m) && !inside(sh, p));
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

    /// One control step: act → physics sub-steps → sense → control. Returns how many captures
    /// happened in it (read them with [`captures`](Self::captures)).
    pub fn step(&mut self) -> usize {
        self.act();
        self.prepare_collisions();
        for _ in 0..self.p.substeps {
            self.physics_substep();
        }
        self.steps += 1;
        let t = self.time_ms();
        for r in &mut self.robots {
            let was = r.touching;
            r.touching = r.touched;
            if r.touched {
                r.contact_steps += 1;
                if !was {
                    r.contacts += 1;
                }
            }
            r.trail.push(t, r.pos);
        }
        // The brains step in the same pass as their robot's IR frame (phase 2 of `sense`).
        self.sense_then(true);
        self.control()
    }

    /// Step until `ms` of simulated time have passed.
    pub fn run_for_ms(&mut self, ms: u64) {
        let end = self.time_ms() + ms;
        while self.time_ms() < end {
            self.step();
        }
    }

    // ---- act --------------------------------------------------------------------------

    fn act(&mut self) {
        let sigma = self.p.speed_noise;
        for (r, noise) in self.robots.iter_mut().zip(&mut self.noise) {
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
    }

    // ---- physics ----------------------------------------------------------------------

    /// Cull collision candidates for the whole control step: robot pairs and robot–shape pairs
    /// that could touch within it (a robot moves well under 1 cm per step).
    fn prepare_collisions(&mut self) {
        // Nothing to do: the last sense phase listed the candidate pairs and shapes
        // (`near_pairs`, `near_static`) at these very positions, while gathering the
        // neighbours of its distance rays (whose reach is far larger).
    }

    fn physics_substep(&mut self) {
        let p = &self.p;
        let dt = p.dt;
        for r in &mut self.robots {
            let mut ground = [0.0; 2];
            for (k, g) in ground.iter_mut().enumerate() {
                let u = r.target[k];
                let w = &mut r.wheels[k];
                let jerk = p.wn2 * (u - w.v) - p.two_zeta_wn * w.a;
                w.a = (w.a + jerk * dt).clamp(-p.max_accel, p.max_accel);
                w.v += w.a * dt;
                // A wheel at rest decays towards 0 forever; flush it before the values turn
                // subnormal (which is slow on every CPU, and nothing physical).
                if u == 0.0 && w.v.abs() < 1e-9 && w.a.abs() < 1e-9 {
                    *w = Wheel::default();
                }
                *g = w.v * r.slip[k];
            }
            let lin = (ground[0] + ground[1]) * 0.5;
            let omega = (ground[1] - ground[0]) / p.wheel_base;
            let old = r.dir;
            r.dir = geom::turn_small(old, omega * dt);
            r.pos = r.pos + (old + r.dir) * (0.5 * lin * dt);
        }
        let rad = p.radius;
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

    // ---- sense ------------------------------------------------------------------------

    /// Whether this world runs its per-robot sense and control work on rayon's pool.
    fn parallel_now(&self) -> bool {
        self.parallel
            && self.robots.len() >= PARALLEL_MIN_ROBOTS
            && rayon::current_num_threads() > 1
    }

    fn sense(&mut self) {
        self.sense_then(false);
    }

    /// Sense; with `control`, also step each robot's brain right after its IR frame is built
    /// (it reads only its own readings; the transmitted payloads were copied to `tx` first).
    fn sense_then(&mut self, control: bool) {
        let now = self.time_ms() as u32;
        let cfg = self.cfg;
        // A compact copy of the positions: neighbour scans touch 16 bytes per robot, not a
        // whole `Robot` (this keeps 1 000-robot worlds in cache).
        self.pos.clear();
        self.pos.extend(self.robots.iter().map(|r| r.pos));
        self.tx.clear();
        self.tx
            .extend(self.robots.iter().map(|r| (r.id, r.payload)));
        self.ir_grid.rebuild_points(self.pos.iter().copied());
        let n = self.robots.len();
        let parallel = self.parallel_now();
        // Work is split into chunks of robots, each with its own scratch buffers; a robot's
        // readings depend only on the shared positions and its own noise stream, never on
        // the chunking, so serial and parallel runs give the same bits.
        let chunks = if parallel {
            rayon::current_num_threads() * 8
        } else {
            1
        };
        let cs = n.div_ceil(chunks).max(1);
        if self.scratches.len() < chunks {
            self.scratches.resize_with(chunks, Scratch::default);
        }
        if self.found.len() != n {
            self.found.resize_with(n, Found::default);
        }
        let World {
            p,
            statics,
            obstacles,
            obst_grid,
            static_near,
            reach_boxes,
            ir_grid,
            pos,
            tx,
            robots,
            noise,
            found,
            scratches,
            near_pairs,
            near_static,
            ..
        } = self;
        let ctx = SenseCtx {
            p,
            statics,
            obstacles,
            obst_grid,
            static_near,
            reach_boxes,
            ir_grid,
            pos,
            tx,
            found: &[],
        };
        // Phase 1: neighbours, IR links to higher-index robots, distance readings, collision
        // candidates for the next step.
        let near_phase =
            |c: usize, rs: &mut [Robot], ns: &mut [Noise], fs: &mut [Found], sc: &mut Scratch| {
                for (k, ((r, nz), f)) in rs.iter_mut().zip(ns).zip(fs).enumerate() {
                    r.raw.distance = ctx.near_and_distance(c * cs + k, r.pos, r.dir, nz, sc, f);
                }
            };
        if parallel {
            robots
                .par_chunks_mut(cs)
                .zip(noise.par_chunks_mut(cs))
                .zip(found.par_chunks_mut(cs))
                .zip(scratches.par_iter_mut())
                .enumerate()
                .for_each(|(c, (((rs, ns), fs), sc))| near_phase(c, rs, ns, fs, sc));
        } else {
            near_phase(0, robots, noise, found, &mut scratches[0]);
        }
        // Each robot's lower-index partners, ascending: its IR links are those, then its own
        // (higher ones, in scan order).
        for f in found.iter_mut() {
            f.lower.clear();
        }
        for i in 0..n {
            let (lo, hi) = found.split_at_mut(i + 1);
            for &j in &lo[i].links {
                hi[j as usize - i - 1].lower.push(i as u32);
            }
        }
        // Phase 2: IR frames.
        let ctx = SenseCtx {
            found: &found[..],
            ..ctx
        };
        let ir_phase = |c: usize, rs: &mut [Robot], ns: &mut [Noise], sc: &mut Scratch| {
            for (k, (r, nz)) in rs.iter_mut().zip(ns).enumerate() {
                ctx.ir_frame(c * cs + k, r, nz, sc);
                if control {
                    brain_step(r, now, &cfg);
                }
            }
        };
        if parallel {
            robots
                .par_chunks_mut(cs)
                .zip(noise.par_chunks_mut(cs))
                .zip(scratches.par_iter_mut())
                .enumerate()
                .for_each(|(c, ((rs, ns), sc))| ir_phase(c, rs, ns, sc));
        } else {
            ir_phase(0, robots, noise, &mut scratches[0]);
        }
        // Collision candidates in (robot, other) order.
        near_pairs.clear();
        near_static.clear();
        for (i, f) in found.iter().enumerate() {
            // Mostly none.
            if !f.pairs.is_empty() {
                near_pairs.extend(f.pairs.iter().map(|&j| (i as u32, j)));
            }
            if !f.statics.is_empty() {
                near_static.extend(f.statics.iter().map(|&k| (i as u32, k)));
            }
        }
    }
}

/// The read-only state every robot's sense work shares in one step.
#[derive(Clone, Copy)]
struct SenseCtx<'a> {
    p: &'a Params,
    statics: &'a [Shape],
    obstacles: &'a [Obstacle],
    obst_grid: &'a Grid,
    static_near: &'a Grid,
    reach_boxes: &'a [(Vec2, Vec2)],
    ir_grid: &'a Grid,
    pos: &'a [Vec2],
    tx: &'a [(u8, Payload)],
    /// Each robot's links (phase 2).
    found: &'a [Found],
}

/// Scratch buffers for the sense work of a run of robots (one per chunk).
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// The robots within IR range plus a radius: `(index, offset, squared distance)`, in scan
    /// order.
    near: Keep<(u32, Vec2, f64)>,
    /// Robots a distance ray can reach: `(index, offset, squared distance)`.
    ray_robots: Vec<(u32, Vec2, f64)>,
    /// The static shapes and robots a distance ray can reach.
    shapes: Vec<RayShape>,
    /// Obstacles that can cut a line of sight from the robot (large worlds).
    obst: Keep<u32>,
    /// IR sums by carrier, and the carriers heard (loudness, channel).
    ir_acc: [IrAcc; 16],
    ir_heard: [Heard; 16],
}

/// A shape a robot's distance rays may reach (a static or another robot), in the robot's frame
/// (x ahead, y to the left, origin at its centre): a segment `a → a + e`, or a circle of centre
/// `a` and radius `e.x`; and the sensors whose sector it may be in ([`sectors`]).
#[derive(Clone, Copy, Debug)]
struct RayShape {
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

/// `v` (relative to a robot heading `dir`) in the robot's frame: x ahead, y to the left.
fn to_robot(v: Vec2, dir: Vec2) -> Vec2 {
    Vec2::new(v.dot(dir), dir.cross(v))
}

/// A reused list filled without a branch per candidate: every candidate is written to the next
/// free slot, and the slot is kept only if the candidate passes.
#[derive(Clone, Debug, Default)]
struct Keep<T> {
    buf: Vec<T>,
    len: usize,
}

impl<T: Copy + Default> Keep<T> {
    /// Empty it, for at most `max` offers through the returned filler (which sets the length
    /// when dropped; its slice and count live in registers, not behind `self`).
    fn fill(&mut self, max: usize) -> Fill<'_, T> {
        if self.buf.len() < max {
            self.buf.resize(max, T::default());
        }
        Fill {
            buf: &mut self.buf[..max],
            n: 0,
            len: &mut self.len,
        }
    }
    fn as_slice(&self) -> &[T] {
        &self.buf[..self.len]
    }
}

/// Fills a [`Keep`].
struct Fill<'a, T> {
    buf: &'a mut [T],
    n: usize,
    len: &'a mut usize,
}

impl<T: Copy> Fill<'_, T> {
    /// Write `x`; keep it if `keep`.
    #[inline(always)]
    fn offer(&mut self, x: T, keep: bool) {
        self.buf[self.n] = x;
        self.n += usize::from(keep);
    }
}

impl<T> Drop for Fill<'_, T> {
    fn drop(&mut self) {
        *self.len = self.n;
    }
}

/// What one robot's sense work found besides its readings.
#[derive(Clone, Debug, Default)]
struct Found {
    /// Visible transmitters with a higher index, in scan order.
    links: Vec<u32>,
    /// Robots with a lower index that see this one, ascending.
    lower: Vec<u32>,
    /// Collision candidates for the next step: robots with a higher index (ascending) …
    pairs: Vec<u32>,
    /// … and static shapes.
    statics: Vec<u32>,
}

impl SenseCtx<'_> {
    /// Robot `i`'s neighbours, its IR links to higher-index robots and collision candidates
    /// (into `f`), and its distance readings.
    fn near_and_distance(
        &self,
        i: usize,
        pos: Vec2,
        dir: Vec2,
        noise: &mut Noise,
        sc: &mut Scratch,
        f: &mut Found,
    ) -> [u8; 4] {
        let p = self.p;
        let (radius, range) = (p.radius, p.ir_range);
        let reach = radius + p.ds_range;
        let ray_lim = (reach + radius) * (reach + radius);
        // Everything within IR range (plus a radius, for blockers), and within ray reach.
        let lim = ((range + radius) * (range + radius)).max(ray_lim);
        let range2 = range * range;
        let (rows, total) = self.ir_grid.around_rows(pos);
        let mut near = sc.near.fill(total);
        for row in rows {
            for &j in row {
                let v = self.pos[j as usize] - pos;
                let l2 = v.len_sq();
                // Branch-free: written, then kept only if it passes.
                near.offer((j, v, l2), (j as usize != i) & (l2 < lim));
            }
        }
        drop(near);
        // The robots a ray can reach (few, often none), from those kept, in scan order.
        sc.ray_robots.clear();
        for &e in sc.near.as_slice() {
            if e.2 < ray_lim {
                sc.ray_robots.push(e);
            }
        }
        self.links(i, pos, range2, sc, &mut f.links);
        self.distance_readings(i, pos, dir, noise, sc, f)
    }

    /// IR links from robot `i` to every higher-index robot within range with a clear line of
    /// sight (each pair is found once, from its lower index: sight is symmetric).
    fn links(&self, i: usize, pos: Vec2, range2: f64, sc: &mut Scratch, links: &mut Vec<u32>) {
        links.clear();
        let p = self.p;
        let rad2 = p.radius * p.radius;
        // Obstacles that can cut a segment from here of length ≤ range, listed on first need.
        let many = self.obstacles.len() > 16;
        let mut listed = false;
        let near = sc.near.as_slice();
        for &(j, w, l2) in near {
            // Candidates: higher index, within IR range.
            if !(j as usize > i && l2 <= range2) {
                continue;
            }
            // Other robots: a blocker's centre projects inside the segment, within r of it
            // (|v|²·l² − t² < r²·l², the squared distance from the line times l²).
            let by_robot = near.iter().any(|&(k, v, v2)| {
                let t = v.dot(w);
                // `&`, not `&&`: no branch per condition (they are cheap and unpredictable).
                (k != j) & (t > 0.0) & (t < l2) & (v2 * l2 - t * t < rad2 * l2)
            });
            if by_robot {
                continue;
            }
            let q = self.pos[j as usize];
            let bbox = (
                Vec2::new(pos.x.min(q.x), pos.y.min(q.y)),
                Vec2::new(pos.x.max(q.x), pos.y.max(q.y)),
            );
            let blocked = if many {
                if !listed {
                    self.obstacles_near(pos, &mut sc.obst);
                    listed = true;
                }
                sc.obst
                    .as_slice()
                    .iter()
                    .any(|&k| self.group_blocks(&self.obstacles[k as usize], pos, q, bbox))
            } else {
                self.obstacles
                    .iter()
                    .any(|o| self.group_blocks(o, pos, q, bbox))
            };
            if !blocked {
                links.push(j);
            }
        }
    }

    /// The obstacles whose bounding circle comes within IR range of `pos`: the only ones that
    /// can cut a line of sight from there (its closest point to the circle's centre is within
    /// `r` of it and within `range` of `pos`).
    fn obstacles_near(&self, pos: Vec2, out: &mut Keep<u32>) {
        let range = self.p.ir_range;
        let (rows, total) = self.obst_grid.around_rows(pos);
        let mut out = out.fill(total);
        for row in rows {
            for &k in row {
                let o = &self.obstacles[k as usize];
                let lim = range + o.r;
                out.offer(k, (o.c - pos).len_sq() < lim * lim);
            }
        }
    }

    /// Whether an obstacle group cuts the segment `p → q` (its bounding circle first). The
    /// arena walls are never tested: the arena is convex and robots are inside it.
    fn group_blocks(&self, o: &Obstacle, p: Vec2, q: Vec2, bbox: (Vec2, Vec2)) -> bool {
        // A circle clear of the segment's bounding box by more than rounding cannot meet it.
        let (lo, hi) = bbox;
        if (o.hi.x < lo.x) | (o.lo.x > hi.x) | (o.hi.y < lo.y) | (o.lo.y > hi.y) {
            return false;
        }
        geom::segment_hits_circle(p, q, o.c, o.r)
            && self.statics[o.first as usize..o.end as usize]
                .iter()
                .any(|s| s.blocks(p, q))
    }

    fn distance_readings(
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

    /// Sum what `N` receivers (position, facing and aperture cosine; no facing:
    /// omnidirectional) hear of the transmitters `links`, per carrier (IDs are 4 bits), into
    /// `acc`; returns which carriers were heard (bit per carrier).
    #[inline(always)]
    fn hear<const N: usize>(
        &self,
        links: [&[u32]; 2],
        rx: [(Vec2, Option<(Vec2, f64)>); N],
        noise: &mut Noise,
        acc: &mut [IrAcc; 16],
    ) -> u16 {
        let p = self.p;
        let mut seen: u16 = 0;
        for part in links {
            for &j in part {
                let (tx_pos, (tx_id, tx_payload)) = (self.pos[j as usize], self.tx[j as usize]);
                if tx_id as usize >= 16 {
                    continue;
                }
                let mut s = [0.0f64; 3];
                for (slot, &(rp, facing)) in s.iter_mut().zip(&rx) {
                    let v = tx_pos - rp;
                    let d2 = v.len_sq().max(1e-6);
                    if let Some((f, cos_ap)) = facing {
                        // Within the aperture: dot(v, f) ≥ cos(ap)·|v|, compared squared.
                        let dot = v.dot(f);
                        let c2 = cos_ap * cos_ap * d2;
                        let inside = if cos_ap >= 0.0 {
                            dot >= 0.0 && dot * dot >= c2
                        } else {
                            dot >= 0.0 || dot * dot <= c2
                        };
                        if !inside {
                            continue;
                        }
                    }
                    let n = if p.ir_noise > 0.0 {
                        1.0 + p.ir_noise * noise.normal()
                    } else {
                        1.0
                    };
                    *slot = (p.ir_k / d2 * n).max(0.0);
                }
                let best = s.iter().copied().fold(0.0, f64::max);
                let bit = 1u16 << tx_id;
                let e = &mut acc[usize::from(tx_id)];
                if seen & bit == 0 {
                    seen |= bit;
                    *e = IrAcc {
                        s: [0.0; 3],
                        best: -1.0,
                        payload: tx_payload,
                    };
                }
                for (acc_k, s_k) in e.s.iter_mut().zip(s) {
                    *acc_k += s_k;
                }
                if best > e.best {
                    e.best = best;
                    e.payload = tx_payload;
                }
            }
        }
        seen
    }

    /// Robot `i`'s IR frame, written into its readings.
    fn ir_frame(&self, i: usize, r: &mut Robot, noise: &mut Noise, sc: &mut Scratch) {
        let (pos, dir, kind) = (r.pos, r.dir, r.kind);
        let p = self.p;
        // Receivers: (position, facing) in the world; facing None = omnidirectional. Each
        // model gets its own copy of the link loop, unrolled over its receivers.
        let left = dir.perp();
        let f = &self.found[i];
        let links = [&f.lower[..], &f.links[..]];
        let acc = &mut sc.ir_acc;
        let mut seen = match (kind, p.tones) {
            (Kind::Target, _) => self.hear(links, [(pos, None)], noise, acc),
            (Kind::Chaser, None) => {
                let f = Some((dir, p.ir_cos_ap));
                let rx = [(pos + left * p.half_sep, f), (pos - left * p.half_sep, f)];
                self.hear(links, rx, noise, acc)
            }
            (Kind::Chaser, Some(t)) => {
                let rx = t.map(|f| {
                    let facing = f.rotate(dir);
                    (pos + facing * p.tone_radius, Some((facing, p.tone_cos_ap)))
                });
                self.hear(links, rx, noise, acc)
            }
        };
        // Loudest first, ties to the lower carrier: a total order, so the result is the same
        // whatever order the links came in. Kept sorted by insertion (a robot hears few
        // carriers), visited in carrier order.
        let heard = &mut sc.ir_heard;
        let mut nh = 0;
        while seen != 0 {
            let carrier = seen.trailing_zeros() as u8;
            seen &= seen - 1;
            let a = &acc[usize::from(carrier)];
            let q = a.s.map(|v| {
                if v >= p.ir_floor {
                    v.min(u32::MAX as f64) as u32
                } else {
                    0
                }
            });
            if q == [0; 3] {
                continue;
            }
            let strength = if kind == Kind::Target {
                [q[0], 0, 0]
            } else {
                q
            };
            let loud: u64 = strength.iter().map(|&v| u64::from(v)).sum();
            // Carriers come in ascending order: an equally loud one already listed is lower.
            let mut k = nh;
            while k > 0 && heard[k - 1].0 < loud {
                heard[k] = heard[k - 1];
                k -= 1;
            }
            heard[k] = Heard(
                loud,
                IrChannel {
                    carrier,
                    strength,
                    payload: Some(a.payload),
                },
            );
            nh += 1;
        }
        // Filled in place (a fresh frame, as if built anew).
        let frame = &mut r.raw.ir;
        *frame = IrFrame::new();
        for Heard(_, ch) in &heard[..nh] {
            if frame.push(*ch).is_err() {
                break;
            }
        }
    }
}

impl World {
    // ---- control ----------------------------------------------------------------------

    /// The control phase's captures (the brains stepped in `sense_then`), in robot index order.
    fn control(&mut self) -> usize {
        let now = self.time_ms() as u32;
        // Captures in robot index order.
        let mut new = 0;
        for (i, r) in self.robots.iter().enumerate() {
            if let Some(t) = r.output.as_ref().and_then(|o| o.report.captured) {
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
    /// Drive a robot by hand (its brain still runs, but its wheels take this command), or
    /// give the wheels back to the brain with None.
    pub fn set_manual(&mut self, i: usize, cmd: Option<MotorCommand>) -> Result<(), SimError> {
        self.robot_mut(i)?.manual = cmd;
        Ok(())
    }
    /// Set which tables learn.
    pub fn set_mode(&mut self, i: usize, mode: Mode) -> Result<(), SimError> {
        match &mut self.robot_mut(i)?.brain {
            Brain::Chaser(b) => b.mode = mode,
            Brain::Target(b) => b.mode = mode,
        }
        Ok(())
    }
    /// Replace a robot's tables (a target ignores `follow`).
    pub fn set_tables(
        &mut self,
        i: usize,
        avoid: AvoidTable,
        follow: Option<FollowTable>,
    ) -> Result<(), SimError> {
        match &mut self.robot_mut(i)?.brain {
            Brain::Chaser(b) => {
                let f = follow.unwrap_or(*b.follow_table());
                b.load_tables(avoid, f);
            }
            Brain::Target(b) => b.load_table(avoid),
        }
        Ok(())
    }
    /// Put a robot at a pose (tests, the teaching UI's drag and drop, the lab's training
    /// target); its wheels stop. The jump is no transition that any action caused, so every
    /// chaser's segment in progress ends unrewarded ([`ChaserBrain::interrupt`]).
    pub fn place(&mut self, i: usize, pose: Pose) -> Result<(), SimError> {
        let r = self.robot_mut(i)?;
        r.pos = Vec2::new(pose.x, pose.y);
        r.dir = geom::unit(pose.heading);
        r.wheels = [Wheel::default(); 2];
        r.trail.push(0, r.pos);
        for r in &mut self.robots {
            if let Brain::Chaser(c) = &mut r.brain {
                c.interrupt();
            }
        }
        self.sense();
        Ok(())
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

/// The control phase for one robot: its brain steps on its readings, unchanged; the command
/// acts at the next step.
fn brain_step(r: &mut Robot, now: u32, cfg: &Config) {
    let out = match &mut r.brain {
        Brain::Chaser(b) => b.step(now, &r.raw, r.advice, cfg, &mut r.rng),
        Brain::Target(b) => b.step(now, &r.raw, cfg, &mut r.rng),
    };
    r.command = out.motor;
    r.payload = out.payload;
    r.output = Some(out);
}

/// One carrier's sums while a robot's IR frame is built.
#[derive(Clone, Copy, Debug)]
struct IrAcc {
    s: [f64; 3],
    best: f64,
    payload: Payload,
}

impl Default for IrAcc {
    fn default() -> Self {
        Self {
            s: [0.0; 3],
            best: -1.0,
            payload: Payload::plain(0),
        }
    }
}

/// A carrier heard while a robot's IR frame is built: its loudness (sum of strengths), its
/// channel.
#[derive(Clone, Copy, Debug)]
struct Heard(u64, IrChannel);

impl Default for Heard {
    fn default() -> Self {
        Self(
            0,
            IrChannel {
                carrier: 0,
                strength: [0; 3],
                payload: None,
            },
        )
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

/// Whether `p` is inside a cylinder (segments have no inside).
fn inside(s: &Shape, p: Vec2) -> bool {
    match *s {
        Shape::Circle { c, r } => (p - c).len_sq() < r * r,
        Shape::Segment { .. } => false,
    }
}
