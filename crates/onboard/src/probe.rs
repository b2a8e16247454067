//! The probe: the brain behind a byte mailbox, for the differential test and the cycle counts.
//!
//! The same function, [`Probe::run`], is compiled twice: into the `teachbots-probe` AVR image,
//! where the simulator harness writes a command into the mailbox and reads the answer back,
//! and into the harness itself on the host. The differential test feeds both the same
//! commands and compares every answer byte for byte, so any difference between the brain on
//! x86-64 and on the AVR (integer widths, `usize` of 16 bits, code generation) shows.
//!
//! Commands (first byte), all numbers big-endian:
//!
//! | byte | command | then | answer |
//! |---|---|---|---|
//! | 1 | reset | chaser id, target id, seed u32, config byte (below) | — |
//! | 2 | load tables | 84-byte image (chaser both tables; the target takes the avoid part) | — |
//! | 3 | set modes | chaser mode byte, target mode byte | — |
//! | 4 | chaser step | now u32, advice (0..=3 or 0xFF), readings (below) | [`OUTPUT_LEN`] bytes |
//! | 5 | target step | now u32, readings | [`OUTPUT_LEN`] bytes |
//! | 6 | read tables | — | chaser's 84-byte image, then the target's 48 avoid bytes |
//! | 7 | the chaser program's step | now u32, advice, robot readings (below) | [`OUTPUT_LEN`] bytes |
//! | 8 | the target program's step | now u32, 4 distance bytes, heard payload | [`OUTPUT_LEN`] bytes |
//! | 9 | the chaser program's step as a `tones` build runs it | as 7 | [`OUTPUT_LEN`] bytes |
//!
//! Commands 4 and 5 run the brains with the configuration of the reset (generic code, any
//! configuration: the `teachbots-probe` image); 7 and 8 run exactly what the robot programs
//! run each tick (`brains::Brain::step` with `cal::CONFIG`, folded into the code, and the
//! firmware's own conversion of ADC counts and a heard payload into IR channels: the
//! `teachbots-probe-robot` image). 9 is 7 with the tone detectors: the same brain step with
//! `cal::TONES_CONFIG` (what `cal::CONFIG` is in a `tones` build) on the tone detectors' bits
//! and averaged magnitude, converted by the firmware's `inputs` as that build converts them
//! (the robot readings' tone bits, ignored by 7). An image answers nothing to the other
//! image's steps.
//!
//! Robot readings: 4 distance bytes, the two 10-bit magnitudes (u16), the tone detectors
//! fired (bits 0–2), then the heard payload as the IR mailbox holds it (flag, from, captive;
//! `ir`).
//!
//! Readings: 4 distance bytes, channel count (0..=[`CHANNELS`]; more are ignored), then per
//! channel carrier, 3 strengths (u32), payload flag (0/1), from, captive. The brains get them
//! as the robot program gives them, through `step_from` (distances and a slice of channels;
//! `step` with a whole `Raw` is the same code behind a wrapper).
//!
//! Config byte: bit 0 = tone model (else the receiver pair), bit 1 = plain-cap follow rule,
//! bit 2 = roulette in test mode, bit 3 = plain ±1 follow reward, bit 4 = no capture,
//! bit 5 = no hysteresis.

use crate::brains::Brain;
use crate::cal;
use crate::inputs::{self, Readings};
use crate::ir;
use teachbots_brain::{
    Behaviour, ChaserBrain, Config, DEFAULT_CONFIG, FollowAction, FollowReward, FollowRule,
    IrChannel, Levels, Mode, Output, Payload, QTable, Selection, SensorModel, TargetBrain, ToneCal,
    XorShift32,
};

/// Whether this is a `tones` build (its robot steps use the tone detectors).
const TONES_BUILD: bool = cfg!(feature = "tones");

