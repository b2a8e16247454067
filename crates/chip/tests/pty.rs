//! End to end over real pseudo-terminal pairs: the robot program (its host build, a
//! [`HostChip`]) in the chaser's slot of the `stand-in` world, served in real time on the pty
//! master; the host client opens the slave path as a serial port, exactly as `teachbots robot
//! --port` does. The same program answers on the AVR (the CLI's `avr_link` tests).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use teachbots_brain::{Behaviour, ChaserBrain, FollowAction, Mode, QTable, XorShift32};
use teachbots_chip::{ChipController, HostChip, MemEeprom, STEP_MS, SerialRobot, WorldChip, serve};
use teachbots_link::client::{Client, LinkError};
use teachbots_link::fault::{FaultInjector, FaultRates};
use teachbots_link::serial::{self, Pty};
use teachbots_link::wire::{self, ErrorCode, Frame, Message, Receiver, StateReport, TableImage};
use teachbots_sim::{Controller, Kind, Scenario, World};

/// The fixture image: avoid = 0, 1, …, 47; follow = 240, 239, …, 205.
fn pattern_image() -> TableImage {
    let mut i = TableImage {
        avoid: [[0; 3]; 16],
        follow: [[0; 4]; 9],
    };
    for (n, v) in i.avoid.iter_mut().flatten().enumerate() {
        *v = n as u8;
    }
    for (n, v) in i.follow.iter_mut().flatten().enumerate() {
        *v = 240 - n as u8;
    }
    i
}

/// The served world, and the program's report of every step when recording.
struct Served {
    world: WorldChip,
    trace: Option<Vec<StateReport>>,
}

impl Served {
    fn tables(&mut self) -> TableImage {
        self.world
            .controller()
            .expect("the chip's slot")
            .chip()
            .tables()
    }
}

impl SerialRobot for Served {
    fn control_step(&mut self) {
        self.world.control_step();
        if let Some(t) = self.trace.as_mut() {
            let c = self.world.controller().expect("the chip's slot");
            t.extend(c.chip().state());
        }
    }
    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        self.world.receive(bytes, out);
    }
    fn sent(&mut self, out: &mut Vec<u8>) {
        self.world.sent(out);
    }
}

/// A running robot; `stop` ends it and hands the served world back for inspection.
struct Robot {
    path: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Served>>,
}

impl Robot {
    /// The program with tables drawn from `seed` (0..9, as the compact method starts) in
    /// its EEPROM, in the stand-in world's chaser.
    fn start(seed: u32, record: bool) -> Self {
        let mut world = World::new(&Scenario::builtin("stand-in").unwrap()).unwrap();
        let index = world
            .robots()
            .iter()
            .position(|r| r.kind() == Kind::Chaser)
            .unwrap();
        let chip = HostChip::<ChaserBrain>::new(MemEeprom::with_tables(&Self::tables(seed)));
        let c = ChipController::fitted(Box::new(chip), &world).expect("the program fits stand-in");
        world
            .set_controller(index, Controller::External(Box::new(c)))
            .unwrap();
        let mut served = Served {
            world: WorldChip { world, index },
            trace: record.then(Vec::new),
        };
        // One control step first, as `teachbots emulate` takes it: there is always a report.
        served.control_step();
        let pty = Pty::open().expect("open a pty pair");
        let path = pty.path.clone();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut pty = pty;
            serve(&mut served, &mut pty.master, 1.0, &flag, None).expect("serve");
            served
        });
        Self {
            path,
            stop,
            thread: Some(thread),
        }
    }

    fn tables(seed: u32) -> TableImage {
        let mut rng = XorShift32::new(seed);
        let avoid = QTable::randomized(&mut rng, 9);
        let follow = QTable::randomized(&mut rng, 9);
        TableImage::of(&avoid, &follow)
    }

    fn client(&self) -> Client<Box<dyn serialport::SerialPort>> {
        Client::new(serial::open(&self.path, 115_200).expect("open the pty slave"))
    }

    fn stop(mut self) -> Served {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().expect("robot thread")
    }
}

