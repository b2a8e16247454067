//! The robot layer's tests (split from `robot.rs`): every request answered as the protocol
//! says, the EEPROM records, the link's advice, and the robot's end of the link against the
//! codec's.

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
fn reference_receive<'r>(robot: &mut Robot, rx: &'r mut Receiver, byte: u8) -> Option<&'r [u8]> {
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
        Request::Jumped => {
            robot.brain.interrupt();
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
            _ => 1 + r(7) as u8,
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

/// A robot all zero (the chaser program's static, in `.bss`) made ready by
/// [`Robot::power_on_from_zero`] is [`Robot::new`] once restored, for each chaser brain the
/// images run and for an EEPROM blank, holding a record, and corrupt; and it then steps as
/// `new` does.
#[test]
fn a_robot_all_zero_powers_on_as_new() {
    fn check<B: Brain + core::fmt::Debug>() {
        let img = image(3);
        let mut saved = Mem(vec![0xFF; 512]);
        let mut s = Saver::new(None);
        s.start();
        while !s.work(&mut saved, |i| store::image_byte(&img, i)) {}
        let mut corrupt = saved.clone_mem();
        corrupt.0[10] ^= 1;
        for ee in [Mem(vec![0xFF; 512]), saved, corrupt] {
            let mut new = super::Robot::<B>::new();
            new.restore(&mut ee.clone_mem(), &mut Link::new());
            // SAFETY: every field of a `Robot` is valid all zero (as const evaluation checks
            // for the program's static).
            #[allow(unsafe_code)]
            let mut zero: super::Robot<B> = unsafe { core::mem::zeroed() };
            zero.power_on_from_zero();
            zero.restore(&mut ee.clone_mem(), &mut Link::new());
            assert_eq!(format!("{zero:?}"), format!("{new:?}"));
            let r = Readings::default();
            for k in 0..50 {
                let (a, b) = (*new.control_step(&r, None), *zero.control_step(&r, None));
                assert_eq!(a, b, "step {k}");
            }
            assert_eq!(format!("{zero:?}"), format!("{new:?}"));
        }
    }
    check::<ChaserBrain>();
    check::<crate::brains::TeachChaser>();
    check::<crate::brains::TeachChaserTones>();
    check::<teachbots_brain::TargetBrain>();
}

/// A jumped request ends the segment in progress as `ChaserBrain::interrupt` ends it (the
/// world's own chasers take the same call when the world jumps), and is acknowledged.
#[test]
fn a_jumped_request_interrupts_the_segment_in_progress() {
    let (mut jumped, mut told, mut rx) = (Robot::new(), Robot::new(), Link::new());
    let mut untouched = Robot::new();
    for r in [&mut jumped, &mut told, &mut untouched] {
        r.set_mode(LEARN);
    }
    // The target ahead, the teacher's forward button held: a follow segment under way.
    let readings = Readings {
        distance: [0; 4],
        magnitude: [300, 300],
        tones: 0,
        buttons: button::FORWARD,
    };
    let mut differs = false;
    for step in 0..40_u32 {
        for r in [&mut jumped, &mut told, &mut untouched] {
            r.control_step(&readings, None);
        }
        let ack = Message::Ack {
            of: 0x07,
            step: jumped.step_number(),
        };
        expect(&mut jumped, &mut rx, step as u8, Message::Jumped, ack);
        told.brain.interrupt();
        assert_eq!(format!("{jumped:?}"), format!("{told:?}"), "step {step}");
        differs |= format!("{jumped:?}") != format!("{untouched:?}");
    }
    assert!(
        differs,
        "the jumps changed nothing: no segment was under way"
    );
}
