//! Property tests through a fault-injecting stream (smoltcp `FaultInjector` style).
//!
//! Each case is a run of 1..8 frames of random valid messages; each frame is sent clean or
//! with one fault: garbage before it, truncated, an oversized run before it, 1–3 bits
//! flipped, a byte dropped, a byte duplicated, or the whole frame duplicated. The receiver
//! must never panic, must never accept a frame that was not sent, must report at least one
//! error for every damaged frame, and must decode every clean frame that follows (it
//! resynchronises on the next good frame).
//!
//! The seed is fixed (`RngSeed::Fixed`) so the 100,000 cases are the same on every run; set
//! `PROPTEST_CASES` to run more. The CRC is 16 bits, so a damaged frame that passes all
//! checks by chance is possible (about 2⁻¹⁶ for damage that keeps the length); this fixed
//! set of cases has none, and a failure here would be exactly that residual risk showing.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use teachbots_brain::{Behaviour, FollowAction, Lights, Mode, MotorCommand};
use teachbots_link::wire::{
    DecodeError, ErrorCode, Frame, MAX_COBS, Message, Receiver, Reply, RobotInfo, StateReport,
    TableImage, TableSource,
};

fn mode() -> impl Strategy<Value = Mode> {
    (any::<bool>(), any::<bool>()).prop_map(|(a, f)| Mode {
        learn_avoid: a,
        learn_follow: f,
    })
}

fn image() -> impl Strategy<Value = TableImage> {
    prop::collection::vec(0_u8..=240, 84).prop_map(|v| {
        let mut i = TableImage {
            avoid: [[0; 3]; 16],
            follow: [[0; 4]; 9],
        };
        for (d, s) in i
            .avoid
            .iter_mut()
            .flatten()
            .chain(i.follow.iter_mut().flatten())
            .zip(v)
        {
            *d = s;
        }
        i
    })
}

fn state() -> impl Strategy<Value = StateReport> {
    (
        any::<u32>(),
        mode(),
        any::<bool>(),
        0_u8..9,
        0_u8..3,
        any::<bool>(),
        prop::option::of(any::<i8>()),
        prop::option::of(0_u8..16),
        0_u8..64,
        (-100_i8..=100, -100_i8..=100),
    )
        .prop_map(
            |(step, mode, follow, state, action, advised, reward, captured, lights, (l, r))| {
                StateReport {
                    step,
                    mode,
                    behaviour: if follow {
                        Behaviour::Follow
                    } else {
                        Behaviour::Avoid
                    },
                    state,
                    action,
                    advised,
                    reward,
                    captured,
                    lights: Lights(lights),
                    motor: MotorCommand { left: l, right: r },
                }
            },
        )
}

/// Any valid message.
pub fn message() -> impl Strategy<Value = Message> {
    let action = prop::option::of((0_usize..4).prop_map(|i| FollowAction::from_index(i).unwrap()));
    let code = (1_u8..=5).prop_map(|c| ErrorCode::from_u8(c).unwrap());
    prop_oneof![
        2 => any::<u8>().prop_map(|version| Message::Hello { version }),
        2 => mode().prop_map(Message::SetMode),
        2 => (action, any::<u16>()).prop_map(|(action, hold_ms)| Message::Advise { action, hold_ms }),
        2 => Just(Message::GetState),
        2 => Just(Message::ReadTables),
        2 => Just(Message::Jumped),
        2 => (any::<u8>(), any::<u32>()).prop_map(|(of, step)| Message::Ack { of, step }),
        2 => (any::<u8>(), any::<u8>(), mode(), 0_u8..4).prop_map(|(version, robot_id, mode, t)| {
            Message::HelloReply(RobotInfo {
                version,
                robot_id,
                mode,
                tables: TableSource::from_u8(t).unwrap(),
            })
        }),
        3 => state().prop_map(Message::State),
        2 => (code, any::<u8>()).prop_map(|(code, detail)| Message::Error { code, detail }),
        1 => image().prop_map(Message::WriteTables),
        1 => image().prop_map(Message::Tables),
    ]
}

/// One fault. Positions are fractions (0..1) of the frame's inner bytes, so they fit any size.
#[derive(Clone, Debug)]
enum Fault {
    None,
    /// Random bytes before the frame, at least one of them non-zero.
    Garbage(Vec<u8>),
    /// Only the leading delimiter and a non-empty part of the inner bytes arrive.
    Truncated(f64),
    /// A run of non-zero bytes longer than any frame before it.
    Oversized(usize, u8),
    /// 1–3 bits of one byte flipped.
    BitFlip(f64, u8),
    Dropped(f64),
    DuplicatedByte(f64),
    DuplicatedFrame,
}

