//! `teachbots robot`: talk to a robot (or `teachbots emulate`) over a serial port.
//! `robot teach` is a teaching session with the robot as its pupil ([`pupil::LinkPupil`]).

mod pupil;

use pupil::LinkPupil;

use std::io::{Read as _, Write as _};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use teachbots_brain::{Behaviour, FollowAction, FollowState, Lights, Mode};
use teachbots_lab::lesson::{Lesson, Pupil, Tally, states_like_expert};
use teachbots_lab::teacher::Remote;
use teachbots_link::client::Client;
use teachbots_link::serial;
use teachbots_link::wire::{StateReport, TABLE_IMAGE_LEN, TableImage};
use teachbots_tables::Tables;

/// The longest a robot program takes to save a table image in its EEPROM: one byte of its
/// record (magic, version, sequence number, the image, CRC-16; `crates/onboard/src/store.rs`) per
/// 32 ms control step.
const SAVE_MS: u64 = (3 + TABLE_IMAGE_LEN as u64 + 2) * 32;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The serial port: a device such as /dev/ttyUSB0, or the path `teachbots emulate` printed.
    #[arg(long)]
    port: String,
    /// Baud rate.
    #[arg(long, default_value_t = serial::DEFAULT_BAUD, value_parser = crate::num::int(1, u32::MAX))]
    baud: u32,
    /// How long to wait for each reply, in ms (a request is sent up to 4 times).
    #[arg(long, default_value_t = 250, value_parser = crate::num::int(10_u64, 10_000))]
    timeout_ms: u64,
    #[command(subcommand)]
    command: Cmd,
}

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    /// Ask the robot who it is (ID, protocol version, mode).
    Hello,
    /// Switch between learning mode (the follow table learns from advice) and test mode.
    Mode {
        #[arg(value_enum)]
        mode: ModeArg,
    },
    /// Send the teacher's advice: an action, or `none` to withdraw it.
    Advise {
        #[arg(value_enum)]
        action: ActionArg,
        /// How long the advice holds, in ms (0: until the next advice).
        #[arg(long, default_value_t = 0, value_parser = crate::num::int(0, u16::MAX))]
        hold_ms: u16,
    },
    /// Tell the robot you moved it or its target by hand: the follow segment in progress
    /// ends unrewarded, as a simulated chaser's does when the world jumps.
    Jumped,
    /// Print the robot's last control step: behaviour, state, action, lights, reward.
    State,
    /// Read both Q-tables out (to a teachbots Q-table file, or as JSON on standard output).
    Dump {
        /// Write the file here (atomically).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write Q-tables from a teachbots Q-table file into the robot, then read them back.
    Load { file: PathBuf },
    /// Remote control: keys send advice, the robot's lights are shown.
    Teach,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ModeArg {
    /// The follow table learns from the teacher's advice (the paper's learning mode).
    Learn,
    /// Nothing learns; the robot acts on its tables (the paper's test mode).
    Test,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ActionArg {
    Right,
    Left,
    Forward,
    Stop,
    None,
}

impl ActionArg {
    fn action(self) -> Option<FollowAction> {
        match self {
            Self::Right => Some(FollowAction::TurnRight),
            Self::Left => Some(FollowAction::TurnLeft),
            Self::Forward => Some(FollowAction::Forward),
            Self::Stop => Some(FollowAction::Stop),
            Self::None => None,
        }
    }
}

type Port = Client<Box<dyn serialport::SerialPort>>;

pub fn run(a: Args) -> anyhow::Result<()> {
    let port = serial::open(&a.port, a.baud)
        .with_context(|| format!("cannot open serial port {} at {} baud", a.port, a.baud))?;
    let mut c = Client::new(port);
    c.timeout = Duration::from_millis(a.timeout_ms);
    let name = a.port.clone();
    let r = command(&mut c, &a.port, a.command);
    let stats = c.stats();
    r.with_context(|| {
        if stats.bad_frames == 0 && stats.retries == 0 {
            format!("robot on {name}")
        } else {
            format!(
                "robot on {name} ({} bad frame(s), {} retries)",
                stats.bad_frames, stats.retries
            )
        }
    })
}

fn command(c: &mut Port, port: &str, cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Hello => {
            let i = c.hello()?;
            println!(
                "robot {} on {port}: protocol {}, {}; {}",
                i.robot_id,
                i.version,
                mode_name(i.mode),
                i.tables.describe()
            );
            if i.tables.fell_back() {
                println!("warning: the robot lost its stored tables and runs on its defaults");
            }
        }
        Cmd::Mode { mode } => {
            let m = match mode {
                ModeArg::Learn => Mode::LEARN_FOLLOW,
                ModeArg::Test => Mode::TEST,
            };
            let step = c.set_mode(m)?;
            println!("{} from step {step}", mode_name(m));
        }
        Cmd::Advise { action, hold_ms } => {
            let step = c.advise(action.action(), hold_ms)?;
            println!(
                "advice `{}` received at step {step}, acts from step {}",
                action_name(action.action()),
                step.wrapping_add(1)
            );
        }
        Cmd::Jumped => {
            let step = c.jumped()?;
            println!("jump received at step {step}: the segment in progress ends unrewarded");
        }
        Cmd::State => println!("{}", describe(&c.state()?)),
        Cmd::Dump { out } => {
            let info = c.hello()?;
            let (avoid, follow) = c.read_tables()?.tables();
            let t = Tables::both(
                avoid,
                follow,
                format!("read out of robot {} over {port}", info.robot_id),
            );
            match out {
                Some(p) => {
                    teachbots_tables::save(&p, &t)?;
                    println!("{}: both tables, {}", p.display(), t.checksum_text());
                }
                None => print!("{}", t.to_json()),
            }
        }
        Cmd::Load { file } => {
            let t = teachbots_tables::load(&file)?;
            let kept: Vec<&str> = [
                t.avoid.is_none().then_some("avoid"),
                t.follow.is_none().then_some("follow"),
            ]
            .into_iter()
            .flatten()
            .collect();
            let now = c.read_tables()?.tables();
            let avoid = t.avoid.unwrap_or(now.0);
            let follow = t.follow.unwrap_or(now.1);
            let img = TableImage::of(&avoid, &follow);
            c.write_tables(&img)?;
            let back = c.read_tables()?;
            if back != img {
                bail!("read back after loading {} differs", file.display());
            }
            let t = Tables::both(avoid, follow, "");
            print!(
                "loaded {} and read it back: {}",
                file.display(),
                t.checksum_text()
            );
            if kept.is_empty() {
                println!();
            } else {
                println!(" (the robot's own {} table kept)", kept.join(" and "));
            }
            // The program saves one EEPROM byte per control step (crates/onboard/src/store.rs): a
            // reset before the record is complete keeps the previous save, not this one.
            println!(
                "the robot saves them in its EEPROM one byte per control step: keep it on for {} s",
                SAVE_MS.div_ceil(1000)
            );
        }
        Cmd::Teach => teach(c, port)?,
    }
    Ok(())
}

fn mode_name(m: Mode) -> &'static str {
    match (m.learn_avoid, m.learn_follow) {
        (false, false) => "test mode",
        (false, true) => "learning mode (follow)",
        (true, false) => "learning mode (avoid)",
        (true, true) => "learning mode (avoid and follow)",
    }
}

