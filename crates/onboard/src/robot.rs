//! The robot, without its board: the brain (a chaser's or a target's, [`Brain`]), the
//! remote's buttons, the link protocol, the IR payload and the tables' EEPROM records. The
//! board reads the sensors into [`Readings`] and the IR mailbox ([`crate::ir`]), calls
//! [`Robot::control_step`] once per 32 ms tick and drives the wheels and lights from the
//! [`Output`] (and publishes its payload); it feeds received bytes to [`Robot::receive`] and
//! sends the replies it encodes; and it lets [`Robot::eeprom_work`] write a byte now and then.
//!
//! The protocol (`crates/link/PROTOCOL.md`) is answered here, for the AVR image and for
//! `teachbots emulate` alike (which runs this code on the host, `teachbots-chip`): a mode,
//! advice or table write received while step `k` is the latest takes effect in step `k + 1`
//! and is acknowledged with `k`.

use teachbots_brain::Q_MAX;
use teachbots_brain::{
    Behaviour, FollowAction, IrChannel, Lights, Mode, MotorCommand, NO_ID, Output, Payload, Report,
    XorShift32,
};
use teachbots_link::wire::{
    ErrorCode, NONE, PROTOCOL_VERSION, StateReport, TABLE_IMAGE_LEN, TableImage, TableSource, ty,
};

use crate::brains::Brain;
use crate::cal;
use crate::inputs::{self, Debounce, Readings, button};
use crate::link::{self, Incoming, Link};
use crate::store::{self, Eeprom, Saver};

/// The tables a robot starts with when its EEPROM holds none: all zero (it learns from
/// scratch, as in the paper).
pub const DEFAULT_TABLES: TableImage = TableImage {
    avoid: [[0; 3]; 16],
    follow: [[0; 4]; 9],
};

const fn idle_output(id: u8) -> Output {
    Output {
        motor: MotorCommand { left: 0, right: 0 },
        lights: Lights(0),
        payload: Payload {
            from: id,
            captive: NO_ID,
        },
        report: Report {
            behaviour: Behaviour::Avoid,
            state: 0,
            action: 0,
            advised: false,
            reward: None,
            captured: None,
        },
    }
}

/// The whole robot's state (what lives in SRAM besides the link buffers).
#[derive(Clone, Debug)]
pub struct Robot<B> {
    brain: B,
    rng: XorShift32,
    /// The number of the latest control step (`u32::MAX` before the first): kept as the
    /// latest rather than as the count run, so that the step number the link and the
    /// mailbox report needs no subtraction (smaller code on the 8-bit chip).
    latest: u32,
    advice: Option<FollowAction>,
    /// How long the link's advice still drives: 0 until replaced (no hold time); else one
    /// more than the steps it still drives (1: it has expired). A countdown in 16 bits
    /// instead of the last step's number in 32 (smaller code on the 8-bit chip; a hold of at
    /// most 65,535 ms is at most 2,048 steps).
    advice_left: u16,
    buttons: Debounce,
    last: Output,
    tables: TableSource,
    saver: Saver,
    /// Steps until the next periodic save while learning.
    save_in: u16,
    /// The tables changed since the last save.
    dirty: bool,
}

impl<B: Brain> Default for Robot<B> {
    fn default() -> Self {
        Self::new()
    }
}

impl<B: Brain> Robot<B> {
    /// The robot at power-on, before [`restore`](Self::restore): zero tables, test mode.
    pub const fn new() -> Self {
        Self {
            brain: B::NEW,
            rng: XorShift32::new(cal::RNG_SEED ^ B::ID as u32),
            latest: u32::MAX,
            advice: None,
            advice_left: 0,
            buttons: Debounce::new(),
            last: idle_output(B::ID),
            tables: TableSource::Blank,
            saver: Saver::new(None),
            save_in: cal::SAVE_EVERY_STEPS,
            dirty: false,
        }
    }

