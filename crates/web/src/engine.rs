//! The simulation behind the page: one thread owns the world and steps it at real time ×
//! speed; everything else talks to it through [`Cmd`]s and hears from it through broadcast
//! frames.
//!
//! Why a plain thread and not a tokio task: a control step is CPU work with a deadline; on a
//! thread of its own it never waits behind a socket, and it sleeps exactly until the next
//! step is due or a command arrives (`recv_timeout`), so a key press is in the brain's hands
//! at the very next control step. [`Core`] is the deterministic part (world, target drive,
//! table, statistics) without clocks or threads: the live loop and the `--resume` replay both
//! go through [`Core::step`], which is what makes a resume exact.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use teachbots_brain::{Behaviour, FollowAction, FollowState, Mode};
use teachbots_lab::lesson::{first_of, initial_follow, meets_criterion, states_like_expert};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::{Remote, Teacher};
use teachbots_lab::trainer::{Trainer, TrainingTarget};
use teachbots_sim::{Kind, Pacer, Scenario, Shape, World};
use teachbots_tables::Tables;
use tokio::sync::{broadcast, oneshot};

use crate::session::{self, Job, Line, StepLine};

/// The deterministic teaching state: world, target drive, statistics.
pub struct Core {
    scenario: Scenario,
    seed: u32,
    world: World,
    chaser: usize,
    target: Option<usize>,
    /// The training target, as a person teaching gets it (set down every 5 to 10 s).
    training: TrainingTarget,
    trainer: Option<Trainer>,
    learn: bool,
    /// Simulated time spent in learning mode, ms.
    pub taught_ms: u64,
    /// Follow states met while learning.
    pub met: [bool; 9],
    /// Sum of the rewards given.
    pub cum_reward: i64,
    /// (simulated s, cumulative reward), once a simulated second.
    pub reward_curve: Vec<(f64, i64)>,
    /// Simulated time when the follow criterion was first met, ms.
    pub criterion_ms: Option<u64>,
    /// Log lines since the start of the session (including events).
    pub lines: usize,
}

impl Core {
    /// A fresh teaching in `scenario`: the chaser's follow table starts small and random, as
    /// the compact method does, and the target drives the lab's stop-and-go training pattern.
    pub fn new(scenario: Scenario) -> Result<Self> {
        let seed = scenario.seed as u32;
        let training = LabSections::of(&scenario)?.training.for_a_person();
        let world = World::new(&scenario)?;
        let chaser = first_of(&world, Kind::Chaser).context("the scenario has no chaser")?;
        let target = first_of(&world, Kind::Target);
        let mut c = Self {
            scenario,
            seed,
            world,
            chaser,
            target,
            training,
            trainer: None,
            learn: true,
            taught_ms: 0,
            met: [false; 9],
            cum_reward: 0,
            reward_curve: vec![(0.0, 0)],
            criterion_ms: None,
            lines: 0,
        };
        c.start()?;
        Ok(c)
    }

    fn start(&mut self) -> Result<()> {
        self.world = World::new(&self.scenario)?;
        let avoid = *self.world.robots()[self.chaser].avoid_table();
        self.world
            .set_tables(self.chaser, avoid, Some(initial_follow(self.seed)))?;
        self.trainer = self.target.map(|_| Trainer::new(self.training, self.seed));
        self.learn = true;
        self.apply_mode()?;
        self.taught_ms = 0;
        self.met = [false; 9];
        self.cum_reward = 0;
        self.reward_curve = vec![(0.0, 0)];
        self.criterion_ms = None;
        Ok(())
    }

    fn apply_mode(&mut self) -> Result<()> {
        self.world.set_mode(
            self.chaser,
            Mode {
                learn_avoid: false,
                learn_follow: self.learn,
            },
        )?;
        Ok(())
    }

    /// Start over: fresh world and table (one log line).
    pub fn reset(&mut self) -> Result<Line> {
        self.start()?;
        self.lines += 1;
        Ok(Line::Event(session::EventLine {
            ev: session::Event::Reset,
        }))
    }

    /// Switch learning (true) or test mode.
    pub fn set_learn(&mut self, learn: bool) -> Result<()> {
        self.learn = learn;
        self.apply_mode()
    }

    /// Learning mode?
    pub fn learning(&self) -> bool {
        self.learn
    }

    /// One control step with the teacher's button `advice` (ignored in test mode).
    pub fn step(&mut self, advice: Option<FollowAction>) -> Result<StepLine> {
        let advice = if self.learn { advice } else { None };
        self.world.set_advice(self.chaser, advice)?;
        if let (Some(t), Some(d)) = (self.target, self.trainer.as_mut()) {
            d.before_step(&mut self.world, t, self.chaser)?;
        }
        self.world.step();
        let step_ms = u64::from(self.world.step_ms());
        let t = self.world.time_ms();
        if self.learn {
            self.taught_ms += step_ms;
        }
        let out = self.world.robots()[self.chaser].output().copied();
        let (mut s, mut a, mut r) = (None, None, None);
        if let Some(o) = out {
            r = o.report.reward;
            if o.report.behaviour == Behaviour::Follow {
                s = Some(o.report.state);
                a = Some(o.report.action);
                if self.learn {
                    self.met[usize::from(o.report.state).min(8)] = true;
                }
            }
        }
        self.cum_reward += i64::from(r.unwrap_or(0));
        if t % 1000 < step_ms {
            self.reward_curve.push((t as f64 / 1000.0, self.cum_reward));
        }
        if self.criterion_ms.is_none() && meets_criterion(self.follow_table()) {
            self.criterion_ms = Some(t);
        }
        self.lines += 1;
        Ok(StepLine {
            t,
            adv: advice.map(|a| a.index() as u8),
            learn: self.learn,
            s,
            a,
            r,
        })
    }

