//! The firmware emulator: the robot's brain, the same code, behind the serial protocol.
//!
//! What a real chaser's firmware does, step for step: every 32 ms control step it senses,
//! runs [`ChaserBrain::step`] and drives its wheels; between steps it answers frames from the
//! serial line. The body is behind the small [`Body`] trait (sense → [`Raw`], act ←
//! [`MotorCommand`], advance one control step), so the same emulator runs on the simulator's
//! world or on the stand-in [`OrbitArena`] body.
//!
//! Timing: a request is answered as soon as it is read. Advice received while step `k` is the
//! latest drives step `k + 1`, so it acts within one control step; its [`Message::Ack`] carries
//! `k`, and the state report of the step it drove carries `k + 1`.

use std::io::{self, ErrorKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::SerialPort;
use teachbots_brain::{
    ChaserBrain, Config, FollowAction, IrChannel, MotorCommand, Output, Payload, Raw, XorShift32,
};

use crate::wire::{
    ErrorCode, Frame, Message, PROTOCOL_VERSION, Receiver, RobotInfo, StateReport, TableImage,
    TableSource,
};

/// The control step, in ms (Webots' default basic time step, as in the paper).
pub const STEP_MS: u32 = 32;

/// A robot body: what the brain senses and what its wheels do.
pub trait Body {
    /// The sensor readings now.
    fn sense(&mut self) -> Raw;
    /// Set the wheel speeds (−100..=100 % each).
    fn act(&mut self, motor: MotorCommand);
    /// Advance the world by one control step ([`STEP_MS`]).
    fn advance(&mut self);
    /// A one-line description (shown by `teachbots emulate`).
    fn describe(&self) -> String;
}

/// The emulated robot: brain, random generator, configuration, body and the advice held.
#[derive(Clone, Debug)]
pub struct Emulator<B> {
    brain: ChaserBrain,
    rng: XorShift32,
    cfg: Config,
    body: B,
    /// Control steps run; the latest is `steps - 1`.
    steps: u32,
    advice: Option<FollowAction>,
    /// The last step the advice drives (None: until replaced).
    advice_until: Option<u32>,
    last: Output,
    last_step: u32,
    trace: Option<Vec<StateReport>>,
}

/// The body of firmware that lives in a simulated world's robot (`teachbots emulate`): the
/// world senses and acts, and steps the firmware in the robot's controller slot through
/// [`Emulator::firmware_step`]; there is no second brain.
#[derive(Clone, Copy, Debug, Default)]
pub struct WorldSlot;

impl Emulator<WorldSlot> {
    /// Firmware for a world's robot: nothing runs until the world steps it.
    pub fn in_world(brain: ChaserBrain, cfg: Config, seed: u32) -> Self {
        Self::unstepped(brain, cfg, seed, WorldSlot)
    }
}

impl<B: Body> Emulator<B> {
    /// An emulator; it runs its first control step at once, so there is always a report.
    pub fn new(brain: ChaserBrain, cfg: Config, seed: u32, body: B) -> Self {
        let mut e = Self::unstepped(brain, cfg, seed, body);
        e.control_step();
        e
    }

    /// One control step: sense, decide (the brain), act, advance the world.
    pub fn control_step(&mut self) {
        let raw = self.body.sense();
        let now_ms = self.steps.wrapping_mul(STEP_MS);
        let out = self.firmware_step(now_ms, &raw, None);
        self.body.act(out.motor);
        self.body.advance();
    }

    /// Run in real time × `speed` on a serial port (the robot's end of a pty), answering
    /// requests, until `stop` is set or `max_steps` steps have run.
    pub fn serve(
        &mut self,
        port: &mut dyn SerialPort,
        speed: f64,
        stop: &AtomicBool,
        max_steps: Option<u32>,
    ) -> io::Result<()> {
        serve(self, port, speed, stop, max_steps)
    }
}

impl<B: Body> SerialRobot for Emulator<B> {
    fn control_step(&mut self) {
        Emulator::control_step(self);
    }
    fn receive(&mut self, rx: &mut Receiver, bytes: &[u8], out: &mut Vec<u8>) {
        Emulator::receive(self, rx, bytes, out);
    }
}

/// What [`serve`] runs: something that takes a 32 ms control step (the firmware and the body
/// it lives in) and answers the bytes of the serial line.
pub trait SerialRobot {
    /// One control step of the robot and its world.
    fn control_step(&mut self);
    /// Feed received bytes; the replies to send, encoded, are appended to `out`.
    fn receive(&mut self, rx: &mut Receiver, bytes: &[u8], out: &mut Vec<u8>);
    /// Bytes the robot sent by itself since the last call (a simulated chip's UART sends
    /// while it runs its control step), appended to `out`.
    fn sent(&mut self, _out: &mut Vec<u8>) {}
}

impl<B> Emulator<B> {
    fn unstepped(brain: ChaserBrain, cfg: Config, seed: u32, body: B) -> Self {
        Self {
            brain,
            rng: XorShift32::new(seed),
            cfg,
            body,
            steps: 0,
            advice: None,
            advice_until: None,
            last: Output {
                motor: MotorCommand::default(),
                lights: teachbots_brain::Lights(0),
                payload: Payload::plain(0),
                report: teachbots_brain::Report {
                    behaviour: teachbots_brain::Behaviour::Avoid,
                    state: 0,
                    action: 0,
                    advised: false,
                    reward: None,
                    captured: None,
                },
            },
            last_step: 0,
            trace: None,
        }
    }

    /// Record the report of every step, the latest one and all from now on (for tests and
    /// logs).
    pub fn record(&mut self) {
        let r = self.report();
        self.trace.get_or_insert_with(Vec::new).push(r);
    }

    /// The reports recorded since [`record`](Self::record), one per step.
    pub fn recorded(&self) -> &[StateReport] {
        self.trace.as_deref().unwrap_or(&[])
    }

    /// The brain.
    pub fn brain(&self) -> &ChaserBrain {
        &self.brain
    }

    /// The body.
    pub fn body(&self) -> &B {
        &self.body
    }

    /// The number of the latest control step.
    pub fn step_number(&self) -> u32 {
        self.last_step
    }

    /// The advice in force for the next step.
    fn current_advice(&mut self) -> Option<FollowAction> {
        if let Some(until) = self.advice_until {
            if self.steps > until {
                self.advice = None;
                self.advice_until = None;
            }
        }
        self.advice
    }

    /// The firmware's half of a control step: the brain decides on `raw` at `now_ms` with
    /// the advice received over the link (or, when none is in force, `world_advice`: a
    /// teacher's button given to the world's robot). The body then acts on the output.
    pub fn firmware_step(
        &mut self,
        now_ms: u32,
        raw: &Raw,
        world_advice: Option<FollowAction>,
    ) -> Output {
        let advice = self.current_advice().or(world_advice);
        let out = self
            .brain
            .step(now_ms, raw, advice, &self.cfg, &mut self.rng);
        self.last = out;
        self.last_step = self.steps;
        self.steps = self.steps.wrapping_add(1);
        if self.trace.is_some() {
            let r = self.report();
            if let Some(t) = self.trace.as_mut() {
                t.push(r);
            }
        }
        out
    }

    /// The brain, mutably (a world's slot resets its episode and sets its tables).
    pub fn brain_mut(&mut self) -> &mut ChaserBrain {
        &mut self.brain
    }

    /// The report of the latest step.
    pub fn report(&self) -> StateReport {
        let r = self.last.report;
        StateReport {
            step: self.last_step,
            mode: self.brain.mode,
            behaviour: r.behaviour,
            state: r.state,
            action: r.action,
            advised: r.advised,
            reward: r.reward,
            captured: r.captured,
            lights: self.last.lights,
            motor: self.last.motor,
        }
    }

    /// Answer one decoded frame (a reply type sent to the robot gets error not-a-request).
    pub fn handle(&mut self, frame: Frame) -> Frame {
        let ack = |of: u8, step: u32| Message::Ack { of, step };
        let ty = frame.msg.ty();
        let reply = match frame.msg {
            Message::Hello { version } if version != PROTOCOL_VERSION => Message::Error {
                code: ErrorCode::BadVersion,
                detail: PROTOCOL_VERSION,
            },
            Message::Hello { .. } => Message::HelloReply(RobotInfo {
                version: PROTOCOL_VERSION,
                robot_id: self.brain.id(),
                mode: self.brain.mode,
                tables: TableSource::NotStored,
            }),
            Message::SetMode(m) => {
                self.brain.mode = m;
                ack(ty, self.last_step)
            }
            Message::Advise { action, hold_ms } => {
                self.advice = action;
                // The advice drives the steps from `steps` on, for ceil(hold / 32) steps.
                self.advice_until = (hold_ms > 0).then(|| {
                    let n = u32::from(hold_ms).div_ceil(STEP_MS);
                    self.steps.wrapping_add(n.saturating_sub(1))
                });
                ack(ty, self.last_step)
            }
            Message::GetState => Message::State(self.report()),
            Message::ReadTables => Message::Tables(TableImage::of(
                self.brain.avoid_table(),
                self.brain.follow_table(),
            )),
            Message::WriteTables(img) => {
                let (a, f) = img.tables();
                self.brain.load_tables(a, f);
                ack(ty, self.last_step)
            }
            _ => Message::Error {
                code: ErrorCode::NotARequest,
                detail: ty,
            },
        };
        Frame::new(frame.seq, reply)
    }

    /// Feed received bytes; the replies to send, encoded, are appended to `out`.
    pub fn receive(&mut self, rx: &mut Receiver, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            match rx.push(b) {
                Some(Ok(f)) => out.extend_from_slice(self.handle(f).encode().as_bytes()),
                Some(Err(e)) => {
                    // Intact but refused: say why. Corrupt: drop it; the host retries.
                    if let (Some((code, detail)), Some(seq)) = (e.reply(), rx.refused_seq()) {
                        let f = Frame::new(seq, Message::Error { code, detail });
                        out.extend_from_slice(f.encode().as_bytes());
                    }
                }
                None => {}
            }
        }
    }
}

