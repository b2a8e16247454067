//! The simulation behind the page: one thread owns the world and steps it at real time ×
//! speed; everything else talks to it through [`Cmd`]s and hears from it through broadcast
//! frames.
//!
//! Why a plain thread and not a tokio task: a control step is CPU work with a deadline; on a
//! thread of its own it never waits behind a socket, and it sleeps exactly until the next
//! step is due or a command arrives (`recv_timeout`), so a key press is in the brain's hands
//! at the very next control step. [`PageLesson`] is the deterministic part (the lab's lesson:
//! world, training target, table, tally) without clocks or threads: the live loop and the
//! `--resume` replay both go through [`PageLesson::step`], which is what makes a resume exact.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use anyhow::Result;
use serde_json::{Value, json};
use teachbots_brain::FollowAction;
use teachbots_lab::teacher::{Remote, Teacher};
use teachbots_sim::Pacer;
use tokio::sync::{broadcast, oneshot};

use crate::lesson::PageLesson;
use crate::session::{self, Job};

/// The shortest wall time between two frames sent to the tabs (about 60 per second).
pub const FRAME_EVERY: Duration = Duration::from_millis(15);

/// A command to the engine thread.
pub enum Cmd {
    /// Hold a button (None releases); when the server received it.
    Press(Option<FollowAction>, Instant),
    /// Learning (true) or test mode.
    Learn(bool),
    /// Speed × real time.
    Speed(f64),
    /// Pause (true) or go on.
    Pause(bool),
    /// Start over.
    Reset,
    /// Write `learned.json`; answer with its path.
    Save(oneshot::Sender<Result<PathBuf, String>>),
    /// The tables now, as teachbots-tables JSON.
    Tables(oneshot::Sender<String>),
    /// The welcome message for a new tab.
    Welcome(oneshot::Sender<Value>),
    /// Whether a controller is connected (for the frames' `controlled` field).
    Controlled(bool),
    /// Flush everything, write `learned.json`, and stop.
    Shutdown(oneshot::Sender<()>),
}

/// Key press → acted on: latency figures, µs.
#[derive(Clone, Copy, Debug, Default)]
pub struct Latency {
    /// Presses measured.
    pub n: u64,
    /// The last one.
    pub last_us: u64,
    /// The largest.
    pub max_us: u64,
    /// The sum (for the mean).
    pub sum_us: u64,
}

/// The engine's settings.
pub struct EngineOpts {
    /// Speed × real time at the start.
    pub speed: f64,
}

/// Run the engine thread on `core` (fresh or replayed), writing the session through `writer`;
/// frames go to `frames`.
pub fn spawn(
    core: PageLesson,
    writer: mpsc::Sender<Job>,
    frames: broadcast::Sender<Arc<str>>,
    opts: EngineOpts,
) -> Result<mpsc::Sender<Cmd>> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("teach-engine".into())
        .spawn(move || run(core, writer, frames, opts, rx))?;
    Ok(tx)
}