fn action_name(a: Option<FollowAction>) -> &'static str {
    a.map_or("none", |a| a.name())
}

fn lights_text(l: Lights) -> String {
    let names = [
        (Lights::TARGET, "target"),
        (Lights::LEFT, "left"),
        (Lights::RIGHT, "right"),
        (Lights::CLOSE, "close"),
        (Lights::FAR, "far"),
        (Lights::CAPTURE, "capture"),
    ];
    names
        .iter()
        .map(|&(bit, n)| format!("{}{n}", if l.is_on(bit) { "●" } else { "·" }))
        .collect::<Vec<_>>()
        .join(" ")
}

fn describe(s: &StateReport) -> String {
    let (behaviour, state, action) = match s.behaviour {
        Behaviour::Follow => (
            "follow",
            FollowState::from_index(usize::from(s.state))
                .label()
                .to_string(),
            FollowAction::from_index(usize::from(s.action)).map_or("?", |a| a.name()),
        ),
        Behaviour::Avoid => (
            "avoid",
            format!("sensors {:04b}", s.state),
            ["right", "left", "forward"]
                .get(usize::from(s.action))
                .copied()
                .unwrap_or("?"),
        ),
        Behaviour::Captured => ("captured", String::new(), "stop"),
    };
    let reward = s
        .reward
        .map(|r| format!(" reward {r:+}"))
        .unwrap_or_default();
    format!(
        "step {} | {} | {behaviour} {state} -> {action}{} | lights {} | wheels {:+} {:+}{reward}",
        s.step,
        mode_name(s.mode),
        if s.advised { " (advised)" } else { "" },
        lights_text(s.lights),
        s.motor.left,
        s.motor.right,
    )
}

