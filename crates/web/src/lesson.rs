//! The page's lesson: the lab's [`Lesson`] (one teaching session, the same rules as E3) on a
//! simulated chaser, with the training target as a person gets it, and every step a line of
//! the session log. It has no clock and no thread: the live engine and the `--resume` replay
//! both go through [`PageLesson::step`], which is what makes a resume exact.

use anyhow::{Result, bail};
use serde_json::{Value, json};
use teachbots_brain::{Behaviour, FollowAction, FollowState, FollowTable, Lights};
use teachbots_lab::lesson::{
    Lesson, Pupil, PutInSlot, SimPupil, Tally, meets_criterion, states_like_expert,
};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::Teacher;
use teachbots_lab::trainer::TrainingTarget;
use teachbots_sim::{Kind, Scenario, Shape, World};
use teachbots_tables::Tables;

use crate::session::{self, Line, StepLine};

/// The button the page holds in one step: the person's, as the engine (or the log) says.
struct Held(Option<FollowAction>);

impl Teacher for Held {
    fn advise(&mut self, _now_ms: u32, _lights: Lights) -> Option<FollowAction> {
        self.0
    }
    fn name(&self) -> &'static str {
        "person"
    }
}

/// Who drives the chaser: a controller the caller puts in its slot (`teachbots teach
/// --firmware`: the robot program on a simulated chip), given the world and the chaser's
/// index; it says in one line what it put there. Without one, the chaser's own brain.
#[derive(Clone)]
pub struct ChaserSlot(pub std::sync::Arc<PutController>);

/// What a [`ChaserSlot`] calls: put a controller in robot `index`'s slot of the world.
pub type PutController = dyn Fn(&mut World, usize) -> Result<String> + Send + Sync;

impl std::fmt::Debug for ChaserSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ChaserSlot(..)")
    }
}

/// The deterministic teaching state behind the page.
pub struct PageLesson {
    scenario: Scenario,
    /// Who drives the chaser (None: its own brain).
    slot: Option<ChaserSlot>,
    /// What the slot put there, in one line.
    chaser: Option<String>,
    /// The training target, as a person teaching gets it (set down every 5 to 10 s).
    training: TrainingTarget,
    lesson: Lesson<SimPupil>,
    /// Log lines since the start of the session (including events).
    pub lines: usize,
}

impl PageLesson {
    /// A fresh teaching in `scenario`: the chaser's follow table starts small and random, as
    /// the compact method does, and the target moves as the lab's training target (set down
    /// only every 5 to 10 s, for a person).
    pub fn new(scenario: Scenario) -> Result<Self> {
        Self::with_slot(scenario, None)
    }

    /// As [`new`](Self::new), the chaser driven by what `slot` puts in its controller slot.
    pub fn with_slot(scenario: Scenario, slot: Option<ChaserSlot>) -> Result<Self> {
        let training = LabSections::of(&scenario)?.training.for_a_person();
        let (lesson, chaser) = Self::lesson(&scenario, training, slot.as_ref())?;
        Ok(Self {
            scenario,
            slot,
            chaser,
            training,
            lesson,
            lines: 0,
        })
    }

    /// What the chaser's slot holds, in one line (None: the simulator's own brain).
    pub fn slot_holds(&self) -> Option<&str> {
        self.chaser.as_deref()
    }

