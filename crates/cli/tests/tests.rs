//! End-to-end tests of the `teachbots` binary (one binary, as ripgrep does).

// The robot program's AVR image on simavr behind a pty (`--features avr`).
#[cfg(feature = "avr")]
mod avr_link;
// `teachbots bench sim`: one-core and pool figures side by side, whatever --threads says.
mod bench;
// `teachbots emulate` started as a user starts it, and `teachbots robot` against its pty.
mod emulated;
// `teachbots export`: formats, refusals, exit codes.
mod export;
// `teachbots report`: a recorded session replayed to the page's criterion time.
mod report;
// Numbers on the command line: limits said, no panics, long values not echoed.
mod numbers;
// `teachbots run` refuses a bad lab section of its scenario.
mod run;
// `teachbots emulate` on the simulated world and `teachbots robot` talking to it over its pty;
// the terminal remote (`robot teach`) driven in tmux.
mod robot_link;
// `teachbots teach`: flags, a real start, Ctrl-C/SIGTERM saves a table `export` reads.
mod teach;

use std::process::{Command, Output};

/// Run the built `teachbots` binary with arguments.
pub fn teachbots(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_teachbots"))
        .args(args)
        .output()
        .expect("running teachbots")
}

/// A fresh temporary folder for one test.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("teachbots-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
