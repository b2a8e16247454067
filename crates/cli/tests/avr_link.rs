//! The robot program's AVR image on the wire (`--features avr`): `teachbots emulate
//! --firmware firmware/target/atmega328p-teach.elf` runs it on simavr in the simulated world's
//! chaser, its UART on a pty; `teachbots robot --port PTY` and the link's client talk to it
//! over that pty, as to a robot on a USB-serial adapter. Needs `scripts/firmware build`.

use std::io::{BufRead, BufReader, Read as _, Write as _};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use teachbots_brain::{FollowAction, Mode, QTable, XorShift32};
use teachbots_link::client::Client;
use teachbots_link::serial;
use teachbots_link::wire::{ErrorCode, Frame, Message, Receiver, RobotInfo, TableSource};
use teachbots_tables::Tables;

use crate::emulated::{BIN, Emulated};

fn image(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../firmware/target")
        .join(name);
    assert!(
        p.exists(),
        "{} is missing: run scripts/firmware build",
        p.display()
    );
    p
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("teachbots-avr-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// `teachbots emulate --firmware atmega328p-teach.elf ARGS` (the image that fits emulate's
/// default scenario, follow-training).
fn start_chip(args: &[&str]) -> Emulated {
    let elf = image("atmega328p-teach.elf");
    let mut e = Emulated::start(&[&["--firmware", elf.to_str().unwrap()], args].concat())
        // A table image takes about 100 ms of the chip's 9600 baud each way.
        .robot_flags(&["--timeout-ms", "1500"]);
    let mut second = String::new();
    e.out.read_line(&mut second).unwrap();
    assert!(second.contains("on simavr"), "{second}");
    e
}

fn client(chip: &Emulated) -> Client<Box<dyn serialport::SerialPort>> {
    let mut c = Client::new(serial::open(&chip.port, 9600).expect("open the pty"));
    c.timeout = Duration::from_millis(1500);
    c
}

fn tables(seed: u32) -> Tables {
    let mut rng = XorShift32::new(seed);
    Tables::both(
        QTable::randomized(&mut rng, 200),
        QTable::randomized(&mut rng, 200),
        format!("test tables {seed}"),
    )
}

/// hello, mode, advise, state, dump, load over the pty; dump → load → dump is a
/// byte-identical round trip; a table loaded survives a reset of the chip (its EEPROM kept
/// in a file, the program started again on it).
#[test]
fn robot_commands_dump_load_and_a_reset_against_the_avr_image() {
    let eeprom = temp("chip.eeprom");
    let _ = std::fs::remove_file(&eeprom);
    let chip = start_chip(&["--speed", "2", "--eeprom", eeprom.to_str().unwrap()]);
    let hello = chip.ok(&["hello"]);
    assert!(hello.starts_with("robot 0 on /dev/"), "{hello}");
    assert!(hello.contains("test mode"), "{hello}");

    let d1 = temp("d1.json");
    let d2 = temp("d2.json");
    chip.ok(&["dump", "--out", d1.to_str().unwrap()]);
    let said = chip.ok(&["load", d1.to_str().unwrap()]);
    assert!(said.contains("read it back"), "{said}");
    assert!(said.contains("keep it on for 3 s"), "{said}");
    chip.ok(&["dump", "--out", d2.to_str().unwrap()]);
    assert_eq!(std::fs::read(&d1).unwrap(), std::fs::read(&d2).unwrap());

    // Other tables in, the same out.
    let other = temp("other.json");
    teachbots_tables::save(&other, &tables(7)).unwrap();
    chip.ok(&["load", other.to_str().unwrap()]);
    let back = temp("back.json");
    chip.ok(&["dump", "--out", back.to_str().unwrap()]);
    let got = teachbots_tables::load(&back).unwrap();
    assert_eq!((got.avoid, got.follow), (tables(7).avoid, tables(7).follow));

    assert!(chip.ok(&["mode", "learn"]).contains("learning mode"));
    assert!(chip.ok(&["advise", "right"]).contains("acts from step"));
    let state = chip.ok(&["state"]);
    assert!(state.contains("learning mode (follow)"), "{state}");
    assert!(chip.ok(&["jumped"]).contains("ends unrewarded"));
    chip.ok(&["advise", "none"]);
    // Leaving learning mode saves the tables (as they are after learning): wait until the
    // EEPROM file holds them (one byte per control step).
    chip.ok(&["mode", "test"]);
    let before = temp("before.json");
    chip.ok(&["dump", "--out", before.to_str().unwrap()]);
    std::thread::sleep(Duration::from_secs(3));
    drop(chip);
    let want = teachbots_tables::load(&before).unwrap();

    let chip = start_chip(&["--speed", "2", "--eeprom", eeprom.to_str().unwrap()]);
    let hello = chip.ok(&["hello"]);
    assert!(hello.contains("restored"), "after the reset: {hello}");
    let again = temp("again.json");
    chip.ok(&["dump", "--out", again.to_str().unwrap()]);
    let got = teachbots_tables::load(&again).unwrap();
    assert_eq!(
        (got.avoid, got.follow),
        (want.avoid, want.follow),
        "the tables before the reset"
    );
    // Only the follow table learned from the advice: the avoidance table is the one loaded.
    assert_eq!(got.avoid, tables(7).avoid);
}

/// An advice acknowledged at step k drives the chip's step k + 1 (the state report of that
/// step, or of any later one while the advice holds, says the action was the teacher's).
#[test]
fn an_advise_acts_in_the_next_control_step() {
    let chip = start_chip(&["--speed", "1"]);
    let mut c = client(&chip);
    c.set_mode(Mode {
        learn_avoid: false,
        learn_follow: true,
    })
    .unwrap();
    let mut checked = 0;
    for action in [
        FollowAction::TurnLeft,
        FollowAction::Stop,
        FollowAction::TurnRight,
    ] {
        let k = c.advise(Some(action), 0).unwrap();
        let s = c.state().unwrap();
        assert!(s.step > k, "state of step {} after the ack of {k}", s.step);
        if s.behaviour == teachbots_brain::Behaviour::Follow {
            assert!(s.advised, "step {} after advice at {k}: {s:?}", s.step);
            assert_eq!(s.action, action.index() as u8, "step {}", s.step);
            checked += 1;
        }
    }
    assert!(checked > 0, "the chaser never followed while advised");
    c.advise(None, 0).unwrap();
}

/// A frame the robot cannot take is refused: an intact frame of a reply type gets an error
/// reply; a corrupt one (a flipped byte, line noise) is dropped; and the next good request is
/// answered (the link resynchronises on the frame delimiter).
#[test]
fn a_malformed_frame_is_refused_and_the_link_resynchronises() {
    let chip = start_chip(&["--speed", "4"]);
    let mut port = serial::open(&chip.port, 9600).unwrap();
    let mut rx = Receiver::new();
    let mut reply = |port: &mut Box<dyn serialport::SerialPort>, bytes: &[u8], ms: u64| {
        port.write_all(bytes).unwrap();
        let end = Instant::now() + Duration::from_millis(ms);
        let mut buf = [0_u8; 64];
        while Instant::now() < end {
            if let Ok(n) = port.read(&mut buf) {
                for &b in &buf[..n] {
                    if let Some(r) = rx.push(b) {
                        return Some(r);
                    }
                }
            }
        }
        None
    };
    // Intact, but a reply type: refused with an error naming it.
    let info = RobotInfo {
        version: 1,
        robot_id: 3,
        mode: Mode::TEST,
        tables: TableSource::Blank,
    };
    let refused = Frame::new(5, Message::HelloReply(info)).encode();
    match reply(&mut port, refused.as_bytes(), 1500) {
        Some(Ok(f)) => {
            assert_eq!(f.seq, 5);
            assert!(
                matches!(f.msg, Message::Error { code, .. } if code == ErrorCode::NotARequest),
                "{f:?}"
            );
        }
        r => panic!("a reply type must be refused with an error, got {r:?}"),
    }
    // Corrupt: a flipped byte in a hello (its CRC fails), then noise with no delimiter.
    let mut bad = Frame::new(6, Message::Hello { version: 1 })
        .encode()
        .as_bytes()
        .to_vec();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    bad.extend([0x13, 0x77, 0xFE, 0x01]);
    assert_eq!(
        reply(&mut port, &bad, 600),
        None,
        "a corrupt frame gets no reply"
    );
    // The next good request is answered.
    let good = Frame::new(7, Message::Hello { version: 1 }).encode();
    match reply(&mut port, good.as_bytes(), 1500) {
        Some(Ok(f)) => {
            assert_eq!(f.seq, 7);
            assert!(
                matches!(f.msg, Message::HelloReply(i) if i.robot_id == 0),
                "{f:?}"
            );
        }
        r => panic!("resynchronised hello: {r:?}"),
    }
}

/// `teachbots teach --firmware`: the teaching page's chaser is the AVR image; the engine
/// steps it (the session log grows) and SIGTERM saves the chip's tables.
#[test]
fn teach_with_the_firmware_in_the_loop() {
    let session = temp("page-session");
    let _ = std::fs::remove_dir_all(&session);
    let elf = image("atmega328p-teach.elf");
    let mut child = Command::new(BIN)
        .args(["teach", "--port", "0", "--firmware", elf.to_str().unwrap()])
        .args(["--session", session.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut said = String::new();
    loop {
        let mut l = String::new();
        if out.read_line(&mut l).unwrap() == 0 {
            let _ = child.kill();
            panic!("teach ended before printing its URL: {said}");
        }
        said.push_str(&l);
        if l.starts_with("teach at ") {
            break;
        }
    }
    assert!(said.contains("on a simulated AVR"), "{said}");
    std::thread::sleep(Duration::from_millis(2500));
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(child.wait().unwrap().success());
    let log = std::fs::read_to_string(session.join("log.jsonl")).unwrap();
    assert!(
        log.lines().count() > 10,
        "{} log lines",
        log.lines().count()
    );
    assert!(teachbots_tables::load(&session.join("learned.json")).is_ok());
    // `teachbots report` replays it on the same image, and refuses to replay it with the
    // simulator's brain (that would not take the chip's path).
    let header = std::fs::read_to_string(session.join("session.json")).unwrap();
    assert!(header.contains("on simavr"), "{header}");
    let report = |extra: &[&str]| {
        Command::new(BIN)
            .args(["report", session.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    let plain = report(&[]);
    assert!(!plain.status.success());
    let err = String::from_utf8_lossy(&plain.stderr);
    assert!(err.contains("--firmware"), "{err}");
    let on_chip = report(&["--firmware", elf.to_str().unwrap()]);
    let said = String::from_utf8_lossy(&on_chip.stdout);
    assert!(
        on_chip.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&on_chip.stderr)
    );
    assert!(
        said.contains("replayed on") && said.contains("on simavr"),
        "{said}"
    );
    assert!(session.join("report").join("report.md").exists(), "{said}");
}

/// `teachbots e3-chip`: the three arms, the AVR image and the host build agreeing in every
/// figure (a short teaching: the full E3 is `firmware/harness/tests/e3.rs`).
#[test]
fn e3_chip_prints_the_three_arms_and_the_chip_equals_its_host_build() {
    let elf = image("atmega16-teach.elf");
    let out = Command::new(BIN)
        .args(["e3-chip", "--json", "--teach-s", "40", "--test-s", "10"])
        .args(["--elf", elf.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["avr_equals_host_build"], true, "{v}");
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 3, "{v}");
    assert_eq!(arms[1]["result"], arms[2]["result"], "{v}");
    for a in arms {
        assert_eq!(a["result"]["test"]["seconds"], 10.0, "{a}");
    }
    assert!(
        v["quantisation"].as_str().unwrap().contains("10-bit ADC"),
        "{v}"
    );
}

/// What `teachbots ARGS` says on stderr when it fails (it must).
fn refused(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "{args:?} ran: {}{err}",
        String::from_utf8_lossy(&out.stdout)
    );
    err
}

/// `emulate --firmware` refuses an image whose sensor model, control step or brain settings
/// are not the scenario's, naming each difference.
#[test]
fn emulate_refuses_an_image_that_does_not_fit_the_scenario() {
    let elf = |name: &str| image(name).to_str().unwrap().to_string();
    // The chaser's program (captures and escape on) in follow-training (both off).
    let err = refused(&["emulate", "--firmware", &elf("atmega328p.elf")]);
    assert!(
        err.contains("does not fit the world of scenario `follow-training`")
            && err.contains("brain.capture_hold_ms: the image's is 2000, the world's 0")
            && err.contains("brain.escape_ms: the image's is 5000, the world's 0"),
        "{err}"
    );
    // The tone-detector chaser in multi-target, a world of receiver pairs.
    let err = refused(&[
        "emulate",
        "--firmware",
        &elf("atmega328p-tones.elf"),
        "--scenario",
        "multi-target",
    ]);
    assert!(
        err.contains("sensor model (brain.sense.model): the image senses the target with the tone detectors (`tones`), the world with the receiver pair (`pair`)"),
        "{err}"
    );
    // The image for teaching in follow-training stepped every 16 ms.
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/follow-training.toml"),
    )
    .unwrap();
    assert!(text.contains("control_step_ms = 32"));
    let fast = temp("fast-steps.toml");
    std::fs::write(
        &fast,
        text.replace("control_step_ms = 32", "control_step_ms = 16"),
    )
    .unwrap();
    let err = refused(&[
        "emulate",
        "--firmware",
        &elf("atmega328p-teach.elf"),
        "--scenario",
        fast.to_str().unwrap(),
    ]);
    assert!(
        err.contains(
            "control step (physics.control_step_ms): the image's is 32 ms, the world's 16 ms"
        ),
        "{err}"
    );
}

/// `teach --firmware` and `e3-chip` refuse the chaser's program (captures and escape on) for
/// follow-training, before anything runs.
#[test]
fn teach_and_e3_chip_refuse_an_image_that_does_not_fit_follow_training() {
    let elf = image("atmega16.elf");
    let session = temp("refused-session");
    let err = refused(&[
        "teach",
        "--port",
        "0",
        "--firmware",
        elf.to_str().unwrap(),
        "--session",
        session.to_str().unwrap(),
    ]);
    assert!(
        err.contains("brain.capture_hold_ms: the image's is 2000, the world's 0"),
        "{err}"
    );
    let err = refused(&["e3-chip", "--elf", elf.to_str().unwrap()]);
    assert!(
        err.contains("e3-chip --elf")
            && err.contains("brain.capture_hold_ms: the image's is 2000, the world's 0"),
        "{err}"
    );
}

/// `teachbots e3-chip --model tones` (E3b): the tone-detector teaching image equals its host
/// build in every figure; the receiver pair's teaching image is refused in that world.
#[test]
fn e3_chip_with_the_tone_detectors() {
    let elf = image("atmega328p-teach-tones.elf");
    let out = Command::new(BIN)
        .args(["e3-chip", "--model", "tones", "--json", "--teach-s", "40"])
        .args(["--test-s", "10", "--elf", elf.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["model"], "tones", "{v}");
    assert_eq!(v["avr_equals_host_build"], true, "{v}");
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms[1]["result"], arms[2]["result"], "{v}");
    assert!(
        v["quantisation"]
            .as_str()
            .unwrap()
            .contains("tone detector"),
        "{v}"
    );
    let pair = image("atmega328p-teach.elf");
    let err = refused(&[
        "e3-chip",
        "--model",
        "tones",
        "--elf",
        pair.to_str().unwrap(),
    ]);
    assert!(
        err.contains(
            "sensor model (brain.sense.model): the image senses the target with the receiver pair"
        ),
        "{err}"
    );
}