/// The terminal in raw mode (keys arrive one by one, unechoed) while this lives.
struct RawTerminal {
    saved: Option<nix::sys::termios::Termios>,
}

impl RawTerminal {
    fn new() -> Self {
        use nix::sys::termios::{SetArg, cfmakeraw, tcgetattr, tcsetattr};
        let stdin = 0;
        let saved = tcgetattr(stdin).ok();
        if let Some(s) = &saved {
            let mut raw = s.clone();
            cfmakeraw(&mut raw);
            // Keep output processing so that "\n" still starts a new line.
            raw.output_flags |= nix::sys::termios::OutputFlags::OPOST;
            let _ = tcsetattr(stdin, SetArg::TCSANOW, &raw);
        }
        Self { saved }
    }
}

impl Drop for RawTerminal {
    fn drop(&mut self) {
        if let Some(s) = &self.saved {
            let _ = nix::sys::termios::tcsetattr(0, nix::sys::termios::SetArg::TCSANOW, s);
        }
    }
}

enum Key {
    Advise(Option<FollowAction>),
    Mode(Mode),
    Quit,
}

/// Keys from bytes (arrow keys are `ESC [ A..D`).
fn keys(bytes: &[u8]) -> Vec<Key> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        i += 1;
        let k = match b {
            0x1b if bytes.get(i) == Some(&b'[') => {
                let k = bytes.get(i + 1).copied();
                i += 2;
                match k {
                    Some(b'A') => Key::Advise(Some(FollowAction::Forward)),
                    Some(b'B') => Key::Advise(Some(FollowAction::Stop)),
                    Some(b'C') => Key::Advise(Some(FollowAction::TurnRight)),
                    Some(b'D') => Key::Advise(Some(FollowAction::TurnLeft)),
                    _ => continue,
                }
            }
            b'w' | b'k' => Key::Advise(Some(FollowAction::Forward)),
            b'a' | b'h' => Key::Advise(Some(FollowAction::TurnLeft)),
            b'd' | b'l' => Key::Advise(Some(FollowAction::TurnRight)),
            b's' | b'j' | b' ' => Key::Advise(Some(FollowAction::Stop)),
            b'n' => Key::Advise(None),
            b'L' => Key::Mode(Mode::LEARN_FOLLOW),
            b'T' => Key::Mode(Mode::TEST),
            b'q' | 3 | 4 => Key::Quit,
            _ => continue,
        };
        out.push(k);
    }
    out
}

