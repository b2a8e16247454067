//! The robot, without its board: the brain (a chaser's or a target's, [`Brain`]), the
//! remote's buttons, the link protocol, the IR payload and the tables' EEPROM records. The
//! board reads the sensors into [`Readings`] and the IR mailbox ([`crate::ir`]), calls
//! [`Robot::control_step`] once per 32 ms tick and drives the wheels and lights from the
//! [`Output`] (and publishes its payload); it feeds received bytes to [`Robot::receive`] and
//! sends the replies it encodes; and it lets [`Robot::eeprom_work`] write a byte now and then.
//!
//! The protocol is answered as `teachbots emulate` answers it (`crates/link/src/emu.rs`): a
//! mode, advice or table write received while step `k` is the latest takes effect in step
//! `k + 1` and is acknowledged with `k`.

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

    /// Load the tables from EEPROM (or keep the defaults and say why). The record's table
    /// image goes through the link's buffer (free at power-on), and from there into the
    /// brain as a table write-in does: one copy of the loading code on the 8 KiB chip.
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn restore(&mut self, e: &mut impl Eeprom, link: &mut Link) {
        let a = store::read_record(e, 0, link.scratch());
        let b = store::read_record(e, store::SLOT_B, link.scratch());
        // Record B is in the buffer now.
        let (src, loaded) = store::choose(a, b);
        match loaded {
            Some((0, _)) => {
                let _ = store::read_record(e, 0, link.scratch());
            }
            Some(_) => {}
            // The defaults (all zero).
            None => link.fill_args(TABLE_IMAGE_LEN, |i| store::image_byte(&DEFAULT_TABLES, i)),
        }
        self.load_from(link);
        self.tables = src;
        self.saver = Saver::new(loaded);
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
mod tests {
    use super::*;
    use crate::store::Saver;
    use teachbots_brain::{ChaserBrain, XorShift32};
    use teachbots_link::wire::{
        Frame, MAX_COBS, MAX_RAW, Message, Receiver, Reply, Request, RobotInfo, cobs_encode, crc16,
    };

    type Robot = super::Robot<ChaserBrain>;
    const LEARN: Mode = <ChaserBrain as Brain>::LEARN;

    /// An EEPROM in memory that finishes each write at once.
    struct Mem(Vec<u8>);

    impl Mem {
        fn clone_mem(&self) -> Self {
            Self(self.0.clone())
        }
    }

    impl Eeprom for Mem {
        fn read(&mut self, addr: u16) -> u8 {
            self.0[usize::from(addr)]
        }
        fn ready(&mut self) -> bool {
            true
        }
        fn write(&mut self, addr: u16, value: u8) {
            self.0[usize::from(addr)] = value;
        }
    }

    /// The COBS bytes the robot sends back for the bytes on the wire, if it replies.
    fn exchange(robot: &mut Robot, rx: &mut Link, wire: &[u8]) -> Option<Vec<u8>> {
        let mut reply = None;
        for &b in wire {
            if let Some(cobs) = robot.receive(rx, b) {
                assert!(reply.is_none(), "one reply per frame");
                reply = Some(cobs.to_vec());
            }
        }
        reply
    }

    /// Send a request; the reply must be exactly the frame of `want` (the codec's own
    /// encoding of the message, so no reply decoder is needed here).
    fn expect(robot: &mut Robot, rx: &mut Link, seq: u8, req: Message, want: Message) {
        let got = exchange(robot, rx, Frame::new(seq, req).encode().as_bytes());
        let want_wire = Frame::new(seq, want).encode();
        let w = want_wire.as_bytes();
        assert_eq!(
            got.as_deref(),
            Some(&w[1..w.len() - 1]),
            "{req:?} -> {want:?}"
        );
    }

    fn image(k: u8) -> TableImage {
        let mut img = DEFAULT_TABLES;
        let (a, f) = (img.avoid.as_flattened_mut(), img.follow.as_flattened_mut());
        for (i, v) in a.iter_mut().chain(f.iter_mut()).enumerate() {
            *v = ((i as u8).wrapping_mul(7).wrapping_add(k)) % 241;
        }
        img
    }

    #[test]
    fn every_request_is_answered_as_the_protocol_says() {
        let mut ee = Mem(vec![0xFF; 512]);
        let (mut robot, mut rx) = (Robot::new(), Link::new());
        robot.restore(&mut ee, &mut Link::new());
        let info = RobotInfo {
            version: PROTOCOL_VERSION,
            robot_id: cal::CHASER_ID,
            mode: Mode::TEST,
            tables: TableSource::Blank,
        };
        let (r, x) = (&mut robot, &mut rx);
        expect(
            r,
            x,
            1,
            Message::Hello { version: 1 },
            Message::HelloReply(info),
        );
        let bad_version = Message::Error {
            code: ErrorCode::BadVersion,
            detail: PROTOCOL_VERSION,
        };
        expect(r, x, 2, Message::Hello { version: 9 }, bad_version);
        // No control step has run yet: the latest step number is u32::MAX (step -1).
        let ack = |of| Message::Ack { of, step: u32::MAX };
        expect(r, x, 3, Message::SetMode(LEARN), ack(0x02));
        assert_eq!(r.brain().mode, LEARN);
        let img = image(5);
        expect(r, x, 4, Message::WriteTables(img), ack(0x06));
        assert!(r.saving(), "a write-in is saved");
        expect(r, x, 5, Message::ReadTables, Message::Tables(img));
        let state = Message::State(r.report());
        expect(r, x, 6, Message::GetState, state);
        let advise = Message::Advise {
            action: Some(FollowAction::Forward),
            hold_ms: 100,
        };
        expect(r, x, 7, advise, ack(0x03));
        // A reply type sent to the robot: refused, naming the type.
        let refused = Message::Error {
            code: ErrorCode::NotARequest,
            detail: 0x80,
        };
        expect(r, x, 8, Message::Ack { of: 1, step: 0 }, refused);
    }

    #[test]
    fn bad_values_are_refused_and_corrupt_frames_dropped() {
        let (mut robot, mut rx) = (Robot::new(), Link::new());
        // A table value above Q_MAX at payload offset 10: error bad-value, detail 10, and
        // the tables stay as they were.
        let mut raw = [0_u8; MAX_RAW];
        let n = Frame::new(8, Message::WriteTables(image(1))).to_raw(&mut raw);
        raw[3 + 10] = 250;
        let crc = crc16(&raw[..n - 2]);
        raw[n - 2..n].copy_from_slice(&crc.to_be_bytes());
        let mut cobs = [0_u8; MAX_COBS];
        let c = cobs_encode(&raw[..n], &mut cobs).unwrap();
        let mut bytes = vec![0];
        bytes.extend_from_slice(&cobs[..c]);
        bytes.push(0);
        let bad_value = Frame::new(
            8,
            Message::Error {
                code: ErrorCode::BadValue,
                detail: 10,
            },
        )
        .encode();
        let w = bad_value.as_bytes();
        assert_eq!(
            exchange(&mut robot, &mut rx, &bytes).as_deref(),
            Some(&w[1..w.len() - 1])
        );
        assert_eq!(robot.brain().avoid_table().rows(), &[[0; 3]; 16]);
        // A flipped bit: no reply (the host retries), and the next frame is answered.
        let mut flipped = Frame::new(9, Message::GetState)
            .encode()
            .as_bytes()
            .to_vec();
        flipped[3] ^= 0x10;
        assert_eq!(exchange(&mut robot, &mut rx, &flipped), None);
        let state = Message::State(robot.report());
        expect(&mut robot, &mut rx, 10, Message::GetState, state);
    }

    #[test]
    fn tables_saved_come_back_after_a_reset() {
        let mut ee = Mem(vec![0xFF; 512]);
        let (mut robot, mut rx) = (Robot::new(), Link::new());
        robot.restore(&mut ee, &mut Link::new());
        let img = image(9);
        let ack = Message::Ack {
            of: 0x06,
            step: u32::MAX,
        };
        expect(&mut robot, &mut rx, 1, Message::WriteTables(img), ack);
        while robot.saving() {
            robot.eeprom_work(&mut ee);
        }
        let mut again = Robot::new();
        again.restore(&mut ee, &mut Link::new());
        assert_eq!(again.tables_source(), TableSource::Restored);
        let b = again.brain();
        assert_eq!(TableImage::of(b.avoid_table(), b.follow_table()), img);
        // Both records damaged: the defaults, and hello says corrupt.
        ee.0[10] ^= 1;
        ee.0[usize::from(store::SLOT_B) + 10] ^= 1;
        let mut third = Robot::new();
        third.restore(&mut ee, &mut Link::new());
        assert_eq!(third.tables_source(), TableSource::Corrupt);
        assert_eq!(third.brain().follow_table().rows(), &[[0; 4]; 9]);
    }

    /// Power-on through the link's buffer ([`Robot::restore`]) loads what `store::load`
    /// finds, and says the same, for EEPROMs with records intact, damaged in one byte,
    /// erased, half erased and with values above Q_MAX, in either place and either order.
    #[test]
    fn restore_is_store_load() {
        let mut rng = XorShift32::new(0xEE);
        let mut r = |n: u32| rng.next_u32() % n;
        for round in 0..3_000 {
            let mut ee = Mem(vec![0xFF; 512]);
            for _ in 0..r(3) {
                let mut s = Saver::new(match r(3) {
                    0 => None,
                    1 => Some((0, r(256) as u8)),
                    _ => Some((store::SLOT_B, r(256) as u8)),
                });
                let img = image(r(200) as u8);
                s.start();
                while !s.work(&mut ee, |i| store::image_byte(&img, i)) {}
            }
            match r(5) {
                0 => {
                    let at = r(u32::from(store::EEPROM_BYTES)) as usize;
                    ee.0[at] ^= 1 << r(8);
                }
                1 => {
                    let at = r(u32::from(store::EEPROM_BYTES)) as usize;
                    ee.0[at] = 0xFF;
                }
                2 => {
                    let at = r(u32::from(store::EEPROM_BYTES)) as usize;
                    ee.0[at] = 241 + r(15) as u8;
                }
                _ => {}
            }
            let (img, src, loaded) = store::load(&mut ee.clone_mem(), &DEFAULT_TABLES);
            let mut robot = Robot::new();
            robot.restore(&mut ee, &mut Link::new());
            let b = robot.brain();
            assert_eq!(
                TableImage::of(b.avoid_table(), b.follow_table()),
                img,
                "round {round}"
            );
            assert_eq!(robot.tables_source(), src, "round {round}");
            assert_eq!(
                format!("{:?}", robot.saver),
                format!("{:?}", Saver::new(loaded)),
                "round {round}"
            );
        }
    }

    /// Advice from the link with hold time `h` drives exactly the next ceil(h / 32) control
    /// steps (PROTOCOL.md, as `teachbots emulate` does); with no hold time, until replaced.
    #[test]
    fn link_advice_lasts_its_hold_time() {
        for h in [0_u16, 1, 31, 32, 33, 64, 65, 1000, 65_535] {
            let (mut robot, mut rx) = (Robot::new(), Link::new());
            for _ in 0..3 {
                robot.control_step(&Readings::default(), None);
            }
            let advise = Message::Advise {
                action: Some(FollowAction::Forward),
                hold_ms: h,
            };
            let ack = Message::Ack { of: 0x03, step: 2 };
            expect(&mut robot, &mut rx, 1, advise, ack);
            let mut driven = 0;
            for _ in 0..2_100 {
                robot.control_step(&Readings::default(), None);
                driven += u32::from(robot.advice.is_some());
            }
            let want = if h == 0 {
                2_100
            } else {
                u32::from(h).div_ceil(32)
            };
            assert_eq!(driven, want, "hold {h} ms");
        }
    }

    /// The robot's answer by the codec's robot side (`Receiver::push_request`,
    /// `Request::parse`, `Receiver::encode`): what the firmware did before [`Link`], the
    /// reference [`Robot::receive`] must equal.
    fn reference_receive<'r>(
        robot: &mut Robot,
        rx: &'r mut Receiver,
        byte: u8,
    ) -> Option<&'r [u8]> {
        let (seq, reply) = match rx.push_request(byte)? {
            Ok((seq, req)) => (seq, reference_answer(robot, req)),
            Err(e) => match (e.reply(), rx.refused_seq()) {
                (Some((code, detail)), Some(seq)) => (seq, Reply::Error { code, detail }),
                _ => return None,
            },
        };
        Some(rx.encode(seq, &reply))
    }

    fn reference_answer<'a>(robot: &'a mut Robot, req: Request<'_>) -> Reply<'a> {
        let ack = Reply::Ack {
            of: req.ty(),
            step: robot.step_number(),
        };
        match req {
            Request::Hello { version } if version != PROTOCOL_VERSION => Reply::Error {
                code: ErrorCode::BadVersion,
                detail: PROTOCOL_VERSION,
            },
            Request::Hello { .. } => Reply::HelloReply(RobotInfo {
                version: PROTOCOL_VERSION,
                robot_id: <ChaserBrain as Brain>::ID,
                mode: robot.brain.mode,
                tables: robot.tables,
            }),
            Request::SetMode(m) => {
                robot.set_mode(m);
                ack
            }
            Request::Advise { action, hold_ms } => {
                robot.advice = action;
                // The last step it drives, and then the countdown to it.
                let until = (hold_ms > 0).then(|| {
                    let n = u32::from(hold_ms).div_ceil(cal::STEP_MS);
                    robot.latest.wrapping_add(n)
                });
                robot.advice_left = until.map_or(0, |u| (u - robot.latest + 1) as u16);
                ack
            }
            Request::GetState => Reply::State(robot.report()),
            Request::ReadTables => Reply::Tables {
                avoid: robot.brain.avoid_rows(),
                follow: robot.brain.follow_rows(),
            },
            Request::WriteTables(t) => {
                robot.brain.load_with(|i| t.get(i));
                robot.request_save();
                ack
            }
        }
    }

    /// A raw frame of any type, length and payload with a good CRC (so the robot must judge
    /// its type, length and fields), COBS-encoded between delimiters.
    fn raw_frame(t: u8, seq: u8, payload: &[u8]) -> Vec<u8> {
        let mut raw = vec![t, seq, payload.len() as u8];
        raw.extend_from_slice(payload);
        let crc = crc16(&raw);
        raw.extend_from_slice(&crc.to_be_bytes());
        let mut cobs = [0_u8; 300];
        let n = cobs_encode(&raw, &mut cobs).unwrap();
        let mut wire = vec![0];
        wire.extend_from_slice(&cobs[..n]);
        wire.push(0);
        wire
    }

    /// Random byte streams: well-formed requests of every type with random fields, reply
    /// types, unknown types, wrong lengths, values out of range, flipped bits, garbage,
    /// oversized runs, interleaved with control steps. The new receiver and the codec's
    /// robot side must give the same reply to every byte and leave the same robot.
    #[test]
    fn link_answers_as_the_codec_does() {
        let mut rng = XorShift32::new(0x5EED_1234);
        let mut r = |n: u32| rng.next_u32() % n;
        let (mut a, mut b) = (Robot::new(), Robot::new());
        let (mut link, mut rx) = (Link::new(), Receiver::new());
        let mut replies = 0;
        for round in 0..20_000_u32 {
            let seq = r(256) as u8;
            let t = match r(6) {
                0 => r(256) as u8,
                1 => [0x80, 0x81, 0x84, 0x85, 0xFF][r(5) as usize],
                _ => 1 + r(6) as u8,
            };
            let len = match r(4) {
                0 => r(90) as usize,
                _ => payload_len_of(t),
            };
            let payload: Vec<u8> = (0..len)
                .map(|_| match r(3) {
                    0 => r(256) as u8,
                    1 => r(4) as u8,
                    _ => r(241) as u8,
                })
                .collect();
            let mut wire = match r(8) {
                0 => (0..r(120)).map(|_| r(256) as u8).collect(),
                1 => {
                    let mut w = vec![0];
                    w.extend((0..91 + r(10)).map(|_| 1 + r(255) as u8));
                    w.push(0);
                    w
                }
                _ => raw_frame(t, seq, &payload),
            };
            if r(10) == 0 && wire.len() > 2 {
                let at = r(wire.len() as u32) as usize;
                wire[at] ^= 1 << r(8);
            }
            for &byte in &wire {
                let got = a.receive(&mut link, byte).map(<[u8]>::to_vec);
                let want = reference_receive(&mut b, &mut rx, byte).map(<[u8]>::to_vec);
                assert_eq!(got, want, "round {round}: {wire:02x?}");
                replies += usize::from(got.is_some());
            }
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "round {round}");
            if r(3) == 0 {
                let readings = Readings {
                    distance: [r(256) as u8, r(256) as u8, r(256) as u8, r(256) as u8],
                    magnitude: [r(1024) as u16, r(1024) as u16],
                    tones: r(8) as u8,
                    buttons: r(64) as u8,
                };
                let (x, y) = (
                    *a.control_step(&readings, None),
                    *b.control_step(&readings, None),
                );
                assert_eq!(x, y);
            }
        }
        assert!(replies > 10_000, "{replies} replies");
    }

    fn payload_len_of(t: u8) -> usize {
        teachbots_link::wire::payload_len(t).unwrap_or(0)
    }
}