    /// Replay one logged line (resume): checks that the step lands where the log says.
    pub fn replay(&mut self, line: &Line) -> Result<()> {
        match line {
            Line::Event(_) => {
                self.reset()?;
            }
            Line::Step(l) => {
                if l.learn != self.learn {
                    self.set_learn(l.learn)?;
                }
                let adv = l.adv.and_then(|a| FollowAction::from_index(a.into()));
                let got = self.step(adv)?;
                if got != *l {
                    bail!(
                        "log line {}: the replay gives {got:?}, the log says {l:?} (a different scenario or program version?)",
                        self.lines
                    );
                }
            }
        }
        Ok(())
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The chaser's index.
    pub fn chaser(&self) -> usize {
        self.chaser
    }

    /// The chaser's follow table.
    pub fn follow_table(&self) -> &teachbots_brain::FollowTable {
        self.world.robots()[self.chaser]
            .chaser()
            .map(|c| c.follow_table())
            .expect("the chaser index is a chaser")
    }

    /// Both tables of the chaser, as a teachbots-tables file would hold them.
    pub fn tables(&self, note: impl Into<String>) -> Tables {
        let r = &self.world.robots()[self.chaser];
        Tables::both(*r.avoid_table(), *self.follow_table(), note)
    }

    /// Follow states met.
    pub fn met_count(&self) -> usize {
        self.met.iter().filter(|&&m| m).count()
    }

    /// The per-step frame (without the engine's own fields).
    pub fn frame(&self) -> Value {
        let robots: Vec<Value> = self
            .world
            .robots()
            .iter()
            .map(|r| {
                let p = r.pose();
                json!([
                    round2(p.x),
                    round2(p.y),
                    (p.heading * 1000.0).round() / 1000.0
                ])
            })
            .collect();
        let r = &self.world.robots()[self.chaser];
        let out = r.output();
        let following = out.is_some_and(|o| o.report.behaviour == Behaviour::Follow);
        let table: Vec<&[u8; 4]> = self.follow_table().rows().iter().collect();
        json!({
            "type": "frame",
            "t": self.world.time_ms(),
            "robots": robots,
            "lights": out.map(|o| o.lights.0).unwrap_or(0),
            "state": if following { out.map(|o| o.report.state) } else { None },
            "action": if following { out.map(|o| o.report.action) } else { None },
            "advised": out.is_some_and(|o| o.report.advised),
            "reward": out.and_then(|o| o.report.reward),
            "learn": self.learn,
            "table": table,
            "met": self.met,
            "taught_ms": self.taught_ms,
            "like_expert": states_like_expert(self.follow_table()),
            "criterion": meets_criterion(self.follow_table()),
            "criterion_ms": self.criterion_ms,
            "cum_reward": self.cum_reward,
            "hash": format!("{:016x}", self.world.pose_hash()),
        })
    }

    /// What a new tab needs once: the arena, the robots, the trails, the reward history.
    pub fn welcome(&self) -> Value {
        let statics: Vec<Value> = self
            .world
            .statics()
            .iter()
            .map(|s| match s {
                Shape::Segment { a, b } => json!({"seg": [a.x, a.y, b.x, b.y]}),
                Shape::Circle { c, r } => json!({"circle": [c.x, c.y, *r]}),
            })
            .collect();
        let (lo, hi) = self.world.bounds();
        let robots: Vec<Value> = self
            .world
            .robots()
            .iter()
            .map(|r| {
                json!({
                    "id": r.id(),
                    "kind": match r.kind() { Kind::Chaser => "chaser", Kind::Target => "target" },
                    "trail": r.trail().points().iter().map(|p| [round2(p.p.x), round2(p.p.y)]).collect::<Vec<_>>(),
                })
            })
            .collect();
        let states: Vec<Value> = (0..9)
            .map(|i| {
                let s = FollowState::from_index(i);
                json!({"label": s.label(), "expert": s.expert_action().index()})
            })
            .collect();
        json!({
            "type": "welcome",
            "scenario": self.scenario.name,
            "world": {"width": self.scenario.world.width, "height": self.scenario.world.height,
                      "bounds": [lo.x, lo.y, hi.x, hi.y]},
            "radius": self.scenario.body.radius,
            "statics": statics,
            "robots": robots,
            "chaser": self.chaser,
            "actions": FollowAction::ALL.iter().map(|a| a.name()).collect::<Vec<_>>(),
            "states": states,
            "step_ms": self.world.step_ms(),
            "rewards": self.reward_curve,
        })
    }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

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
    core: Core,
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
    mut core: Core,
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
    let checkpoint = |core: &Core| {
        let t = core.tables(session::checkpoint_note(core.lines, core.world().time_ms()));
        let _ = writer.send(Job::Checkpoint(Box::new(t)));
    };
    let send_frame = |core: &Core,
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
fn save_learned(writer: &mpsc::Sender<Job>, core: &Core) -> Result<PathBuf, String> {
    let (tx, rx) = mpsc::channel();
    let t = core.tables(format!(
        "taught in the browser (teachbots teach), {} s of teaching, scenario {}",
        core.taught_ms / 1000,
        core.scenario.name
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
