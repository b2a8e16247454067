//! The two link commands end to end, as a user runs them: `teachbots emulate` (the simulated
//! follow-training world) prints its pty path; `teachbots robot --port PATH ...` talks to it.

use std::path::PathBuf;
use std::process::Command;

use teachbots_brain::{QTable, XorShift32};
use teachbots_tables::Tables;

use crate::emulated::{BIN, Emulated};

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
    let emu = Emulated::start(&["--tables", start.to_str().unwrap(), "--steps", "20000"]);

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
    assert!(said.contains("keep it on for 3 s"), "{said}");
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
    let said = emu.ok(&["jumped"]);
    assert!(
        said.contains("segment in progress ends unrewarded"),
        "{said}"
    );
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

    let emu = Emulated::start(&["--scenario", "stand-in", "--steps", "20000"]);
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

/// A tmux server of this test's own (its socket named after the process), killed at the end.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn new() -> Self {
        let t = Self {
            socket: format!("teachbots-test-{}", std::process::id()),
        };
        assert!(
            Command::new("tmux")
                .arg("-V")
                .output()
                .is_ok_and(|o| o.status.success()),
            "tmux is missing: scripts/test installs it (apt-get install -y tmux)"
        );
        t
    }

    fn run(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .args(["-L", &self.socket])
            .args(args)
            .output()
            .expect("run tmux");
        assert!(
            out.status.success(),
            "tmux {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// What the pane shows.
    fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", "teach"])
    }

    /// Wait until the pane shows `what` (at most 10 s); the screen.
    fn wait_for(&self, what: &str) -> String {
        self.wait_until(what, |s| s.contains(what))
    }

    /// Wait until the pane passes `ok` (at most 10 s; `what` says what for the failure).
    fn wait_until(&self, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let start = std::time::Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            assert!(
                start.elapsed().as_secs() < 10,
                "the pane never showed {what}; it shows:\n{s}"
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "teach"];
        args.extend_from_slice(keys);
        self.run(&args);
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .output();
    }
}

/// The terminal remote, as a person uses it: `teachbots robot teach` in a terminal (tmux), the
/// emulated robot behind its pty. Keys switch modes and give advice; the screen shows what the
/// robot reports back; what reached the robot is read out afterwards.
#[test]
fn the_terminal_remote_teaches_the_emulated_robot() {
    let start = temp("teach-start.json");
    teachbots_tables::save(&start, &tables(3)).unwrap();
    let emu = Emulated::start(&["--tables", start.to_str().unwrap(), "--steps", "200000"]);
    let tmux = Tmux::new();
    let cmd = format!(
        "{BIN} robot --port {} teach; echo \"teach exited with $?\"; sleep 60",
        emu.port
    );
    tmux.run(&[
        "new-session",
        "-d",
        "-s",
        "teach",
        "-x",
        "230",
        "-y",
        "12",
        &cmd,
    ]);
    let s = tmux.wait_for("teaching robot 0 on");
    assert!(s.contains("q quits"), "{s}");
    // The state line comes every 100 ms: test mode (the robot's mode at start), no advice.
    tmux.wait_for("| test mode |");
    tmux.wait_for("advice none");

    // L: learning mode, on the robot (its own report says so).
    tmux.keys(&["L"]);
    tmux.wait_for("| learning mode (follow) |");
    // ↑ (the terminal sends ESC [ A): forward advised; the robot reports its action as advised.
    tmux.keys(&["Up"]);
    tmux.wait_for("advice forward");
    let s = tmux.wait_for("(advised)");
    assert!(
        s.contains("-> forward (advised)"),
        "the robot did not act on the advice:\n{s}"
    );
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // a, d, space: left, right, stop.
    for (key, name) in [("a", "left"), ("d", "right"), ("Space", "stop")] {
        tmux.keys(&[key]);
        tmux.wait_for(&format!("advice {name}"));
        tmux.wait_for(&format!("-> {name} (advised)"));
        std::thread::sleep(std::time::Duration::from_millis(700));
    }
    // n withdraws the advice: the robot decides alone again.
    tmux.keys(&["n"]);
    tmux.wait_until("a state line without advice", |s| {
        s.lines()
            .any(|l| l.contains("advice none") && !l.contains("(advised)"))
    });
    // T: test mode again.
    tmux.keys(&["T"]);
    tmux.wait_for("| test mode |");
    // q quits cleanly, and the terminal is left as it was (the shell's line starts fresh).
    tmux.keys(&["q"]);
    let s = tmux.wait_for("teach exited with 0");
    assert!(
        s.lines().any(|l| l.starts_with("teach exited with 0")),
        "the terminal was not restored:\n{s}"
    );

    // What reached the robot: taught in learning mode, its follow table changed; the advice
    // was withdrawn on the way out.
    let dumped = temp("teach-dumped.json");
    emu.ok(&["dump", "--out", dumped.to_str().unwrap()]);
    let after = teachbots_tables::load(&dumped).unwrap();
    assert_eq!(after.avoid, tables(3).avoid, "avoidance was not taught");
    assert_ne!(
        after.follow,
        tables(3).follow,
        "the advice taught the follow table nothing"
    );
    let state = emu.ok(&["state"]);
    assert!(
        state.contains("test mode") && !state.contains("(advised)"),
        "{state}"
    );
}

/// Built without the `avr` feature (the main build: no AVR packages needed), `--firmware`
/// says what to install and how to build.
#[cfg(not(feature = "avr"))]
#[test]
fn emulate_firmware_without_the_avr_feature_says_how_to_get_it() {
    let out = Command::new(BIN)
        .args(["emulate", "--firmware", "firmware/target/atmega328p.elf"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("libsimavr-dev") && err.contains("--features avr"),
        "{err}"
    );
}

/// The emulated robot is the robot program itself, so a world must fit one of its builds:
/// a scenario whose brain settings no chaser program runs with is refused, naming the setting,
/// and so is one whose first chaser does not have the program's ID.
#[test]
fn emulate_refuses_a_world_no_robot_program_fits() {
    let stand_in = teachbots_sim::Scenario::builtin_text("stand-in").unwrap();
    let run = |name: &str, text: String| {
        let path = temp(name);
        std::fs::write(&path, text).unwrap();
        let out = Command::new(BIN)
            .args([
                "emulate",
                "--steps",
                "1",
                "--scenario",
                path.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{name}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let lock = stand_in.replace("lock_limit_ms = 20000", "lock_limit_ms = 12345");
    assert_ne!(lock, stand_in, "the setting is in the file");
    let err = run("lock.toml", lock);
    assert!(
        err.contains("fits none") && err.contains("brain.lock_limit_ms") && err.contains("12345"),
        "{err}"
    );
    let id = stand_in.replace("kind = \"chaser\"\nid = 0", "kind = \"chaser\"\nid = 1");
    assert_ne!(id, stand_in, "the ID is in the file");
    let err = run("id.toml", id);
    assert!(err.contains("has ID 1") && err.contains("is 0"), "{err}");
}