    /// The session's root seed is the scenario's: the world, the chaser's starting table and
    /// the training target all come from it by the one seed scheme (`teachbots_sim::rng`), as
    /// in the lab's E3 with the same seed.
    fn lesson(
        scenario: &Scenario,
        training: TrainingTarget,
        slot: Option<&ChaserSlot>,
    ) -> Result<(Lesson<SimPupil>, Option<String>)> {
        if !scenario.robots.iter().any(|r| r.kind == Kind::Chaser) {
            bail!("the scenario has no chaser");
        }
        // The lab's recipe, with the controller put in the chaser's slot before the starting
        // table is loaded into it.
        let mut what = None;
        let put = slot.map(|slot| {
            Box::new(|w: &mut World, chaser: usize| {
                what = Some((slot.0)(w, chaser)?);
                Ok(())
            }) as PutInSlot<'_, anyhow::Error>
        });
        let pupil = SimPupil::recipe(scenario)
            .training(Some(training))
            .in_slot(put)
            .build()?;
        Ok((Lesson::new(pupil), what))
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Start over: fresh world and table (one log line).
    pub fn reset(&mut self) -> Result<Line> {
        (self.lesson, self.chaser) =
            Self::lesson(&self.scenario, self.training, self.slot.as_ref())?;
        self.lines += 1;
        Ok(Line::Event(session::EventLine {
            ev: session::Event::Reset,
        }))
    }

    /// Switch learning (true) or test mode.
    pub fn set_learn(&mut self, learn: bool) -> Result<()> {
        Ok(self.lesson.pupil_mut().set_learning(learn)?)
    }

    /// Learning mode?
    pub fn learning(&self) -> bool {
        self.lesson.pupil().learning()
    }

    /// The tally of the teaching so far (the lab's rules).
    pub fn tally(&self) -> &Tally {
        self.lesson.tally()
    }

    /// One control step with the teacher's button `advice` (ignored in test mode).
    pub fn step(&mut self, advice: Option<FollowAction>) -> Result<StepLine> {
        let seen = self.lesson.step(&mut Held(advice))?;
        let (mut s, mut a, mut r) = (None, None, None);
        if let Some(o) = seen.output {
            r = o.report.reward;
            if o.report.behaviour == Behaviour::Follow {
                s = Some(o.report.state);
                a = Some(o.report.action);
            }
        }
        self.lines += 1;
        Ok(StepLine {
            t: seen.t_ms,
            adv: seen.button.map(|a| a.index() as u8),
            learn: seen.learning,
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
                if l.learn != self.learning() {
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
        self.lesson.pupil().world()
    }

    /// The chaser's index.
    pub fn chaser(&self) -> usize {
        self.lesson.pupil().chaser()
    }

    /// The chaser's follow table.
    pub fn follow_table(&self) -> &FollowTable {
        static NONE: FollowTable = FollowTable::zeroed();
        self.world().robots()[self.chaser()]
            .follow_table()
            .unwrap_or(&NONE)
    }

    /// Both tables of the chaser, as a teachbots-tables file would hold them.
    pub fn tables(&self, note: impl Into<String>) -> Tables {
        let r = &self.world().robots()[self.chaser()];
        Tables::both(*r.avoid_table(), *self.follow_table(), note)
    }

    /// Follow states met.
    pub fn met_count(&self) -> usize {
        self.tally().met_count()
    }

    /// The per-step frame (without the engine's own fields).
    pub fn frame(&self) -> Value {
        let robots: Vec<Value> = self
            .world()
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
        let r = &self.world().robots()[self.chaser()];
        let out = r.output();
        let following = out.is_some_and(|o| o.report.behaviour == Behaviour::Follow);
        let table: Vec<&[u8; 4]> = self.follow_table().rows().iter().collect();
        let tally = self.lesson.tally();
        json!({
            "type": "frame",
            "t": self.world().time_ms(),
            "robots": robots,
            "lights": out.map(|o| o.lights.0).unwrap_or(0),
            "state": if following { out.map(|o| o.report.state) } else { None },
            "action": if following { out.map(|o| o.report.action) } else { None },
            "advised": out.is_some_and(|o| o.report.advised),
            "reward": out.and_then(|o| o.report.reward),
            "learn": self.learning(),
            "table": table,
            "met": tally.met,
            "taught_ms": tally.taught_ms,
            "like_expert": states_like_expert(self.follow_table()),
            "criterion": meets_criterion(self.follow_table()),
            "criterion_ms": tally.criterion_ms,
            "cum_reward": tally.reward_sum,
            "hash": format!("{:016x}", self.world().pose_hash()),
        })
    }

    /// What a new tab needs once: the arena, the robots, the trails, the reward history.
    pub fn welcome(&self) -> Value {
        let statics: Vec<Value> = self
            .world()
            .statics()
            .iter()
            .map(|s| match s {
                Shape::Segment { a, b } => json!({"seg": [a.x, a.y, b.x, b.y]}),
                Shape::Circle { c, r } => json!({"circle": [c.x, c.y, *r]}),
            })
            .collect();
        let (lo, hi) = self.world().bounds();
        let robots: Vec<Value> = self
            .world()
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
            "chaser": self.chaser(),
            "actions": FollowAction::ALL.iter().map(|a| a.name()).collect::<Vec<_>>(),
            "states": states,
            "step_ms": self.world().step_ms(),
            "rewards": self.lesson.tally().reward_curve.iter().map(|&(ms, r)| (ms as f64 / 1000.0, r)).collect::<Vec<_>>(),
        })
    }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}