fn run(
    mut core: PageLesson,
    writer: mpsc::Sender<Job>,
    frames: broadcast::Sender<Arc<str>>,
    opts: EngineOpts,
    rx: mpsc::Receiver<Cmd>,
) {
    let step_ms = u64::from(core.world().step_ms());
    let mut speed = opts.speed;
    let mut paused = false;
    let mut pacer = Pacer::new(core.world().time_ms(), speed);
    let mut remote = Remote::new();
    let mut pending: Option<Instant> = None;
    let mut latency = Latency::default();
    let mut controlled = false;
    let mut buf = String::new();
    let mut last_flush = Instant::now();
    let mut last_checkpoint = Instant::now();
    let mut checkpointed_line = usize::MAX;
    let mut saved: Option<String> = None;
    // At 4× a step comes every 8 ms: the tabs get at most one frame per FRAME_EVERY, except
    // the frame right after a press, which is always sent (it shows the press acted on).
    let mut last_frame = Instant::now();
    let checkpoint = |core: &PageLesson| {
        let t = core.tables(session::checkpoint_note(core.lines, core.world().time_ms()));
        let _ = writer.send(Job::Checkpoint(Box::new(t)));
    };
    let send_frame = |core: &PageLesson,
                      remote: &Remote,
                      latency: &Latency,
                      speed: f64,
                      paused: bool,
                      controlled: bool,
                      saved: &Option<String>| {
        let mut f = core.frame();
        if let Value::Object(m) = &mut f {
            m.insert("held".into(), json!(remote.held().map(|a| a.index())));
            m.insert("speed".into(), json!(speed));
            m.insert("paused".into(), json!(paused));
            m.insert("controlled".into(), json!(controlled));
            m.insert(
                "latency_us".into(),
                json!({"last": latency.last_us, "max": latency.max_us, "n": latency.n,
                       "mean": latency.sum_us.checked_div(latency.n).unwrap_or(0)}),
            );
            m.insert("saved".into(), json!(saved));
        }
        let _ = frames.send(Arc::from(f.to_string()));
    };
    loop {
        let timeout = if paused {
            Duration::from_millis(50)
        } else {
            pacer.due_in(core.world().time_ms() + step_ms)
        };
        // Whether the next step is taken in this pass: when it is due, or pulled forward by
        // a new button. Every pass, whatever message woke it, then steps if due and flushes
        // and checkpoints if due: a stream of messages that do not step (a watching tab's
        // `hello`s, a speed slider being dragged) must not hold the simulation or the log up.
        let mut step_now = false;
        match rx.recv_timeout(timeout) {
            Ok(cmd) => {
                match cmd {
                    Cmd::Press(a, at) => {
                        if remote.held() != a {
                            pending = Some(at);
                            // Act on a new button at once rather than at the next scheduled
                            // step: the step is pulled forward, and the pacer then waits the
                            // longer for the one after, so the simulation is never more than
                            // one step ahead of the clock (and never early twice in a row).
                            let step_wall =
                                Duration::from_secs_f64(step_ms as f64 / 1000.0 / speed);
                            step_now = !paused
                                && pacer.due_in(core.world().time_ms() + step_ms) <= step_wall;
                        }
                        remote.press(a);
                    }
                    Cmd::Learn(l) => {
                        if let Err(e) = core.set_learn(l) {
                            eprintln!("teachbots teach: {e:#}");
                        }
                    }
                    Cmd::Speed(s) if s != speed => {
                        // The step due next keeps its deadline if that is sooner than one step
                        // at the new speed, so changing the speed again and again (a dragged
                        // slider) never holds the steps back.
                        let next = core.world().time_ms() + step_ms;
                        let wait = pacer
                            .due_in(next)
                            .min(Duration::from_secs_f64(step_ms as f64 / 1000.0 / s));
                        speed = s;
                        let ahead = (wait.as_secs_f64() * 1000.0 * speed).round() as u64;
                        pacer = Pacer::new(next.saturating_sub(ahead), speed);
                    }
                    Cmd::Speed(_) => {}
                    Cmd::Pause(p) if p != paused => {
                        paused = p;
                        pacer = Pacer::new(core.world().time_ms(), speed);
                    }
                    Cmd::Pause(_) => {}
                    Cmd::Reset => match core.reset() {
                        Ok(line) => {
                            buf.push_str(&serde_json::to_string(&line).unwrap_or_default());
                            buf.push('\n');
                            remote.press(None);
                            pacer = Pacer::new(core.world().time_ms(), speed);
                            let _ = frames.send(Arc::from(r#"{"type":"reset"}"#));
                            let _ = frames.send(Arc::from(core.welcome().to_string()));
                        }
                        Err(e) => eprintln!("teachbots teach: reset: {e:#}"),
                    },
                    Cmd::Save(reply) => {
                        flush(&writer, &mut buf);
                        let r = save_learned(&writer, &core);
                        if let Ok(p) = &r {
                            saved = Some(p.display().to_string());
                        }
                        let _ = reply.send(r);
                    }
                    Cmd::Tables(reply) => {
                        let _ = reply.send(core.tables("teachbots teach: download").to_json());
                    }
                    Cmd::Welcome(reply) => {
                        let _ = reply.send(core.welcome());
                    }
                    Cmd::Controlled(c) => {
                        controlled = c;
                        if !c {
                            // The controlling tab went away: nobody holds the button any more.
                            remote.press(None);
                        }
                    }
                    Cmd::Shutdown(reply) => {
                        flush(&writer, &mut buf);
                        checkpoint(&core);
                        let _ = save_learned(&writer, &core);
                        let (tx, rx) = mpsc::channel();
                        let _ = writer.send(Job::Sync(tx));
                        let _ = rx.recv();
                        let _ = reply.send(());
                        return;
                    }
                }
                if paused {
                    send_frame(&core, &remote, &latency, speed, paused, controlled, &saved);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                flush(&writer, &mut buf);
                checkpoint(&core);
                return;
            }
            Err(RecvTimeoutError::Timeout) => step_now = true,
        }
        let due = pacer.due_in(core.world().time_ms() + step_ms).is_zero();
        if !paused && (step_now || due) {
            let now = core.world().time_ms() as u32;
            let lights = core.world().robots()[core.chaser()]
                .output()
                .map(|o| o.lights)
                .unwrap_or_default();
            let adv = remote.advise(now, lights);
            let mut urgent = false;
            match core.step(adv) {
                Ok(line) => {
                    if let Some(at) = pending.take() {
                        urgent = true;
                        let us = at.elapsed().as_micros() as u64;
                        latency.n += 1;
                        latency.last_us = us;
                        latency.max_us = latency.max_us.max(us);
                        latency.sum_us += us;
                    }
                    buf.push_str(&serde_json::to_string(&line).unwrap_or_default());
                    buf.push('\n');
                }
                Err(e) => {
                    eprintln!("teachbots teach: step: {e:#}");
                    paused = true;
                    urgent = true;
                }
            }
            if urgent || last_frame.elapsed() >= FRAME_EVERY {
                send_frame(&core, &remote, &latency, speed, paused, controlled, &saved);
                last_frame = Instant::now();
            }
        }
        if last_flush.elapsed() >= session::FLUSH_EVERY {
            flush(&writer, &mut buf);
            last_flush = Instant::now();
        }
        if last_checkpoint.elapsed() >= session::CHECKPOINT_EVERY && checkpointed_line != core.lines
        {
            // The log up to this line was handed to the writer first, so the checkpoint never
            // names a line the log does not have.
            flush(&writer, &mut buf);
            checkpoint(&core);
            checkpointed_line = core.lines;
            last_checkpoint = Instant::now();
        }
    }
}

/// Write `learned.json` through the session writer and wait for it (the path, or why not).
fn save_learned(writer: &mpsc::Sender<Job>, core: &PageLesson) -> Result<PathBuf, String> {
    let (tx, rx) = mpsc::channel();
    let t = core.tables(format!(
        "taught in the browser (teachbots teach), {} s of teaching, scenario {}",
        core.tally().taught_ms / 1000,
        core.scenario().name
    ));
    let _ = writer.send(Job::Learned(Box::new(t), tx));
    rx.recv()
        .unwrap_or_else(|_| Err("the session writer stopped".into()))
}

fn flush(writer: &mpsc::Sender<Job>, buf: &mut String) {
    if !buf.is_empty() {
        let _ = writer.send(Job::Append(std::mem::take(buf)));
    }
}