    /// Make a robot whose bytes are all zero (the program's static, in `.bss`: no image of it
    /// in flash) the robot at power-on, [`new`](Self::new), apart from the tables' source and
    /// the saver, which [`restore`](Self::restore) sets: only what is not zero is written.
    // Inline: one caller, before the main loop (4 B smaller than a call).
    #[inline(always)]
    pub fn power_on_from_zero(&mut self) {
        self.brain.power_on_from_zero();
        self.rng = XorShift32::new(cal::RNG_SEED ^ B::ID as u32);
        self.latest = u32::MAX;
        self.advice = None;
        // Folded at compile time: nothing to write for ID 0.
        if B::ID != 0 {
            self.last.payload.from = B::ID;
        }
        self.last.payload.captive = NO_ID;
        self.save_in = cal::SAVE_EVERY_STEPS;
    }

    /// Load the tables from EEPROM (or keep the defaults and say why), at power-on: on a robot
    /// just made by [`new`](Self::new) or [`power_on_from_zero`](Self::power_on_from_zero),
    /// whose tables are the defaults. The record's table
    /// image goes through the link's buffer (free at power-on), and from there into the
    /// brain as a table write-in does: one copy of the loading code on the 8 KiB chip.
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn restore(&mut self, e: &mut impl Eeprom, link: &mut Link) {
        let a = store::read_record(e, 0, link.scratch());
        let b = store::read_record(e, store::SLOT_B, link.scratch());
        // Record B is in the buffer now.
        let (src, loaded) = store::choose(a, b);
        if let Some((base, _)) = loaded {
            if base == 0 {
                let _ = store::read_record(e, 0, link.scratch());
            }
            self.load_from(link);
        }
        // Else the defaults, all zero: the tables of a robot at power-on (`new`, or
        // `power_on_from_zero`) already.
        self.tables = src;
        // The saver of a robot at power-on is `Saver::new(None)`.
        self.saver.set_loaded(loaded);
    }

    /// The tables from a table image in the link's buffer (a write-in's payload): one copy
    /// of the loading code for power-on and write-ins.
    #[inline(never)]
    fn load_from(&mut self, link: &Link) {
        self.brain.load_with(|i| link.arg(i));
    }