/// Run `robot` in real time × `speed` on a serial port (the robot's end of a pty), answering
/// requests, until `stop` is set or `max_steps` steps have run.
pub fn serve(
    robot: &mut dyn SerialRobot,
    port: &mut dyn SerialPort,
    speed: f64,
    stop: &AtomicBool,
    max_steps: Option<u32>,
) -> io::Result<()> {
    if !(speed.is_finite() && (0.001..=1000.0).contains(&speed)) {
        return Err(io::Error::new(
            ErrorKind::InvalidInput,
            format!("speed {speed} is outside 0.001..=1000"),
        ));
    }
    let period = Duration::from_secs_f64(f64::from(STEP_MS) / 1000.0 / speed);
    let mut next = Instant::now() + period;
    let mut rx = Receiver::new();
    let mut buf = [0_u8; 256];
    let mut out = Vec::new();
    let mut run = 0_u32;
    while !stop.load(Ordering::Relaxed) && max_steps.is_none_or(|m| run < m) {
        let now = Instant::now();
        if now >= next {
            robot.control_step();
            robot.sent(&mut out);
            if !out.is_empty() {
                port.write_all(&out)?;
                out.clear();
            }
            run = run.saturating_add(1);
            next += period;
            // Fell far behind (suspended, overloaded): skip, do not race to catch up.
            if now > next + 4 * period {
                next = now + period;
            }
            continue;
        }
        let wait = (next - now).clamp(Duration::from_micros(200), Duration::from_millis(5));
        port.set_timeout(wait)?;
        match port.read(&mut buf) {
            Ok(n) => {
                robot.receive(&mut rx, buf.get(..n).unwrap_or(&[]), &mut out);
                if !out.is_empty() {
                    port.write_all(&out)?;
                    out.clear();
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// **Stand-in body** (not the simulator): a kinematic chaser in a walled square arena with one
/// target that circles the middle at constant speed. It exists so the link can be tested end
/// to end before and without the simulator crate; it has no inertia, no noise and no sensor
/// occlusion. Its numbers (all here, in cm, s and %):
///
/// * arena 200 × 200; the chaser is a disc of radius 3.7, wheel base 5.3, 13 cm/s at 100 %;
/// * distance sensors at ±20° (front-left, front-right) and ±90° (left, right), reading
///   `255 · max(0, 1 − gap / 8 cm)` where `gap` is the clear distance to a wall along the ray;
/// * the target (carrier 4) circles (100, 100) at radius 40 cm, 4 cm/s; the chaser's two IR
///   receivers sit at ±3 cm on its left–right axis, hear the target within ±90° of its
///   heading and 150 cm, each with strength `K / L²` (`K = 2^26`, the brain's default
///   calibration).
#[derive(Clone, Debug)]
pub struct OrbitArena {
    /// Chaser position (cm) and heading (rad, 0 = +x, counter-clockwise).
    pub chaser: (f64, f64, f64),
    /// Target angle on its circle (rad).
    pub target_phase: f64,
    motor: MotorCommand,
}

impl Default for OrbitArena {
    fn default() -> Self {
        Self::new()
    }
}

const ARENA: f64 = 200.0;
const RADIUS: f64 = 3.7;
const WHEEL_BASE: f64 = 5.3;
const MAX_SPEED: f64 = 13.0;
const TARGET_CENTRE: (f64, f64) = (100.0, 100.0);
const TARGET_ORBIT: f64 = 40.0;
const TARGET_SPEED: f64 = 4.0;
/// The target's ID (= IR carrier), one of the brain's default target carriers.
pub const TARGET_ID: u8 = 4;

impl OrbitArena {
    /// The chaser at (100, 40) facing the target, which starts at the top of its circle,
    /// (100, 140), 100 cm away: "too far" until taught to close in.
    pub fn new() -> Self {
        Self {
            chaser: (100.0, 40.0, std::f64::consts::FRAC_PI_2),
            target_phase: std::f64::consts::FRAC_PI_2,
            motor: MotorCommand::default(),
        }
    }

    /// The target's position.
    pub fn target(&self) -> (f64, f64) {
        (
            TARGET_CENTRE.0 + TARGET_ORBIT * self.target_phase.cos(),
            TARGET_CENTRE.1 + TARGET_ORBIT * self.target_phase.sin(),
        )
    }

    /// The clear distance from the chaser's rim to a wall along `heading`.
    fn wall_gap(&self, heading: f64) -> f64 {
        let (x, y, _) = self.chaser;
        let (dx, dy) = (heading.cos(), heading.sin());
        let mut t = f64::INFINITY;
        if dx > 1e-9 {
            t = t.min((ARENA - x) / dx);
        } else if dx < -1e-9 {
            t = t.min(-x / dx);
        }
        if dy > 1e-9 {
            t = t.min((ARENA - y) / dy);
        } else if dy < -1e-9 {
            t = t.min(-y / dy);
        }
        (t - RADIUS).max(0.0)
    }
}

impl Body for OrbitArena {
    fn sense(&mut self) -> Raw {
        let (x, y, th) = self.chaser;
        let mut raw = Raw::default();
        let offsets = [20_f64, -20.0, 90.0, -90.0];
        for (d, off) in raw.distance.iter_mut().zip(offsets) {
            let gap = self.wall_gap(th + off.to_radians());
            *d = (255.0 * (1.0 - gap / 8.0).max(0.0)).round() as u8;
        }
        let (tx, ty) = self.target();
        let (rx, ry) = (tx - x, ty - y);
        let ahead = rx * th.cos() + ry * th.sin();
        if ahead > 0.0 && rx.hypot(ry) <= 150.0 {
            // Receiver 1 on the left (+90° from the heading), receiver 2 on the right.
            let (lx, ly) = (-th.sin(), th.cos());
            let strength = |side: f64| {
                let (px, py) = (x + side * 3.0 * lx, y + side * 3.0 * ly);
                let l2 = (tx - px).powi(2) + (ty - py).powi(2);
                (f64::from(1_u32 << 26) / l2.max(1.0)).round() as u32
            };
            let _ = raw.ir.push(IrChannel {
                carrier: TARGET_ID,
                strength: [strength(1.0), strength(-1.0), 0],
                payload: Some(Payload::plain(TARGET_ID)),
            });
        }
        raw
    }

    fn act(&mut self, motor: MotorCommand) {
        self.motor = motor;
    }

    fn advance(&mut self) {
        let dt = f64::from(STEP_MS) / 1000.0;
        let l = f64::from(self.motor.left) / 100.0 * MAX_SPEED;
        let r = f64::from(self.motor.right) / 100.0 * MAX_SPEED;
        let (x, y, th) = self.chaser;
        let v = (l + r) / 2.0;
        let w = (r - l) / WHEEL_BASE;
        let th2 = th + w * dt;
        let x2 = (x + v * dt * th.cos()).clamp(RADIUS, ARENA - RADIUS);
        let y2 = (y + v * dt * th.sin()).clamp(RADIUS, ARENA - RADIUS);
        self.chaser = (x2, y2, th2);
        self.target_phase += TARGET_SPEED / TARGET_ORBIT * dt;
    }

    fn describe(&self) -> String {
        "stand-in body (kinematic chaser, one target circling; not the simulator)".to_string()
    }
}
