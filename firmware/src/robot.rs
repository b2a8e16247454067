//! The robot, without its board: the brain, the remote's buttons, the link protocol and the
//! tables' EEPROM records. The board reads the sensors into [`Readings`], calls
//! [`Robot::control_step`] once per 32 ms tick and drives the wheels and lights from the
//! [`Output`]; it feeds received bytes to [`Robot::receive`] and sends the replies it encodes;
//! and it lets [`Robot::eeprom_work`] write a byte now and then.
//!
//! The protocol is answered as `teachbots emulate` answers it (`crates/link/src/emu.rs`): a
//! mode, advice or table write received while step `k` is the latest takes effect in step
//! `k + 1` and is acknowledged with `k`.

use teachbots_brain::{
    Behaviour, ChaserBrain, FollowAction, Lights, Mode, MotorCommand, Output, Payload, QTable,
    Report, XorShift32,
};
use teachbots_link::wire::{
    ErrorCode, Frame, Message, PROTOCOL_VERSION, Receiver, RobotInfo, StateReport, TableImage,
    TableSource,
};

use crate::cal;
use crate::inputs::{self, Debounce, Readings, button};
use crate::store::{self, Eeprom, Saver};

/// Learning mode as the remote's learn button and `teachbots robot mode learn` set it.
pub const LEARN: Mode = Mode {
    learn_avoid: false,
    learn_follow: true,
};

/// The tables a robot starts with when its EEPROM holds none: all zero (it learns from
/// scratch, as in the paper).
pub const DEFAULT_TABLES: TableImage = TableImage {
    avoid: [[0; 3]; 16],
    follow: [[0; 4]; 9],
};

const IDLE_OUTPUT: Output = Output {
    motor: MotorCommand { left: 0, right: 0 },
    lights: Lights(0),
    payload: Payload {
        from: cal::ROBOT_ID,
        captive: teachbots_brain::NO_ID,
    },
    report: Report {
        behaviour: Behaviour::Avoid,
        state: 0,
        action: 0,
        advised: false,
        reward: None,
        captured: None,
    },
};

/// The whole robot's state (what lives in SRAM besides the link buffers).
pub struct Robot {
    brain: ChaserBrain,
    rng: XorShift32,
    /// Control steps run; the latest is `steps - 1`.
    steps: u32,
    advice: Option<FollowAction>,
    /// The last step the link's advice drives (None: until replaced).
    advice_until: Option<u32>,
    buttons: Debounce,
    last: Output,
    tables: TableSource,
    saver: Saver,
    /// Steps until the next periodic save while learning.
    save_in: u32,
    /// The tables changed since the last save.
    dirty: bool,
}

impl Robot {
    /// The robot at power-on, before [`restore`](Self::restore): zero tables, test mode.
    pub const fn new() -> Self {
        Self {
            brain: ChaserBrain::new(cal::ROBOT_ID, QTable::zeroed(), QTable::zeroed()),
            rng: XorShift32::new(cal::RNG_SEED ^ cal::ROBOT_ID as u32),
            steps: 0,
            advice: None,
            advice_until: None,
            buttons: Debounce::new(),
            last: IDLE_OUTPUT,
            tables: TableSource::Blank,
            saver: Saver::new(None),
            save_in: cal::SAVE_EVERY_STEPS,
            dirty: false,
        }
    }

    /// Load the tables from EEPROM (or keep the defaults and say why). `scratch` is any
    /// table image the caller can lend (the firmware lends its one frame's): the record is
    /// read into it.
    #[inline(never)]
    pub fn restore(&mut self, e: &mut impl Eeprom, scratch: &mut TableImage) {
        *scratch = DEFAULT_TABLES;
        let (src, loaded) = store::load_into(e, scratch);
        self.brain.load_tables(
            QTable::from_rows(scratch.avoid),
            QTable::from_rows(scratch.follow),
        );
        self.tables = src;
        self.saver = Saver::new(loaded);
    }

    /// The brain.
    pub const fn brain(&self) -> &ChaserBrain {
        &self.brain
    }

    /// Where the tables came from at power-on.
    pub const fn tables_source(&self) -> TableSource {
        self.tables
    }

    /// The latest control step's output.
    pub const fn last(&self) -> &Output {
        &self.last
    }

    /// Whether an EEPROM save is in progress.
    pub const fn saving(&self) -> bool {
        self.saver.busy()
    }

    fn set_mode(&mut self, m: Mode) {
        let was_learning = self.brain.mode.learn_avoid || self.brain.mode.learn_follow;
        self.brain.mode = m;
        if was_learning && m == Mode::TEST {
            self.request_save();
        }
    }

    fn request_save(&mut self) {
        self.dirty = false;
        self.save_in = cal::SAVE_EVERY_STEPS;
        self.saver.start();
    }

    /// One control step: buttons, advice, the brain. The board drives wheels and lights from
    /// the output.
    #[inline(never)]
    pub fn control_step(&mut self, r: &Readings) -> Output {
        let (held, pressed) = self.buttons.feed(r.buttons);
        if pressed & button::LEARN != 0 {
            self.set_mode(LEARN);
        } else if pressed & button::TEST != 0 {
            self.set_mode(Mode::TEST);
        }
        if let Some(until) = self.advice_until {
            if self.steps > until {
                self.advice = None;
                self.advice_until = None;
            }
        }
        // A button held on the remote is the teacher's advice; else the link's advice.
        let advice = inputs::held_action(held).or(self.advice);
        // One channel, not a whole 8-channel `Raw`: the robot hears one carrier.
        let target = inputs::target_channel(r, &cal::CONFIG.sense.model);
        let now_ms = self.steps.wrapping_mul(cal::STEP_MS);
        let out = brain_step(&mut self.brain, &mut self.rng, now_ms, r, &target, advice);
        // A reward means a table update (which may have left the value as it was).
        self.dirty |= out.report.reward.is_some();
        let learning = self.brain.mode.learn_avoid || self.brain.mode.learn_follow;
        if learning {
            self.save_in = self.save_in.saturating_sub(1);
            if self.save_in == 0 && self.dirty {
                self.request_save();
            } else if self.save_in == 0 {
                self.save_in = cal::SAVE_EVERY_STEPS;
            }
        }
        self.last = out;
        self.steps = self.steps.wrapping_add(1);
        out
    }