fn fault() -> impl Strategy<Value = Fault> {
    prop_oneof![
        4 => Just(Fault::None),
        1 => prop::collection::vec(any::<u8>(), 1..40)
            .prop_map(|mut g| {
                if g.iter().all(|&b| b == 0) {
                    g[0] = 0x5a; // at least one non-zero byte, or it is only delimiters
                }
                Fault::Garbage(g)
            }),
        1 => (0.0..1.0_f64).prop_map(Fault::Truncated),
        1 => (MAX_COBS + 1..MAX_COBS + 60, 1_u8..=255).prop_map(|(n, b)| Fault::Oversized(n, b)),
        2 => (0.0..1.0_f64, prop::collection::btree_set(0_u8..8, 1..=3))
            .prop_map(|(p, bits)| Fault::BitFlip(p, bits.iter().fold(0, |m, b| m | 1 << b))),
        1 => (0.0..1.0_f64).prop_map(Fault::Dropped),
        1 => (0.0..1.0_f64).prop_map(Fault::DuplicatedByte),
        1 => Just(Fault::DuplicatedFrame),
    ]
}

/// An index into `1..len-1` (the inner bytes) from a fraction.
fn inner(len: usize, p: f64) -> usize {
    1 + ((p * (len - 2) as f64) as usize).min(len - 3)
}

/// Append the frame's bytes to `out`, damaged by `fault`; how many clean copies it carries
/// (0: damaged), and whether it is damaged.
fn send(frame: &Frame, fault: &Fault, out: &mut Vec<u8>) -> (usize, bool) {
    let w = frame.encode().as_bytes().to_vec();
    let n = w.len();
    match fault {
        Fault::None => {
            out.extend(&w);
            (1, false)
        }
        Fault::DuplicatedFrame => {
            out.extend(&w);
            out.extend(&w);
            (2, false)
        }
        Fault::Garbage(g) => {
            out.extend(g);
            out.extend(&w);
            (1, true)
        }
        Fault::Oversized(len, b) => {
            out.extend(std::iter::repeat_n(*b, *len));
            out.extend(&w);
            (1, true)
        }
        Fault::Truncated(p) => {
            // Keep the bytes up to index 1..=n-3: at least one inner byte arrives, one is lost.
            let keep = 1 + ((p * (n - 3) as f64) as usize).min(n - 4);
            out.extend(&w[..=keep]);
            (0, true)
        }
        Fault::BitFlip(p, mask) => {
            let mut w = w;
            w[inner(n, *p)] ^= mask;
            out.extend(&w);
            (0, true)
        }
        Fault::Dropped(p) => {
            let mut w = w;
            w.remove(inner(n, *p));
            out.extend(&w);
            (0, true)
        }
        Fault::DuplicatedByte(p) => {
            let mut w = w;
            let i = inner(n, *p);
            w.insert(i, w[i]);
            out.extend(&w);
            (0, true)
        }
    }
}

fn runner(cases: u32) -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x7eac_4b07),
        ..Config::default()
    })
}

/// The number of fault-injected cases (the issue asks for at least 100,000).
const FAULT_CASES: u32 = 100_000;

#[test]
fn faults_are_reported_and_the_next_good_frame_decodes() {
    let units = prop::collection::vec((message(), any::<u8>(), fault()), 1..8);
    let damaged_total = std::cell::Cell::new(0_u64);
    let errors_total = std::cell::Cell::new(0_u64);
    let started = std::time::Instant::now();
    let mut run = runner(FAULT_CASES);
    // `PROPTEST_CASES` may have changed the count: report and check the cases really run.
    let cases = run.config().cases;
    let ran = std::cell::Cell::new(0_u32);
    run.run(&units, |units| {
        ran.set(ran.get() + 1);
        let mut stream = Vec::new();
        // What must come out: for each unit, its clean copies and whether it was damaged.
        let mut expect = Vec::new();
        let mut after_truncated = false;
        for (msg, seq, fault) in &units {
            let f = Frame::new(*seq, *msg);
            let (copies, mut damaged) = send(&f, fault, &mut stream);
            // Garbage or an oversized run right after a truncated frame joins it into one bad
            // run (there is no delimiter between them): one error for the two.
            if after_truncated && matches!(fault, Fault::Garbage(_) | Fault::Oversized(..)) {
                damaged = false;
            }
            after_truncated = matches!(fault, Fault::Truncated(_));
            expect.push((f, copies, damaged));
        }
        stream.push(0); // the line goes quiet: end the last (possibly truncated) frame
        let mut rx = Receiver::new();
        let events: Vec<Result<Frame, DecodeError>> =
            stream.iter().filter_map(|&b| rx.push(b)).collect();
        let mut ev = events.iter().peekable();
        let mut pending_damaged = 0_usize;
        for (f, copies, damaged) in &expect {
            pending_damaged += usize::from(*damaged);
            if *copies == 0 {
                continue;
            }
            // Errors of the damaged frames since the last good one come first...
            let mut errors = 0;
            while let Some(Err(_)) = ev.peek() {
                ev.next();
                errors += 1;
            }
            prop_assert!(
                errors >= pending_damaged,
                "{pending_damaged} damaged frame(s) but {errors} error(s) before {f:?}"
            );
            errors_total.set(errors_total.get() + errors as u64);
            damaged_total.set(damaged_total.get() + pending_damaged as u64);
            pending_damaged = 0;
            // ...then this clean frame, as sent (an accepted damaged frame fails here).
            for _ in 0..*copies {
                prop_assert_eq!(ev.next(), Some(&Ok(*f)));
            }
        }
        let errors = ev.clone().filter(|e| e.is_err()).count();
        prop_assert!(
            ev.all(|e| e.is_err()),
            "a frame that was not sent was accepted"
        );
        prop_assert!(errors >= pending_damaged);
        errors_total.set(errors_total.get() + errors as u64);
        damaged_total.set(damaged_total.get() + pending_damaged as u64);
        Ok(())
    })
    .unwrap();
    eprintln!(
        "faults: {} cases{}, {} damaged frames, {} errors \
         reported, in {:.2?}",
        ran.get(),
        if cases == FAULT_CASES {
            String::new()
        } else {
            format!(" (PROPTEST_CASES; the default is {FAULT_CASES})")
        },
        damaged_total.get(),
        errors_total.get(),
        started.elapsed()
    );
    assert!(ran.get() >= cases, "{} of {cases} cases ran", ran.get());
    assert!(
        damaged_total.get() > u64::from(cases) / 2,
        "faults were injected"
    );
}