/// The terminal remote: the keys are the remote's buttons, the robot is the pupil of the
/// lab's teaching session ([`Lesson`] over a [`LinkPupil`]), so the figures it prints are the
/// page's and the lab's, by the same rules.
fn teach(c: &mut Port, port: &str) -> anyhow::Result<()> {
    let pupil = LinkPupil::connect(c)?;
    println!(
        "teaching robot {} on {port}: arrows or w/a/s/d (space = stop) advise, n withdraws;",
        pupil.robot_id()
    );
    println!("L = learning mode, T = test mode, q quits.");
    let mut lesson = Lesson::new(pupil);
    let remote = Remote::new();
    let mut teacher = remote.clone();
    let raw = RawTerminal::new();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut stdin = std::io::stdin();
        let mut buf = [0_u8; 16];
        loop {
            match stdin.read(&mut buf) {
                Ok(0) | Err(_) => {
                    let _ = tx.send(vec![b'q']);
                    return;
                }
                Ok(n) => {
                    if tx.send(buf[..n].to_vec()).is_err() {
                        return;
                    }
                }
            }
        }
    });
    let mut out = std::io::stdout();
    let mut last_draw = Instant::now() - Duration::from_secs(1);
    let mut shown = Shown::default();
    let result = (|| -> anyhow::Result<()> {
        loop {
            while let Ok(bytes) = rx.try_recv() {
                for k in keys(&bytes) {
                    match k {
                        Key::Quit => return Ok(()),
                        Key::Advise(a) => remote.press(a),
                        Key::Mode(m) => lesson.pupil_mut().set_learning(m.learn_follow)?,
                    }
                }
            }
            lesson.step(&mut teacher)?;
            if let Some(line) = shown.news(lesson.tally(), lesson.pupil()) {
                write!(out, "\r\x1b[K{line}\n")?;
                last_draw = Instant::now() - Duration::from_secs(1);
            }
            if last_draw.elapsed() >= Duration::from_millis(100) {
                last_draw = Instant::now();
                write!(
                    out,
                    "\r\x1b[K{} | advice {}",
                    describe(lesson.pupil().report()),
                    action_name(remote.held())
                )?;
                out.flush()?;
            }
        }
    })();
    let released = lesson.pupil_mut().release();
    drop(raw);
    println!();
    println!("{}", session_line(lesson.tally(), lesson.pupil()));
    result.and(released)
}

/// The session's figures in one line (the page's: time taught, states met, states like the
/// expert, the criterion, the rewards).
fn session_line<T: std::io::Read + std::io::Write>(t: &Tally, p: &LinkPupil<'_, T>) -> String {
    let like = p
        .table()
        .map_or("?".to_string(), |t| states_like_expert(&t).to_string());
    let criterion = t.criterion_ms.map_or("not reached".to_string(), |ms| {
        format!("reached at {:.3} s", ms as f64 / 1000.0)
    });
    let unseen = match p.unseen_steps() {
        0 => String::new(),
        n => format!(" | {n} steps unseen (their rewards not counted)"),
    };
    format!(
        "session: taught {:.1} s | states met {}/9 | like expert {like}/9 | criterion {criterion} | rewards {} (sum {:+}){unseen}",
        t.taught_ms as f64 / 1000.0,
        t.met_count(),
        t.rewards,
        t.reward_sum,
    )
}

/// What the session lines said last: a new line when a state is met, the criterion is
/// reached, the mode changes or another 10 s were taught.
#[derive(Default)]
struct Shown {
    met: usize,
    criterion: bool,
    learning: Option<bool>,
    taught_10s: u64,
}

impl Shown {
    fn news<T: std::io::Read + std::io::Write>(
        &mut self,
        t: &Tally,
        p: &LinkPupil<'_, T>,
    ) -> Option<String> {
        let now = Self {
            met: t.met_count(),
            criterion: t.criterion_ms.is_some(),
            learning: Some(p.learning()),
            taught_10s: t.taught_ms / 10_000,
        };
        let changed = now.met != self.met
            || now.criterion != self.criterion
            || now.learning != self.learning
            || now.taught_10s != self.taught_10s;
        *self = now;
        changed.then(|| session_line(t, p))
    }
}