    /// The number of the latest control step.
    pub const fn step_number(&self) -> u32 {
        self.steps.wrapping_sub(1)
    }

    /// The state report of the latest step.
    pub fn report(&self) -> StateReport {
        let r = self.last.report;
        StateReport {
            step: self.step_number(),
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

    /// Answer one request (a reply type sent to the robot gets error not-a-request).
    pub fn handle(&mut self, frame: &Frame) -> Message {
        let mut f = *frame;
        self.answer(&mut f);
        f.msg
    }

    /// Replace the request in `f` with its answer (the tables are copied straight into the
    /// reply: no 84-byte temporary on the stack).
    #[inline(never)]
    pub fn answer(&mut self, f: &mut Frame) {
        let ty = f.msg.ty();
        let ack = Message::Ack {
            of: ty,
            step: self.step_number(),
        };
        // Each arm writes its reply straight into the frame (a whole `Message` as a value
        // would be 86 bytes on the stack).
        match &f.msg {
            Message::Hello { version } if *version != PROTOCOL_VERSION => {
                f.msg = Message::Error {
                    code: ErrorCode::BadVersion,
                    detail: PROTOCOL_VERSION,
                };
            }
            Message::Hello { .. } => {
                f.msg = Message::HelloReply(RobotInfo {
                    version: PROTOCOL_VERSION,
                    robot_id: self.brain.id(),
                    mode: self.brain.mode,
                    tables: self.tables,
                });
            }
            Message::SetMode(m) => {
                let m = *m;
                self.set_mode(m);
                f.msg = ack;
            }
            Message::Advise { action, hold_ms } => {
                let (action, hold_ms) = (*action, *hold_ms);
                self.advice = action;
                // The advice drives the steps from `steps` on, for ceil(hold / 32) steps.
                self.advice_until = (hold_ms > 0).then(|| {
                    let n = u32::from(hold_ms).div_ceil(cal::STEP_MS);
                    self.steps.wrapping_add(n.saturating_sub(1))
                });
                f.msg = ack;
            }
            Message::GetState => f.msg = Message::State(self.report()),
            Message::ReadTables => {
                f.msg = Message::Tables(TableImage::EMPTY);
                if let Message::Tables(img) = &mut f.msg {
                    img.avoid = *self.brain.avoid_table().rows();
                    img.follow = *self.brain.follow_table().rows();
                }
            }
            Message::WriteTables(img) => {
                self.brain
                    .load_tables(QTable::from_rows(img.avoid), QTable::from_rows(img.follow));
                self.request_save();
                f.msg = ack;
            }
            _ => {
                f.msg = Message::Error {
                    code: ErrorCode::NotARequest,
                    detail: ty,
                };
            }
        }
    }

    /// Feed one received byte; true when it completed a request (or an intact frame that
    /// must be refused) and `frame` holds the reply to send (`Receiver::encode_reply`).
    /// `frame` is the one frame the robot keeps in RAM: the request is decoded into it and
    /// answered in place.
    #[inline(never)]
    pub fn receive(&mut self, rx: &mut Receiver, byte: u8, frame: &mut Frame) -> bool {
        match rx.push_into(byte, frame) {
            Some(Ok(())) => {
                self.answer(frame);
                true
            }
            Some(Err(e)) => match (e.reply(), rx.refused_seq()) {
                // Intact but refused: say why. Corrupt: drop it; the host retries.
                (Some((code, detail)), Some(seq)) => {
                    *frame = Frame::new(seq, Message::Error { code, detail });
                    true
                }
                _ => false,
            },
            None => false,
        }
    }

    /// Let a save in progress write its next byte (call it often; it returns at once while
    /// the EEPROM is busy).
    #[inline(never)]
    pub fn eeprom_work(&mut self, e: &mut impl Eeprom) {
        if self.saver.busy() {
            let brain = &self.brain;
            self.saver.work(e, |i| table_byte(brain, i));
        }
    }
}

/// The brain's step, out of line: on the AVR a stack frame over 63 bytes makes every access
/// to it several instructions long, so the brain's locals get a frame of their own.
#[inline(never)]
fn brain_step(
    brain: &mut ChaserBrain,
    rng: &mut XorShift32,
    now_ms: u32,
    r: &Readings,
    target: &Option<teachbots_brain::IrChannel>,
    advice: Option<FollowAction>,
) -> Output {
    brain.step_from(
        now_ms,
        &r.distance,
        target.as_slice(),
        advice,
        &cal::CONFIG,
        rng,
    )
}

/// Byte `i` of the brain's tables in wire order (avoid 16×3, then follow 9×4).
pub fn table_byte(brain: &ChaserBrain, i: usize) -> u8 {
    let (a, f) = (
        brain.avoid_table().rows().as_flattened(),
        brain.follow_table().rows().as_flattened(),
    );
    match i.checked_sub(a.len()) {
        None => a.get(i).copied().unwrap_or(0),
        Some(j) => f.get(j).copied().unwrap_or(0),
    }
}
