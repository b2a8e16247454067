//! # teachbots-web — the teaching page
//!
//! A person teaches the simulated chaser to follow, as the paper's teacher did with the real
//! robot: watching its lights (target left / right, too close / too far) and holding a remote
//! button (turn right, turn left, forward, stop). `teachbots teach` serves a local page
//! (axum + one WebSocket per tab); the simulation runs on its own thread at real time × speed.
//!
//! Why this shape:
//! * **One engine thread** owns the world ([`engine`]); sockets only send it commands. A
//!   new button pulls the next control step forward, so the brain acts on it about a
//!   millisecond after it arrives (measured: `latency_us` in every frame).
//! * **Nothing lost** ([`session`]): a log of every step's inputs, appended at least every
//!   100 ms, and an atomic table checkpoint; the simulator is deterministic, so `--resume`
//!   replays the log to the exact state.
//! * **Safe by default** ([`server`]): loopback only unless asked, a token beyond it, own-Origin
//!   WebSockets, bounded messages, and an error reply (never a crash) for anything malformed.
//! * **No build step**: the page is hand-written HTML/CSS/JS embedded with `include_str!`.
#![deny(missing_docs)]

pub mod engine;
pub mod lesson;
pub mod protocol;
pub mod server;
pub mod session;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicU64;
use std::sync::{Mutex, mpsc};

use anyhow::{Context, Result, bail};
use teachbots_sim::Scenario;
use tokio::sync::{broadcast, oneshot};

use engine::{Cmd, EngineOpts};
use lesson::PageLesson;
use session::Paths;

/// What `teachbots teach` was asked for.
#[derive(Clone, Debug)]
pub struct Options {
    /// A built-in scenario name or a scenario file.
    pub scenario: String,
    /// Where to listen. Anything but a loopback address requires a token.
    pub bind: IpAddr,
    /// Port (0: any free one).
    pub port: u16,
    /// Speed × real time, 0.25..=4.
    pub speed: f64,
    /// The session folder.
    pub session: PathBuf,
    /// Continue the session in the folder.
    pub resume: bool,
    /// Who drives the chaser (None: its own brain; `teachbots teach --firmware`: a
    /// simulated chip).
    pub slot: Option<lesson::ChaserSlot>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            scenario: "follow-training".into(),
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: 8765,
            speed: 1.0,
            session: PathBuf::from("teach-session"),
            resume: false,
            slot: None,
        }
    }
}

/// What a resume found.
#[derive(Clone, Debug, Default)]
pub struct Resumed {
    /// Log lines replayed.
    pub lines: usize,
    /// Simulated time reached, ms.
    pub t_ms: u64,
    /// The checkpoint's line, checked against the replay (None: no checkpoint yet).
    pub checkpoint_line: Option<usize>,
    /// A torn last line was dropped (bytes).
    pub dropped_bytes: u64,
}

/// Open (or create) the session: the core at the state the log reaches.
pub fn open_session(opts: &Options) -> Result<(PageLesson, Paths, u64, Option<Resumed>)> {
    let paths = Paths::new(&opts.session);
    if opts.resume {
        if paths.dir.join("lock").exists() {
            // Refuse a folder that a live server is using (the lock is taken in `start`).
            drop(session::lock(&paths)?);
        }
        let h = session::read_header(&paths)?;
        let text = std::fs::read_to_string(paths.scenario())
            .with_context(|| format!("reading {}", paths.scenario().display()))?;
        let label = paths.scenario().display().to_string();
        let dir = h.scenario_dir.as_deref().map(Path::new);
        let scenario = Scenario::from_toml(&text, &label, dir)?;
        let mut core = PageLesson::with_slot(scenario, opts.slot.clone())?;
        let (lines, good) = session::read_log(&paths.log())?;
        let size = std::fs::metadata(paths.log())?.len();
        let cp = match teachbots_tables::load(&paths.checkpoint()) {
            Ok(t) => session::checkpoint_line(&t).map(|n| (n, t)),
            Err(_) if !paths.checkpoint().exists() => None,
            Err(e) => return Err(e.into()),
        };
        if let Some((n, _)) = &cp {
            if *n > lines.len() {
                bail!(
                    "{}: the checkpoint is at log line {n} but the log has only {} lines",
                    paths.dir.display(),
                    lines.len()
                );
            }
        }
        for (i, l) in lines.iter().enumerate() {
            core.replay(l)?;
            if let Some((n, t)) = &cp {
                if *n == i + 1 && t.follow.as_ref() != Some(core.follow_table()) {
                    bail!(
                        "{}: the replayed table at log line {n} differs from the checkpoint (was the session recorded by another version of teachbots? The log and learned.json are kept; start a new session with another --session folder)",
                        paths.dir.display()
                    );
                }
            }
        }
        let r = Resumed {
            lines: lines.len(),
            t_ms: core.world().time_ms(),
            checkpoint_line: cp.map(|(n, _)| n),
            dropped_bytes: size - good,
        };
        Ok((core, paths, good, Some(r)))
    } else {
        let (text, dir) = match Scenario::builtin_text(&opts.scenario) {
            Some(t) => (t.to_owned(), None),
            None => {
                let p = Path::new(&opts.scenario);
                let t = std::fs::read_to_string(p).with_context(|| {
                    format!(
                        "{}: neither a built-in scenario nor a readable file",
                        opts.scenario
                    )
                })?;
                (t, p.parent().map(Path::to_owned))
            }
        };
        // Parse before creating anything, so a bad scenario leaves no folder behind.
        let scenario = Scenario::resolve(&opts.scenario)?;
        let core = PageLesson::with_slot(scenario.clone(), opts.slot.clone())?;
        session::create(
            &paths,
            &scenario.name,
            dir.as_deref(),
            &text,
            core.slot_holds(),
        )?;
        Ok((core, paths, 0, None))
    }
}

