//! The two link commands end to end, as a user runs them: `teachbots emulate` (the simulated
//! follow-training world) prints its pty path; `teachbots robot --port PATH ...` talks to it.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};

use teachbots_brain::{QTable, XorShift32};
use teachbots_tables::Tables;

const BIN: &str = env!("CARGO_BIN_EXE_teachbots");

struct Emulator {
    child: Child,
    port: String,
}

impl Emulator {
    fn start(args: &[&str]) -> Self {
        let mut child = Command::new(BIN)
            .arg("emulate")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start teachbots emulate");
        let mut first = String::new();
        BufReader::new(child.stdout.as_mut().unwrap())
            .read_line(&mut first)
            .unwrap();
        let port = first
            .trim()
            .strip_prefix("teachbots emulate: robot on ")
            .unwrap_or_else(|| panic!("first line names the pty: {first:?}"))
            .to_string();
        Self { child, port }
    }

    fn robot(&self, args: &[&str]) -> Output {
        Command::new(BIN)
            .args(["robot", "--port", &self.port])
            .args(args)
            .output()
            .expect("run teachbots robot")
    }

    fn ok(&self, args: &[&str]) -> String {
        let out = self.robot(args);
        assert!(
            out.status.success(),
            "teachbots robot {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("teachbots-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn tables(seed: u32) -> Tables {
    let mut rng = XorShift32::new(seed);
    let avoid = QTable::randomized(&mut rng, 200);
    let follow = QTable::randomized(&mut rng, 200);
    Tables::both(avoid, follow, format!("test tables {seed}"))
}

fn same_tables(a: &Tables, b: &Tables) -> bool {
    a.avoid == b.avoid && a.follow == b.follow
}

#[test]
fn dump_load_advise_against_the_emulated_robot_in_the_simulated_world() {
    let start = temp("start.json");
    teachbots_tables::save(&start, &tables(1)).unwrap();
    let emu = Emulator::start(&["--tables", start.to_str().unwrap(), "--steps", "20000"]);

    let hello = emu.ok(&["hello"]);
    assert!(hello.starts_with("robot 0 on /dev/"), "{hello}");
    assert!(hello.contains("test mode"), "{hello}");

    // dump returns exactly the tables the robot was started with.
    let dumped = temp("dumped.json");
    emu.ok(&["dump", "--out", dumped.to_str().unwrap()]);
    assert!(same_tables(
        &teachbots_tables::load(&dumped).unwrap(),
        &tables(1)
    ));

    // load then dump round-trips.
    let other = temp("other.json");
    teachbots_tables::save(&other, &tables(2)).unwrap();
    let said = emu.ok(&["load", other.to_str().unwrap()]);
    assert!(said.contains("read it back"), "{said}");
    let back = temp("back.json");
    emu.ok(&["dump", "--out", back.to_str().unwrap()]);
    assert!(same_tables(
        &teachbots_tables::load(&back).unwrap(),
        &tables(2)
    ));
    assert!(!same_tables(&tables(1), &tables(2)));

    // Learning mode, advice, and the report shows it.
    assert!(emu.ok(&["mode", "learn"]).contains("learning mode"));
    let said = emu.ok(&["advise", "stop"]);
    assert!(said.contains("acts from step"), "{said}");
    std::thread::sleep(std::time::Duration::from_millis(100));
    let state = emu.ok(&["state"]);
    assert!(state.contains("learning mode (follow)"), "{state}");
    emu.ok(&["advise", "none"]);
    emu.ok(&["mode", "test"]);
}

#[test]
fn errors_name_the_port_and_the_file() {
    let out = Command::new(BIN)
        .args(["robot", "--port", "/dev/teachbots-no-such-port", "hello"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/dev/teachbots-no-such-port"), "{err}");

    let emu = Emulator::start(&["--stand-in", "--steps", "20000"]);
    let bad = temp("bad.json");
    std::fs::write(
        &bad,
        "{ \"format\": \"teachbots-qtables\", \"version\": 1,\n  oops }",
    )
    .unwrap();
    let out = emu.robot(&["load", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&*bad.to_string_lossy()) && err.contains(":2:"),
        "{err}"
    );

    // Usage errors exit with 2.
    let out = emu.robot(&["advise", "sideways"]);
    assert_eq!(out.status.code(), Some(2));
}
