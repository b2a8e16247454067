//! The session folder: nothing of a teaching session is lost.
//!
//! ```text
//! DIR/session.json     what was taught where: format, version, scenario name, seed, and
//!                      what drove the chaser if not the simulator's brain (`chaser`)
//! DIR/scenario.toml    the scenario's text as it was (a resume does not depend on built-ins)
//! DIR/log.jsonl        one line per control step: {"t","adv","learn","s","a","r"}; {"ev":"reset"}
//! DIR/checkpoint.json  the Q-tables (teachbots-tables JSON, atomic), note "... line N ..."
//! DIR/learned.json     the learned tables, written on "save" and at exit (teachbots-tables)
//! DIR/lock             the process ID of the server using the folder (while it runs)
//! ```
//!
//! Why a log of inputs rather than a snapshot of the world: the simulator is deterministic,
//! so the teacher's button and the mode at every step are all it takes to rebuild the world,
//! the trails, the table and the statistics bit for bit (`--resume` replays the log through
//! the same [`crate::engine::Core::step`] that ran live). The log is appended by a writer
//! thread at least every [`FLUSH_EVERY`] of wall time, so SIGKILL loses at most that much; a
//! torn last line is dropped on resume. The checkpoint is a second, independent record: every
//! [`CHECKPOINT_EVERY`] the table is written atomically with the log line it belongs to, and a
//! resume checks that the replay reproduces it at that line.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use teachbots_tables::Tables;

/// The log reaches the disk at least this often (wall time).
pub const FLUSH_EVERY: Duration = Duration::from_millis(100);
/// The table checkpoint is rewritten at least this often (wall time).
pub const CHECKPOINT_EVERY: Duration = Duration::from_millis(500);

/// Format name of `session.json`.
pub const FORMAT: &str = "teachbots-teach-session";
/// Version of the session folder: 2 since the one seed scheme (`teachbots_sim::rng::seed_for`)
/// gave the chaser's starting table and the training target other seeds than version 1 did, so
/// a version-1 log no longer replays to what it recorded.
pub const VERSION: u32 = 2;

/// `session.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The scenario's name (its text is in `scenario.toml`).
    pub scenario: String,
    /// The folder the scenario file was in (its relative table paths are looked up there),
    /// or null for a built-in.
    #[serde(default)]
    pub scenario_dir: Option<String>,
    /// What drove the chaser when it was not the simulator's own brain (`teachbots teach
    /// --firmware`: the robot program on a simulated chip), in one line; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chaser: Option<String>,
}

/// One line of the log.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Line {
    /// A control step.
    Step(StepLine),
    /// An event.
    Event(EventLine),
}

/// A control step: the inputs (`adv`, `learn`) that rebuild it and what happened.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepLine {
    /// Simulated time after the step, ms.
    pub t: u64,
    /// The button held (action index), or null.
    pub adv: Option<u8>,
    /// Learning mode.
    pub learn: bool,
    /// Follow state (0..9) when following, else null.
    pub s: Option<u8>,
    /// Action taken when following, else null.
    pub a: Option<u8>,
    /// Reward given this step, or null.
    pub r: Option<i8>,
}

/// An event line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventLine {
    /// The event: `reset`.
    pub ev: Event,
}

/// Events.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Event {
    /// The teaching started over.
    Reset,
}

/// Paths of a session folder.
#[derive(Clone, Debug)]
pub struct Paths {
    /// The folder.
    pub dir: PathBuf,
}

impl Paths {
    /// The files of folder `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }
    /// `session.json`.
    pub fn header(&self) -> PathBuf {
        self.dir.join("session.json")
    }
    /// `scenario.toml`.
    pub fn scenario(&self) -> PathBuf {
        self.dir.join("scenario.toml")
    }
    /// `log.jsonl`.
    pub fn log(&self) -> PathBuf {
        self.dir.join("log.jsonl")
    }
    /// `checkpoint.json`.
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.json")
    }
    /// `learned.json`.
    pub fn learned(&self) -> PathBuf {
        self.dir.join("learned.json")
    }
}

/// The session is in use by this process while this lives: `DIR/lock` holds our process ID,
/// so a second server on the same folder is refused (two writers would interleave the log).
/// A lock left by a killed server names a process that is gone and is taken over.
pub struct Lock {
    path: PathBuf,
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Take the session folder's lock (the folder must exist).
pub fn lock(p: &Paths) -> Result<Lock> {
    let path = p.dir.join("lock");
    let me = std::process::id();
    for _ in 0..2 {
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                writeln!(f, "{me}")?;
                return Ok(Lock { path });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let pid: Option<u32> = std::fs::read_to_string(&path)
                    .ok()
                    .and_then(|t| t.trim().parse().ok());
                let alive =
                    pid.is_some_and(|pid| pid != me && Path::new(&format!("/proc/{pid}")).exists());
                if alive {
                    bail!(
                        "{}: a teaching server (process {}) is using this session; stop it first",
                        p.dir.display(),
                        pid.unwrap_or(0)
                    );
                }
                // Left by a server that is gone (killed): take it over.
                let _ = std::fs::remove_file(&path);
            }
            Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
        }
    }
    bail!("{}: could not take the session lock", path.display())
}