impl Drop for Robot {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[test]
fn hello_names_the_robot() {
    let robot = Robot::start(1, false);
    let mut c = robot.client();
    let info = c.hello().unwrap();
    assert_eq!((info.version, info.robot_id, info.mode), (1, 0, Mode::TEST));
    drop(c);
    robot.stop();
}

#[test]
fn dump_returns_exactly_the_programs_tables() {
    let robot = Robot::start(7, false);
    let mut c = robot.client();
    let dumped = c.read_tables().unwrap();
    assert_eq!(dumped, Robot::tables(7));
    let mut served = robot.stop();
    // In test mode nothing learns, so the brain still holds what was dumped.
    assert_eq!(dumped, served.tables());
    assert_ne!(
        dumped,
        Robot::tables(8),
        "the seed matters (the test can fail)"
    );
}

#[test]
fn load_then_dump_round_trips() {
    let robot = Robot::start(3, false);
    let mut c = robot.client();
    let img = pattern_image();
    assert_ne!(c.read_tables().unwrap(), img);
    c.write_tables(&img).unwrap();
    assert_eq!(c.read_tables().unwrap(), img);
    let mut served = robot.stop();
    assert_eq!(served.tables(), img);
}

#[test]
fn advise_acts_within_one_control_step() {
    let robot = Robot::start(5, true);
    let mut c = robot.client();
    c.set_mode(Mode::LEARN_FOLLOW).unwrap();
    // The stand-in chaser starts facing the target: following at once.
    let s = c.state().unwrap();
    assert_eq!(s.behaviour, Behaviour::Follow, "target in view: {s:?}");
    let plan = [
        FollowAction::Stop,
        FollowAction::TurnLeft,
        FollowAction::Stop,
        FollowAction::TurnRight,
        FollowAction::Stop,
        FollowAction::Forward,
        FollowAction::Stop,
    ];
    let mut measured = Vec::new();
    for a in plan {
        let sent = Instant::now();
        let k = c.advise(Some(a), 0).unwrap();
        // Poll until a report of a later step arrives.
        let first = loop {
            let s = c.state().unwrap();
            if s.step > k {
                break s;
            }
            assert!(sent.elapsed() < Duration::from_secs(2), "the robot stepped");
        };
        let ms = sent.elapsed().as_secs_f64() * 1000.0;
        assert_eq!(
            (first.action, first.advised),
            (a.index() as u8, true),
            "{a:?} acted on by step {} (ack at {k})",
            first.step
        );
        measured.push((k, first.step, ms));
        std::thread::sleep(Duration::from_millis(40));
    }
    c.advise(None, 0).unwrap();
    let served = robot.stop();
    // From the robot's own record: the step right after the ack already carries the advice.
    let trace = served.trace.as_deref().unwrap_or_default();
    for (&(k, _, _), a) in measured.iter().zip(plan) {
        let next = trace
            .iter()
            .find(|r| r.step == k + 1)
            .expect("step k+1 recorded");
        assert_eq!((next.action, next.advised), (a.index() as u8, true));
        let at_k = trace.iter().find(|r| r.step == k).expect("step k recorded");
        assert_ne!(
            at_k.action,
            next.action,
            "the action changed at step k+1 = {}",
            k + 1
        );
    }
    let worst_ms = measured.iter().map(|m| m.2).fold(0.0, f64::max);
    let mean_ms = measured.iter().map(|m| m.2).sum::<f64>() / measured.len() as f64;
    let worst_steps = measured.iter().map(|m| m.1 - m.0).max().unwrap();
    eprintln!(
        "advise latency ({} advices): every one drove step k+1 (robot record); the host saw \
         it after ≤ {worst_steps} step(s), mean {mean_ms:.1} ms, max {worst_ms:.1} ms \
         (control step {STEP_MS} ms)",
        measured.len()
    );
    // Wall time depends on the machine's load (2 shared cores); only a sanity bound here.
    assert!(
        worst_ms < 10.0 * f64::from(STEP_MS),
        "seen by the host in time"
    );
}

#[test]
fn advice_with_a_hold_time_expires() {
    let robot = Robot::start(5, true);
    let mut c = robot.client();
    c.set_mode(Mode::LEARN_FOLLOW).unwrap();
    let k = c.advise(Some(FollowAction::Stop), 64).unwrap(); // two steps: k+1, k+2
    let deadline = Instant::now() + Duration::from_secs(3);
    while c.state().unwrap().step < k + 5 {
        assert!(Instant::now() < deadline, "the robot stepped");
        std::thread::sleep(Duration::from_millis(10));
    }
    let served = robot.stop();
    let advised: Vec<(u32, bool)> = served
        .trace
        .as_deref()
        .unwrap_or_default()
        .iter()
        .filter(|r| r.step > k && r.step <= k + 5)
        .map(|r| (r.step, r.advised))
        .collect();
    let want: Vec<(u32, bool)> = (k + 1..=k + 5).map(|s| (s, s <= k + 2)).collect();
    assert_eq!(
        advised, want,
        "64 ms of advice = steps k+1 and k+2 (k = {k})"
    );
}

/// A raw frame with any type and payload, correctly framed and checksummed.
fn raw_frame(ty: u8, seq: u8, payload: &[u8]) -> Vec<u8> {
    let mut raw = vec![ty, seq, payload.len() as u8];
    raw.extend_from_slice(payload);
    raw.extend_from_slice(&wire::crc16(&raw).to_be_bytes());
    let mut coded = vec![0_u8; wire::MAX_WIRE];
    let n = wire::cobs_encode(&raw, &mut coded[1..]).unwrap();
    coded.truncate(n + 2);
    coded[n + 1] = 0;
    coded
}

#[test]
fn intact_but_refused_frames_are_answered_with_an_error() {
    use std::io::{Read, Write};
    let robot = Robot::start(2, false);
    let mut port = serial::open(&robot.path, 9600).unwrap();
    let cases: [(Vec<u8>, ErrorCode, u8); 4] = [
        (raw_frame(0x02, 40, &[0x04]), ErrorCode::BadValue, 0),
        (raw_frame(0x42, 41, &[]), ErrorCode::UnknownType, 0x42),
        (raw_frame(0x04, 42, &[1, 2]), ErrorCode::BadLength, 0x04),
        (raw_frame(0x85, 43, &[0; 84]), ErrorCode::NotARequest, 0x85),
    ];
    let mut rx = Receiver::new();
    for (bytes, code, detail) in cases {
        let seq = bytes[3]; // 00, COBS code, type, seq
        port.write_all(&bytes).unwrap();
        let deadline = Instant::now() + Duration::from_secs(1);
        let got = 'read: loop {
            let mut b = [0_u8; 64];
            assert!(Instant::now() < deadline, "no reply to {bytes:02x?}");
            if let Ok(n) = port.read(&mut b) {
                for &x in &b[..n] {
                    if let Some(r) = rx.push(x) {
                        break 'read r.unwrap();
                    }
                }
            }
        };
        assert_eq!(got, Frame::new(seq, Message::Error { code, detail }));
    }
    // A hello of another protocol version.
    let mut c = Client::new(port);
    c.timeout = Duration::from_millis(200);
    let r = c.request(Message::Hello { version: 9 });
    assert!(matches!(
        r,
        Err(LinkError::Robot {
            code: ErrorCode::BadVersion,
            detail: 1,
            ..
        })
    ));
    robot.stop();
}

#[test]
fn a_damaged_line_is_survived_by_retries_and_every_fault_is_counted() {
    let robot = Robot::start(11, false);
    let port = serial::open(&robot.path, 115_200).unwrap();
    // About one fault in 150 bytes, both ways: most table dumps (92 bytes) arrive damaged
    // now and then; every damaged reply must be caught and retried, never taken.
    let rates = FaultRates {
        flip: 200,
        drop: 100,
        duplicate: 100,
        garbage: 100,
    };
    let mut c = Client::new(FaultInjector::new(port, rates, rates, 0xfa17));
    c.timeout = Duration::from_millis(40);
    c.attempts = 20;
    let want = Robot::tables(11);
    for i in 0..40 {
        assert_eq!(c.read_tables().unwrap(), want, "dump {i}");
        let s = c.state().unwrap();
        assert_eq!(s.mode, Mode::TEST);
    }
    let stats = c.stats();
    let faults = c.port_mut().counts();
    eprintln!("damaged line: {faults:?}, client {stats:?}");
    assert!(faults.total() > 20, "faults were injected: {faults:?}");
    assert!(stats.bad_frames > 0 && stats.retries > 0, "{stats:?}");
    assert_eq!(stats.replies, 80);
    robot.stop();
}