/// Bytes of a step's answer.
pub const OUTPUT_LEN: usize = 16;
/// The most IR channels a step command carries (the robot program hears one carrier; the
/// simulator's robots hear up to 8, and the brain's code is the same for any number).
pub const CHANNELS: usize = 4;
/// The largest command: a chaser step with [`CHANNELS`] channels, or a table load.
pub const MAX_COMMAND: usize = {
    let step = 1 + 4 + 1 + 5 + CHANNELS * 16;
    let load = 1 + 84;
    if step > load { step } else { load }
};
/// The largest answer (read tables).
pub const MAX_ANSWER: usize = 84 + 48;

/// The tone calibration of the probe's tone model (that of `scenarios/follow-training.toml`).
pub const PROBE_TONES: ToneCal = ToneCal {
    detect: Levels::new(8000, 7000),
    close: Levels::new(250_000, 200_000),
    far: Levels::new(50_000, 60_000),
};

/// The configuration a config byte stands for.
pub fn config(b: u8) -> Config {
    let mut c = DEFAULT_CONFIG;
    if b & 1 != 0 {
        c.sense.model = SensorModel::Tones(PROBE_TONES);
    }
    if b & 2 != 0 {
        c.follow_rule = FollowRule::PlainCap;
    }
    if b & 4 != 0 {
        c.test_selection = Selection::Roulette;
    }
    if b & 8 != 0 {
        c.follow_reward = FollowReward::Plain;
    }
    if b & 16 != 0 {
        c.capture_hold_ms = 0;
    }
    if b & 32 != 0 {
        let s = &mut c.sense;
        s.proximity = s.proximity.without_hysteresis();
        s.angle = s.angle.without_hysteresis();
        s.too_close = s.too_close.without_hysteresis();
        s.too_far = s.too_far.without_hysteresis();
    }
    c
}

/// Reads a command.
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn u8(&mut self) -> u8 {
        let v = self.b.get(self.at).copied().unwrap_or(0);
        self.at = self.at.saturating_add(1);
        v
    }
    fn u32(&mut self) -> u32 {
        u32::from_be_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn u16(&mut self) -> u16 {
        u16::from_be_bytes([self.u8(), self.u8()])
    }
    /// Robot readings (the buttons are the robot program's business, not the brain's).
    fn readings(&mut self) -> Readings {
        Readings {
            distance: [self.u8(), self.u8(), self.u8(), self.u8()],
            magnitude: [self.u16(), self.u16()],
            tones: self.u8(),
            buttons: 0,
        }
    }
    /// A heard payload as the IR mailbox holds it.
    fn payload(&mut self) -> Option<Payload> {
        ir::heard([self.u8(), self.u8(), self.u8()])
    }
    fn mode(&mut self) -> Mode {
        let m = self.u8();
        Mode {
            learn_avoid: m & 1 != 0,
            learn_follow: m & 2 != 0,
        }
    }
    /// Read the readings into `r` (in place: kept in the probe's state, not on the stack).
    fn readings_into(&mut self, r: &mut Heard) {
        for d in r.distance.iter_mut() {
            *d = self.u8();
        }
        let n = usize::from(self.u8()).min(CHANNELS);
        for ch in r.channels.iter_mut().take(n) {
            let carrier = self.u8();
            let strength = [self.u32(), self.u32(), self.u32()];
            let has = self.u8() != 0;
            let (from, captive) = (self.u8(), self.u8());
            *ch = IrChannel {
                carrier,
                strength,
                payload: has.then_some(Payload { from, captive }),
            };
        }
        r.len = n as u8;
    }
}

/// Writes an answer.
struct Out<'a> {
    b: &'a mut [u8],
    len: usize,
}