    /// The brain.
    pub const fn brain(&self) -> &B {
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

    fn learning(&self) -> bool {
        let m = self.brain.mode();
        m.learn_avoid || m.learn_follow
    }

    fn set_mode(&mut self, m: Mode) {
        let was_learning = self.learning();
        self.brain.set_mode(m);
        if was_learning && m == Mode::TEST {
            self.request_save();
        }
    }

    fn request_save(&mut self) {
        self.dirty = false;
        self.save_in = cal::SAVE_EVERY_STEPS;
        self.saver.start();
    }

    /// One control step: buttons, advice, the brain, from the readings and the IR payload
    /// heard since the last step (if any). The board drives wheels and lights from the
    /// output and transmits its payload.
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn control_step(&mut self, r: &Readings, payload: Option<Payload>) -> &Output {
        let (held, pressed) = self.buttons.feed(r.buttons);
        if pressed & button::LEARN != 0 {
            self.set_mode(B::LEARN);
        } else if pressed & button::TEST != 0 {
            self.set_mode(Mode::TEST);
        }
        match self.advice_left {
            0 => {}
            1 => {
                self.advice = None;
                self.advice_left = 0;
            }
            n => self.advice_left = n.wrapping_sub(1),
        }
        // A button held on the remote is the teacher's advice; else the link's advice.
        let advice = inputs::held_action(held).or(self.advice);
        // One channel, not a whole 8-channel `Raw`: the robot's receivers hear one carrier.
        let mut ch = IrChannel {
            carrier: NO_ID,
            strength: [0; 3],
            payload: None,
        };
        let n = inputs::hear(&mut ch, |s| B::hears(r, s), payload);
        let heard = core::slice::from_ref(&ch).get(..n).unwrap_or(&[]);
        // This step's number (the steps run before it).
        let k = self.latest.wrapping_add(1);
        let now_ms = k.wrapping_mul(cal::STEP_MS);
        // Straight into `last` (no output staged and copied).
        self.last = self
            .brain
            .step(&mut self.rng, now_ms, &r.distance, heard, advice);
        // A reward means a table update (which may have left the value as it was).
        self.dirty |= self.last.report.reward.is_some();
        if self.learning() {
            self.save_in = self.save_in.saturating_sub(1);
            if self.save_in == 0 && self.dirty {
                self.request_save();
            } else if self.save_in == 0 {
                self.save_in = cal::SAVE_EVERY_STEPS;
            }
        }
        self.latest = k;
        &self.last
    }

    /// The number of the latest control step.
    pub const fn step_number(&self) -> u32 {
        self.latest
    }

    /// The state report of the latest step.
    pub fn report(&self) -> StateReport {
        let r = self.last.report;
        StateReport {
            step: self.step_number(),
            mode: self.brain.mode(),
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

    /// The step report mailbox of the latest step ([`crate::report`]).
    pub fn report_mailbox(&self) -> [u8; crate::report::LEN] {
        let mut b = [0; crate::report::LEN];
        self.report_with(|i, v| {
            if let Some(x) = b.get_mut(i) {
                *x = v;
            }
        });
        b
    }

    /// [`report_mailbox`](Self::report_mailbox), byte `i` handed to `put(i, byte)`.
    #[inline(always)]
    pub fn report_with(&self, put: impl FnMut(usize, u8)) {
        // Addresses are what the data space sees (16 bits on the AVR; the host's are cut).
        let at = |p: *const u8| p as usize as u16;
        crate::report::encode_with(
            self.brain.mode(),
            &self.last.report,
            at(self.brain.avoid_rows().as_ptr().cast()),
            at(self.brain.follow_rows().as_ptr().cast()),
            put,
        );
    }

    /// Feed one received byte; at the end of a request (or of an intact frame that must be
    /// refused), the reply's COBS bytes to send between two delimiters. The request is read
    /// in the link's buffer and the reply encoded into it ([`Link`]), so the robot keeps no
    /// frame in RAM; push no byte until the reply has gone. The replies are those of the
    /// codec's robot side (`Receiver::push_request`, `Request::parse`, `Receiver::encode`),
    /// byte for byte.
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn receive<'r>(&mut self, link: &'r mut Link, byte: u8) -> Option<&'r [u8]> {
        let f = link.take(byte)?;
        let answer = self.obey(link, &f);
        let [s0, s1, s2, s3] = self.step_number().to_be_bytes();
        let mode = mode_byte(self.brain.mode());
        let (r, last) = (self.last.report, &self.last);
        let tables = self.tables as u8;
        let (a, fo) = (
            self.brain.avoid_rows().as_flattened(),
            self.brain.follow_rows().as_flattened(),
        );
        // The payload straight into its place (the request's fields were read by `obey`).
        let [
            p0,
            p1,
            p2,
            p3,
            p4,
            p5,
            p6,
            p7,
            p8,
            p9,
            p10,
            p11,
            p12,
            p13,
            ..,
        ] = link.payload_mut()?;
        let (t, n) = match answer {
            Answer::Ack => {
                (*p0, *p1, *p2, *p3, *p4) = (f.ty, s0, s1, s2, s3);
                (ty::ACK, 5)
            }
            Answer::Hello => {
                (*p0, *p1, *p2, *p3) = (PROTOCOL_VERSION, B::ID, mode, 16);
                (*p4, *p5, *p6) = (9, Q_MAX, tables);
                (ty::HELLO_REPLY, 7)
            }
            Answer::State => {
                (*p0, *p1, *p2, *p3, *p4) = (s0, s1, s2, s3, mode);
                (*p5, *p6, *p7) = (r.behaviour as u8, r.state, r.action);
                *p8 = u8::from(r.advised) | u8::from(r.reward.is_some()) << 1;
                (*p9, *p10) = (r.reward.unwrap_or(0) as u8, r.captured.unwrap_or(NONE));
                (*p11, *p12, *p13) = (last.lights.0, last.motor.left as u8, last.motor.right as u8);
                (ty::STATE, 14)
            }
            Answer::Tables => {
                let p = link.payload_mut()?;
                let (pa, pf) = p.split_at_mut(a.len());
                pa.copy_from_slice(a);
                pf.copy_from_slice(fo);
                (ty::TABLES, TABLE_IMAGE_LEN as u8)
            }
            Answer::Error(code, detail) => {
                (*p0, *p1) = (code as u8, detail);
                (ty::ERROR, 2)
            }
        };
        Some(link.send(t, f.seq, n))
    }

    /// Obey an intact frame (its fields checked as `Request::parse` checks them); what to
    /// answer.
    #[inline(never)]
    fn obey(&mut self, link: &Link, f: &Incoming) -> Answer {
        if let Some((code, detail)) = link::check_type(f) {
            return Answer::Error(code, detail);
        }
        let a0 = link.arg(0);
        match f.ty {
            ty::HELLO if a0 != PROTOCOL_VERSION => {
                Answer::Error(ErrorCode::BadVersion, PROTOCOL_VERSION)
            }
            ty::HELLO => Answer::Hello,
            ty::SET_MODE if a0 > 0b11 => Answer::Error(ErrorCode::BadValue, 0),
            ty::SET_MODE => {
                self.set_mode(Mode {
                    learn_avoid: a0 & 1 != 0,
                    learn_follow: a0 & 2 != 0,
                });
                Answer::Ack
            }
            ty::ADVISE => {
                let action = match a0 {
                    NONE => None,
                    _ => match FollowAction::from_index(usize::from(a0)) {
                        Some(a) => Some(a),
                        None => return Answer::Error(ErrorCode::BadValue, 0),
                    },
                };
                let hold_ms = u16::from_be_bytes([link.arg(1), link.arg(2)]);
                self.advice = action;
                // The advice drives the steps from `steps` on, for ceil(hold / 32) steps.
                // (hold > 0, so ceil(hold / 32) = (hold − 1) / 32 + 1; one more counts down
                // to the step where it expires.)
                const _: () = assert!(cal::STEP_MS == 32);
                self.advice_left = match hold_ms {
                    0 => 0,
                    h => (h.wrapping_sub(1) >> 5).wrapping_add(2),
                };
                Answer::Ack
            }
            ty::GET_STATE => Answer::State,
            ty::READ_TABLES => Answer::Tables,
            ty::JUMPED => {
                self.brain.interrupt();
                Answer::Ack
            }
            ty::WRITE_TABLES => match link.first_above_q_max(TABLE_IMAGE_LEN) {
                Some(at) => Answer::Error(ErrorCode::BadValue, at),
                None => {
                    // From the link's buffer into the brain.
                    self.load_from(link);
                    self.request_save();
                    Answer::Ack
                }
            },
            // The reply types (their lengths fit): a robot takes only requests.
            t => Answer::Error(ErrorCode::NotARequest, t),
        }
    }

    /// Let a save in progress write its next byte (call it often; it returns at once while
    /// the EEPROM is busy).
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn eeprom_work(&mut self, e: &mut impl Eeprom) {
        if self.saver.busy() {
            let (a, f) = (
                self.brain.avoid_rows().as_flattened(),
                self.brain.follow_rows().as_flattened(),
            );
            self.saver.work(e, |i| table_byte(a, f, i));
        }
    }
}

/// What a request is answered with.
enum Answer {
    Ack,
    Hello,
    State,
    Tables,
    Error(ErrorCode, u8),
}

fn mode_byte(m: Mode) -> u8 {
    u8::from(m.learn_avoid) | u8::from(m.learn_follow) << 1
}

/// Byte `i` of two tables in wire order (avoid 16×3, then follow 9×4).
fn table_byte(avoid: &[u8], follow: &[u8], i: usize) -> u8 {
    match i.checked_sub(avoid.len()) {
        None => avoid.get(i).copied().unwrap_or(0),
        Some(j) => follow.get(j).copied().unwrap_or(0),
    }
}

#[cfg(test)]
mod tests;
