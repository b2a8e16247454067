//! `teachbots emulate …` running as a user runs it, its pty's path read from the first line it
//! prints, and `teachbots robot --port PTY …` run against it. Killed when dropped.

use std::io::{BufRead, BufReader};
use std::process::{Child, ChildStdout, Command, Output, Stdio};

pub const BIN: &str = env!("CARGO_BIN_EXE_teachbots");

pub struct Emulated {
    child: Child,
    /// The pty's path.
    pub port: String,
    /// Its standard output after the first line, kept open (a closed pipe would stop it at its
    /// next line). Read by the AVR tests only.
    #[cfg_attr(not(feature = "avr"), allow(dead_code))]
    pub out: BufReader<ChildStdout>,
    /// Flags given to every `teachbots robot` before the command's own.
    robot_flags: Vec<String>,
}

impl Emulated {
    /// Start `teachbots emulate ARGS`.
    pub fn start(args: &[&str]) -> Self {
        let mut child = Command::new(BIN)
            .arg("emulate")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start teachbots emulate");
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut first = String::new();
        out.read_line(&mut first).unwrap();
        let port = first
            .trim()
            .strip_prefix("teachbots emulate: robot on ")
            .unwrap_or_else(|| panic!("first line names the pty: {first:?}"))
            .to_string();
        Self {
            child,
            port,
            out,
            robot_flags: Vec::new(),
        }
    }

    /// Give every `teachbots robot` these flags too (e.g. a longer `--timeout-ms`).
    #[cfg_attr(not(feature = "avr"), allow(dead_code))]
    pub fn robot_flags(mut self, flags: &[&str]) -> Self {
        self.robot_flags = flags.iter().map(|f| f.to_string()).collect();
        self
    }

    /// `teachbots robot --port PTY ARGS`.
    pub fn robot(&self, args: &[&str]) -> Output {
        Command::new(BIN)
            .args(["robot", "--port", &self.port])
            .args(&self.robot_flags)
            .args(args)
            .output()
            .expect("run teachbots robot")
    }

    /// `teachbots robot --port PTY ARGS`, which must succeed: its standard output.
    pub fn ok(&self, args: &[&str]) -> String {
        let out = self.robot(args);
        assert!(
            out.status.success(),
            "teachbots robot {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }
}

impl Drop for Emulated {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