/// Create a new session folder (refuses one that already holds a session).
pub fn create(
    p: &Paths,
    scenario_name: &str,
    scenario_dir: Option<&Path>,
    scenario_text: &str,
    chaser: Option<&str>,
) -> Result<()> {
    if p.header().exists() {
        bail!(
            "{} already holds a teaching session: add --resume to continue it, or choose another --session folder",
            p.dir.display()
        );
    }
    std::fs::create_dir_all(&p.dir).with_context(|| format!("creating {}", p.dir.display()))?;
    let h = Header {
        format: FORMAT.into(),
        version: VERSION,
        scenario: scenario_name.into(),
        scenario_dir: scenario_dir.map(|d| d.display().to_string()),
        chaser: chaser.map(String::from),
    };
    teachbots_tables::write_atomic(&p.scenario(), scenario_text.as_bytes())?;
    File::create(p.log()).with_context(|| format!("creating {}", p.log().display()))?;
    // The header last: a folder with a header is a complete session.
    let json = serde_json::to_string_pretty(&h)? + "\n";
    teachbots_tables::write_atomic(&p.header(), json.as_bytes())?;
    Ok(())
}

/// Read a session's header.
pub fn read_header(p: &Paths) -> Result<Header> {
    let text = std::fs::read_to_string(p.header()).with_context(|| {
        format!(
            "{}: no teaching session here to resume",
            p.header().display()
        )
    })?;
    let h: Header =
        serde_json::from_str(&text).with_context(|| format!("{}", p.header().display()))?;
    if h.format == FORMAT && h.version == 1 {
        bail!(
            "{}: a session of version 1, recorded before the one seed scheme: this teachbots starts the chaser's table and the training target from other seeds, so its log cannot be replayed here (its taught tables stay readable in learned.json and checkpoint.json)",
            p.header().display()
        );
    }
    if h.format != FORMAT || h.version != VERSION {
        bail!(
            "{}: format {:?} version {}, expected {FORMAT:?} version {VERSION}",
            p.header().display(),
            h.format,
            h.version
        );
    }
    Ok(h)
}

/// The log's complete lines and the byte length they span. A torn last line (no newline, as a
/// kill mid-write leaves) is left out; a bad complete line is an error naming its number.
pub fn read_log(path: &Path) -> Result<(Vec<Line>, u64)> {
    let mut text = String::new();
    File::open(path)
        .and_then(|mut f| f.read_to_string(&mut text))
        .with_context(|| format!("reading {}", path.display()))?;
    let mut lines = Vec::new();
    let mut good = 0_u64;
    let mut rest = text.as_str();
    let mut n = 0;
    while let Some(i) = rest.find('\n') {
        n += 1;
        let l = &rest[..i];
        let line: Line = serde_json::from_str(l)
            .with_context(|| format!("{}: line {n}: {l:?}", path.display()))?;
        lines.push(line);
        good += i as u64 + 1;
        rest = &rest[i + 1..];
    }
    Ok((lines, good))
}

/// The log line number (1-based count of lines) a checkpoint's note names.
pub fn checkpoint_line(t: &Tables) -> Option<usize> {
    let rest = t.note.split("line ").nth(1)?;
    rest.split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}

/// The note written into a checkpoint.
pub fn checkpoint_note(line: usize, t_ms: u64) -> String {
    format!("teachbots teach session checkpoint: log line {line}, simulated {t_ms} ms")
}

/// What the writer thread is asked to do.
pub enum Job {
    /// Append these complete lines.
    Append(String),
    /// Rewrite the checkpoint.
    Checkpoint(Box<Tables>),
    /// Write `learned.json`; the reply says where, or the error.
    Learned(Box<Tables>, mpsc::Sender<Result<PathBuf, String>>),
    /// Make everything durable and answer.
    Sync(mpsc::Sender<()>),
}

/// Start the writer thread for a session whose log has `good_len` good bytes (the rest, a torn
/// line, is cut off first).
pub fn start_writer(p: &Paths, good_len: u64) -> Result<mpsc::Sender<Job>> {
    let log = OpenOptions::new()
        .write(true)
        .open(p.log())
        .with_context(|| format!("opening {}", p.log().display()))?;
    log.set_len(good_len)?;
    let mut log = OpenOptions::new().append(true).open(p.log())?;
    let (tx, rx) = mpsc::channel::<Job>();
    let paths = p.clone();
    std::thread::Builder::new()
        .name("session-writer".into())
        .spawn(move || {
            for w in rx {
                match w {
                    Job::Append(s) => {
                        if let Err(e) = log.write_all(s.as_bytes()).and_then(|()| log.sync_data()) {
                            eprintln!("teachbots teach: writing {}: {e}", paths.log().display());
                        }
                    }
                    Job::Checkpoint(t) => {
                        if let Err(e) = teachbots_tables::save(&paths.checkpoint(), &t) {
                            eprintln!("teachbots teach: {e}");
                        }
                    }
                    Job::Learned(t, reply) => {
                        let path = paths.learned();
                        let r = teachbots_tables::save(&path, &t)
                            .map(|()| path)
                            .map_err(|e| e.to_string());
                        let _ = reply.send(r);
                    }
                    Job::Sync(reply) => {
                        let _ = log.sync_all();
                        let _ = reply.send(());
                    }
                }
            }
        })?;
    Ok(tx)
}