#[test]
fn arbitrary_bytes_never_panic_and_a_good_frame_still_decodes() {
    let mut run = runner(20_000);
    run.run(
        &(prop::collection::vec(any::<u8>(), 0..300), message()),
        |(junk, msg)| {
            let mut rx = Receiver::new();
            for &b in &junk {
                let _ = rx.push(b);
            }
            let f = Frame::new(1, msg);
            let got: Vec<_> = f
                .encode()
                .as_bytes()
                .iter()
                .filter_map(|&b| rx.push(b))
                .collect();
            // The junk's tail (if any) is ended by the leading delimiter and reported or
            // skipped; the frame itself decodes.
            prop_assert_eq!(got.last(), Some(&Ok(f)));
            Ok(())
        },
    )
    .unwrap();
}

#[test]
fn every_message_round_trips() {
    let mut run = runner(20_000);
    run.run(&(message(), any::<u8>()), |(msg, seq)| {
        let f = Frame::new(seq, msg);
        let w = f.encode();
        let b = w.as_bytes();
        prop_assert!(b.len() <= teachbots_link::wire::MAX_WIRE);
        prop_assert_eq!(
            b.iter().filter(|&&x| x == 0).count(),
            2,
            "zeros only as delimiters"
        );
        prop_assert_eq!(Frame::decode(&b[1..b.len() - 1]), Ok(f));
        Ok(())
    })
    .unwrap();
}

/// The robot's receiver (`push_request`, no `Frame` in RAM) and the host's (`push`) see the
/// same stream: every request comes out the same, every error is the same error with the same
/// refused sequence number, and a reply type is refused as not-a-request (what a firmware
/// answers); every reply encoded from a borrowed `Reply` is the frame's own bytes.
#[test]
fn the_robots_receiver_agrees_with_the_hosts() {
    let units = prop::collection::vec((message(), any::<u8>(), fault()), 1..6);
    let mut run = runner(20_000);
    run.run(&units, |units| {
        let mut stream = Vec::new();
        for (msg, seq, fault) in &units {
            send(&Frame::new(*seq, *msg), fault, &mut stream);
        }
        stream.push(0);
        let (mut host, mut robot) = (Receiver::new(), Receiver::new());
        let mut scratch = Message::GetState;
        for &b in &stream {
            let h = host.push(b);
            let r = robot.push_request(b).map(|r| {
                r.map(|(seq, req)| {
                    req.write_message(&mut scratch);
                    Frame::new(seq, scratch)
                })
            });
            match (&h, &r) {
                (Some(Ok(f)), Some(Err(DecodeError::NotARequest { ty })))
                    if !f.msg.is_request() =>
                {
                    prop_assert_eq!(*ty, f.msg.ty());
                    prop_assert_eq!(robot.refused_seq(), Some(f.seq));
                }
                _ => {
                    prop_assert_eq!(&h, &r);
                    if matches!(h, Some(Err(_))) {
                        prop_assert_eq!(host.refused_seq(), robot.refused_seq());
                    }
                }
            }
        }
        for (msg, seq, _) in &units {
            if let Some(reply) = Reply::of(msg) {
                let wire = Frame::new(*seq, *msg).encode();
                let b = wire.as_bytes();
                prop_assert_eq!(robot.encode(*seq, &reply), &b[1..b.len() - 1]);
                prop_assert_eq!(reply.to_message(), *msg);
            }
        }
        Ok(())
    })
    .unwrap();
}