impl Out<'_> {
    fn u8(&mut self, v: u8) {
        if let Some(s) = self.b.get_mut(self.len) {
            *s = v;
            self.len = self.len.saturating_add(1);
        }
    }
    fn output(&mut self, o: &Output, extra: [u8; 4]) {
        self.u8(o.motor.left as u8);
        self.u8(o.motor.right as u8);
        self.u8(o.lights.0);
        self.u8(o.payload.from);
        self.u8(o.payload.captive);
        self.u8(match o.report.behaviour {
            Behaviour::Avoid => 0,
            Behaviour::Follow => 1,
            Behaviour::Captured => 2,
        });
        self.u8(o.report.state);
        self.u8(o.report.action);
        self.u8(u8::from(o.report.advised));
        self.u8(u8::from(o.report.reward.is_some()));
        self.u8(o.report.reward.unwrap_or(0) as u8);
        self.u8(o.report.captured.unwrap_or(0xFF));
        for e in extra {
            self.u8(e);
        }
    }
}

/// The readings of one step: the distances and the channels heard.
struct Heard {
    distance: [u8; 4],
    channels: [IrChannel; CHANNELS],
    len: u8,
}

impl Heard {
    fn channels(&self) -> &[IrChannel] {
        self.channels.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

const NO_CHANNEL: IrChannel = IrChannel {
    carrier: teachbots_brain::NO_ID,
    strength: [0; 3],
    payload: None,
};

/// The probe's state: a chaser, a target, their random generator and configuration, and the
/// readings of the step being run.
pub struct Probe {
    chaser: ChaserBrain,
    target: TargetBrain,
    rng: XorShift32,
    cfg: Config,
    heard: Heard,
}

/// The chaser's step, out of line as in the robot program (`robot::brain_step`): the step's
/// locals get a frame of their own, so the cycles counted are those of the brain's code.
#[inline(never)]
fn chaser_step(
    brain: &mut ChaserBrain,
    now: u32,
    heard: &Heard,
    advice: Option<FollowAction>,
    cfg: &Config,
    rng: &mut XorShift32,
) -> Output {
    brain.step_from(now, &heard.distance, heard.channels(), advice, cfg, rng)
}

/// The target's step, out of line (see [`chaser_step`]).
#[inline(never)]
fn target_step(
    brain: &mut TargetBrain,
    now: u32,
    heard: &Heard,
    cfg: &Config,
    rng: &mut XorShift32,
) -> Output {
    brain.step_from(now, &heard.distance, heard.channels(), cfg, rng)
}

impl Default for Probe {
    fn default() -> Self {
        Self::new()
    }
}

impl Probe {
    /// A probe with zero tables and the default configuration.
    pub const fn new() -> Self {
        Self {
            chaser: ChaserBrain::new(0, QTable::zeroed(), QTable::zeroed()),
            target: TargetBrain::new(4, QTable::zeroed()),
            rng: XorShift32::new(1),
            cfg: DEFAULT_CONFIG,
            heard: Heard {
                distance: [0; 4],
                channels: [NO_CHANNEL; CHANNELS],
                len: 0,
            },
        }
    }

    /// Command 1. Out of line, as is [`load`](Self::load): the new brains and configuration
    /// are built in a frame of their own, not in one under every brain step.
    #[inline(never)]
    fn reset(&mut self, c: &mut Cursor<'_>) {
        let (cid, tid, seed) = (c.u8(), c.u8(), c.u32());
        self.cfg = config(c.u8());
        self.chaser = ChaserBrain::new(cid, QTable::zeroed(), QTable::zeroed());
        self.target = TargetBrain::new(tid, QTable::zeroed());
        self.rng = XorShift32::new(seed);
    }

    /// Command 2: the image straight into both brains (values above `Q_MAX` clamped).
    #[inline(never)]
    fn load(&mut self, img: &[u8]) {
        let byte = |i: usize| img.get(i).copied().unwrap_or(0);
        self.target.load_table_with(byte);
        self.chaser.load_tables_with(byte);
    }

    /// Run one command as the image `ROBOT` (true: the robot programs' steps, 7 and 8; false:
    /// the generic steps, 4 and 5); the answer's length (written to `out`).
    pub fn run<const ROBOT: bool>(&mut self, cmd: &[u8], out: &mut [u8]) -> usize {
        self.run_marked::<ROBOT>(cmd, out, |_| {})
    }

    /// [`run`](Self::run), calling `mark(2)` just before a brain step and `mark(1)` just
    /// after it (the AVR image sets its status byte, so the harness counts the step's cycles).
    pub fn run_marked<const ROBOT: bool>(
        &mut self,
        cmd: &[u8],
        out: &mut [u8],
        mark: impl Fn(u8),
    ) -> usize {
        let mut c = Cursor { b: cmd, at: 1 };
        let mut o = Out { b: out, len: 0 };
        match cmd.first().copied().unwrap_or(0) {
            1 => self.reset(&mut c),
            2 => self.load(cmd.get(1..).unwrap_or(&[])),
            3 => {
                self.chaser.mode = c.mode();
                self.target.mode = c.mode();
            }
            // 7: the chaser program's step as this build runs it; 9: as a `tones` build runs
            // it. An AVR image answers the one its build is (a `tones` image both), so the
            // other's configuration is never compiled into it (it would take SRAM); the host
            // build answers both.
            k @ (7 | 9) if ROBOT && (k == 7 || TONES_BUILD || !cfg!(target_arch = "avr")) => {
                let now = c.u32();
                let advice = FollowAction::from_index(usize::from(c.u8()));
                let r = c.readings();
                let payload = c.payload();
                let out = if k == 7 || TONES_BUILD {
                    let heard = inputs::heard(<ChaserBrain as Brain>::sense(&r), payload);
                    mark(2);
                    let out = Brain::step(
                        &mut self.chaser,
                        &mut self.rng,
                        now,
                        &r.distance,
                        heard.as_slice(),
                        advice,
                    );
                    mark(1);
                    out
                } else {
                    let model = cal::TONES_CONFIG.sense.model;
                    let heard = inputs::heard(inputs::target_channel(&r, &model), payload);
                    crate::brains::chaser_step_tones(
                        &mut self.chaser,
                        &mut self.rng,
                        now,
                        &r.distance,
                        heard.as_slice(),
                        advice,
                    )
                };
                let ch = &self.chaser;
                let known = ch.known_captured().to_be_bytes();
                o.output(&out, [known[0], known[1], ch.locked(), ch.captive()]);
            }
            8 if ROBOT => {
                let now = c.u32();
                let distance = [c.u8(), c.u8(), c.u8(), c.u8()];
                let heard = inputs::heard(None, c.payload());
                mark(2);
                let out = Brain::step(
                    &mut self.target,
                    &mut self.rng,
                    now,
                    &distance,
                    heard.as_slice(),
                    None,
                );
                mark(1);
                o.output(&out, [self.target.captured_by(), 0, 0, 0]);
            }
            4 if !ROBOT => {
                let now = c.u32();
                let advice = FollowAction::from_index(usize::from(c.u8()));
                c.readings_into(&mut self.heard);
                mark(2);
                let r = chaser_step(
                    &mut self.chaser,
                    now,
                    &self.heard,
                    advice,
                    &self.cfg,
                    &mut self.rng,
                );
                mark(1);
                let ch = &self.chaser;
                let known = ch.known_captured().to_be_bytes();
                o.output(&r, [known[0], known[1], ch.locked(), ch.captive()]);
            }
            5 if !ROBOT => {
                let now = c.u32();
                c.readings_into(&mut self.heard);
                mark(2);
                let r = target_step(&mut self.target, now, &self.heard, &self.cfg, &mut self.rng);
                mark(1);
                o.output(&r, [self.target.captured_by(), 0, 0, 0]);
            }
            6 => {
                let ch = &self.chaser;
                let rows = ch.avoid_table().rows().iter().flatten();
                for &v in rows.chain(ch.follow_table().rows().iter().flatten()) {
                    o.u8(v);
                }
                for &v in self.target.avoid_table().rows().iter().flatten() {
                    o.u8(v);
                }
            }
            _ => {}
        }
        o.len
    }
}