/// A running server.
pub struct Running {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The URL to open (with the token when one is needed).
    pub url: String,
    /// The token (bound beyond the loopback).
    pub token: Option<String>,
    /// What a resume found.
    pub resumed: Option<Resumed>,
    /// The session folder.
    pub session: PathBuf,
    cmds: mpsc::Sender<Cmd>,
    server: tokio::task::JoinHandle<()>,
    stop: Option<oneshot::Sender<()>>,
    lock: Option<session::Lock>,
}

impl Running {
    /// Stop: flush the log, write the checkpoint and `learned.json`, close the sockets.
    pub async fn shutdown(mut self) {
        let (tx, rx) = oneshot::channel();
        if self.cmds.send(Cmd::Shutdown(tx)).is_ok() {
            let _ = rx.await;
        }
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let _ = (&mut self.server).await;
        drop(self.lock.take());
    }
}

fn token() -> String {
    use std::io::Read;
    let mut b = [0_u8; 16];
    let ok = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut b))
        .is_ok();
    if !ok {
        // No /dev/urandom: std's randomly keyed hasher, twice.
        use std::hash::{BuildHasher, Hasher};
        for (i, c) in b.chunks_mut(8).enumerate() {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_usize(i);
            c.copy_from_slice(&h.finish().to_le_bytes());
        }
    }
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Open the session and start serving on the current tokio runtime.
pub async fn start(opts: Options) -> Result<Running> {
    if !(protocol::SPEED_RANGE.0..=protocol::SPEED_RANGE.1).contains(&opts.speed) {
        bail!(
            "--speed {} is outside {}..={}",
            opts.speed,
            protocol::SPEED_RANGE.0,
            protocol::SPEED_RANGE.1
        );
    }
    let listener = tokio::net::TcpListener::bind(SocketAddr::new(opts.bind, opts.port))
        .await
        .with_context(|| format!("listening on {}:{}", opts.bind, opts.port))?;
    let addr = listener.local_addr()?;
    let (core, paths, good, resumed) = open_session(&opts)?;
    let lock = session::lock(&paths)?;
    let writer = session::start_writer(&paths, good)?;
    let (frames, _) = broadcast::channel(256);
    let cmds = engine::spawn(
        core,
        writer,
        frames.clone(),
        EngineOpts { speed: opts.speed },
    )?;
    let token = (!opts.bind.is_loopback()).then(token);
    let app = Arc::new(server::App {
        cmds: cmds.clone(),
        frames,
        controller: Mutex::new(None),
        next_id: AtomicU64::new(1),
        token: token.clone(),
        hosts: server::hosts_for(addr),
    });
    let host = match addr {
        SocketAddr::V4(a) if a.ip().is_unspecified() => format!("127.0.0.1:{}", a.port()),
        SocketAddr::V4(a) => format!("{}:{}", a.ip(), a.port()),
        SocketAddr::V6(a) => format!("[{}]:{}", a.ip(), a.port()),
    };
    let url = match &token {
        Some(t) => format!("http://{host}/?token={t}"),
        None => format!("http://{host}/"),
    };
    let (stop, stopped) = oneshot::channel::<()>();
    let router = server::router(app);
    let server = tokio::spawn(async move {
        let _ = axum::serve(listener, router)
            .with_graceful_shutdown(async move {
                let _ = stopped.await;
            })
            .await;
    });
    Ok(Running {
        addr,
        url,
        token,
        resumed,
        session: paths.dir,
        cmds,
        server,
        stop: Some(stop),
        lock: Some(lock),
    })
}

/// `teachbots teach`: serve until Ctrl-C (or SIGTERM), then save. `ready` is called once
/// the server listens (the CLI prints the URL and opens a browser there).
pub fn run(opts: Options, ready: impl FnOnce(&Running)) -> Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let running = start(opts).await?;
        ready(&running);
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r?,
            _ = term.recv() => {}
        }
        let session = running.session.clone();
        running.shutdown().await;
        eprintln!(
            "teachbots teach: saved; the learned tables are in {}",
            Paths::new(session).learned().display()
        );
        Ok(())
    })
}

/// Replay a session folder (read only: no lock, nothing written) to the state its log reaches:
/// what `teachbots report` reads. A torn last line is left out, as on resume.
pub fn replay_session(dir: &Path) -> Result<PageLesson> {
    replay_session_with(dir, None)
}

/// As [`replay_session`], the chaser driven by what `slot` puts in its controller slot (a
/// session taught with `teachbots teach --firmware`: the same image, so that the replay takes
/// the chip's path).
pub fn replay_session_with(dir: &Path, slot: Option<lesson::ChaserSlot>) -> Result<PageLesson> {
    let paths = Paths::new(dir);
    let h = session::read_header(&paths)?;
    let text = std::fs::read_to_string(paths.scenario())
        .with_context(|| format!("reading {}", paths.scenario().display()))?;
    let label = paths.scenario().display().to_string();
    let scenario = Scenario::from_toml(&text, &label, h.scenario_dir.as_deref().map(Path::new))?;
    let mut lesson = PageLesson::with_slot(scenario, slot)?;
    let (lines, _) = session::read_log(&paths.log())?;
    for l in &lines {
        lesson.replay(l)?;
    }
    Ok(lesson)
}

/// What drove the chaser of the recorded session in `dir` (its header's `chaser`; None: the
/// simulator's own brain).
pub fn session_chaser(dir: &Path) -> Result<Option<String>> {
    Ok(session::read_header(&Paths::new(dir))?.chaser)
}
