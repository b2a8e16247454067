//! E3: following, taught (paper Fig. 13): a teacher teaches the chaser in `follow-training`,
//! then a 2-minute test with the taught table.

use serde::{Deserialize, Serialize};
use teachbots_brain::{Behaviour, FollowState, FollowTable};
use teachbots_sim::{Kind, Observe, Scenario, SimError, Until, World};

use crate::lesson::{Lesson, Pupil, PutInSlot, SimPupil, Tally, first_of, states_like_expert};
use crate::settings::with_seed;
use crate::teacher::{HumanParams, Nobody, Scripted, SimulatedHuman, Teacher};
use crate::trainer::TrainingTarget;

/// Which teacher.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TeacherKind {
    /// The scripted expert.
    Scripted,
    /// The simulated human.
    SimulatedHuman,
    /// Nobody (self-learning).
    None,
    /// A person (the teaching page, a terminal remote).
    Person,
}

impl TeacherKind {
    /// All three, in report order.
    pub const ALL: [TeacherKind; 3] = [Self::Scripted, Self::SimulatedHuman, Self::None];

    /// The name used in files (`scripted`, `simulated_human`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Scripted => "scripted",
            Self::SimulatedHuman => "simulated_human",
            Self::None => "none",
            Self::Person => "person",
        }
    }

    /// The lab's teacher of this kind in a session of root seed `root` (a person is the
    /// page's or the terminal's: in the lab it is a remote that nobody presses).
    pub fn make(self, human: HumanParams, root: u64) -> Box<dyn Teacher> {
        match self {
            Self::Scripted => Box::new(Scripted),
            Self::SimulatedHuman => Box::new(SimulatedHuman::new(human, root)),
            Self::None => Box::new(Nobody),
            Self::Person => Box::new(crate::teacher::Remote::new()),
        }
    }
}

/// One teaching session and its test.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TeachResult {
    /// Teacher.
    pub teacher: TeacherKind,
    /// Teaching time, s.
    pub teach_s: f64,
    /// Seconds until the greedy follow policy equalled the expert's in all 9 states.
    pub criterion_s: Option<f64>,
    /// States met out of 9.
    pub states_met: usize,
    /// Which states were met (row indices).
    pub met: Vec<u8>,
    /// Seconds until all 9 had been met.
    pub all_met_s: Option<f64>,
    /// States whose greedy action is the expert's at the end.
    pub like_expert: usize,
    /// Of the four double-error states, how many have the expert's greedy action.
    pub double_error_like_expert: usize,
    /// States with two or more actions tied at the highest value.
    pub tied_states: usize,
    /// Follow-state changes per stop (in the second after each stop command).
    pub flips_per_stop: f64,
    /// Punishments of the expert action, per minute of following.
    pub false_punishments_per_min: f64,
    /// Follow-state changes per minute of following.
    #[serde(default)]
    pub state_flips_per_min: f64,
    /// The learned follow table (written as its rows).
    #[serde(with = "teachbots_tables::rows")]
    pub table: FollowTable,
    /// Learning curve: (s, states like the expert).
    pub curve: Vec<(f64, usize)>,
    /// The 2-minute test (E3 only).
    pub test: Option<FollowTest>,
}

impl TeachResult {
    /// The result of a teaching by `teacher` for `teach_s` as its tally saw it, with the
    /// table it ended with (no test yet).
    pub fn of(
        teacher: TeacherKind,
        teach_s: f64,
        tally: &Tally,
        t: &FollowTable,
        step_ms: u32,
    ) -> Self {
        let follow_min = tally.follow_steps as f64 * f64::from(step_ms) / 60_000.0;
        let per_min = |n: u64| {
            if follow_min > 0.0 {
                n as f64 / follow_min
            } else {
                0.0
            }
        };
        let secs = |ms: Option<u64>| ms.map(|ms| ms as f64 / 1000.0);
        TeachResult {
            teacher,
            teach_s,
            criterion_s: secs(tally.criterion_ms),
            states_met: tally.met_count(),
            met: (0..9).filter(|&i| tally.met[i as usize]).collect(),
            all_met_s: secs(tally.all_met_ms),
            like_expert: states_like_expert(t),
            double_error_like_expert: FollowState::DOUBLE_ERRORS
                .iter()
                .filter(|s| t.greedy(s.index()) == s.expert_action().index())
                .count(),
            tied_states: (0..9).filter(|&s| t.ties_at_max(s) >= 2).count(),
            flips_per_stop: if tally.stops == 0 {
                0.0
            } else {
                tally.flips_after_stop as f64 / tally.stops as f64
            },
            false_punishments_per_min: per_min(tally.false_punishments),
            state_flips_per_min: per_min(tally.state_flips),
            table: *t,
            curve: tally
                .curve
                .iter()
                .map(|&(ms, k)| (ms as f64 / 1000.0, k))
                .collect(),
            test: None,
        }
    }
}

/// The follow test: the taught chaser follows a wandering target.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FollowTest {
    /// Test time, s.
    pub seconds: f64,
    /// Share of the time the chaser was in the goal state, %.
    pub goal_pct: f64,
    /// Share of the time the target was in view, %.
    pub in_view_pct: f64,
    /// Mean distance from each chaser trail point to the nearest target trail point, cm.
    pub mean_gap_cm: f64,
}

/// A teaching arm: scenario (with any brain change), teacher, time.
pub struct Arm<'a> {
    /// The scenario (follow-training, or a variant).
    pub scenario: &'a Scenario,
    /// Teacher.
    pub teacher: TeacherKind,
    /// Teaching time, s.
    pub teach_s: f64,
    /// Stop when the criterion is met.
    pub stop_at_criterion: bool,
    /// Move the target as this training target (None: it wanders by its own avoidance).
    pub training: Option<TrainingTarget>,
    /// Run the brains with this configuration instead of the scenario's (an E5 switch); the
    /// world and the training target stay the scenario's, so every arm meets the same ones.
    pub config: Option<teachbots_brain::Config>,
}

/// Puts a controller in robot `index`'s slot of a new world (processor in the loop: a
/// simulated chip), before the teaching or the test starts.
pub type PutController<'a, E> = &'a dyn Fn(&mut World, usize) -> Result<(), E>;

/// Teach one chaser (and test it for `test_s` if given) in a session of root seed `seed`: the
/// scenario's seed, and the root of the chaser's starting table, the teacher and the training
/// target (the one seed scheme, [`teachbots_sim::rng`]).
pub fn teach(
    arm: &Arm<'_>,
    human: HumanParams,
    seed: u64,
    test_s: Option<f64>,
) -> Result<(TeachResult, Option<World>), SimError> {
    teach_with(arm, human, seed, test_s, None)
}

/// [`teach`], the chaser driven by what `put` puts in its controller slot (in the teaching
/// world and in the test's): no brain of the world's own runs for it.
pub fn teach_with<E: From<SimError>>(
    arm: &Arm<'_>,
    human: HumanParams,
    seed: u64,
    test_s: Option<f64>,
    put: Option<PutController<'_, E>>,
) -> Result<(TeachResult, Option<World>), E> {
    let s = with_seed(arm.scenario, seed);
    let pupil = SimPupil::recipe(&s)
        .training(arm.training)
        .config(arm.config)
        .in_slot(put.map(|p| Box::new(p) as PutInSlot<'_, E>))
        .build()?;
    let chaser = pupil.chaser();
    let mut teacher = arm.teacher.make(human, seed);
    let mut lesson = Lesson::new(pupil);
    lesson.run(teacher.as_mut(), arm.teach_s, arm.stop_at_criterion)?;
    let step_ms = lesson.pupil().world().step_ms();
    let t = lesson.pupil().table().unwrap_or_else(FollowTable::zeroed);
    let mut result = TeachResult::of(arm.teacher, arm.teach_s, lesson.tally(), &t, step_ms);
    let track = match test_s {
        Some(secs) => {
            let mut tested = s.clone();
            if let Some(cfg) = arm.config {
                tested.brain = cfg;
            }
            let (test, world) = follow_test_with(&tested, chaser, &t, secs, put)?;
            result.test = Some(test);
            Some(world)
        }
        None => None,
    };
    Ok((result, track))
}

/// Test a follow table: the chaser follows the scenario's target for `secs` (the target on its
/// own avoidance), from the scenario's start.
pub fn follow_test(
    s: &Scenario,
    chaser: usize,
    table: &FollowTable,
    secs: f64,
) -> Result<(FollowTest, World), SimError> {
    follow_test_with(s, chaser, table, secs, None)
}

/// [`follow_test`], the chaser driven by what `put` puts in its slot.
pub fn follow_test_with<E: From<SimError>>(
    s: &Scenario,
    chaser: usize,
    table: &FollowTable,
    secs: f64,
    put: Option<PutController<'_, E>>,
) -> Result<(FollowTest, World), E> {
    let mut w = World::new(s)?;
    if let Some(p) = put {
        p(&mut w, chaser)?;
    }
    let avoid = *w.robots()[chaser].avoid_table();
    w.set_tables(chaser, avoid, Some(*table))?;
    let (mut goal, mut view) = (0_u64, 0_u64);
    let ran = w.run(
        Until::Seconds(secs),
        Observe(|w: &World| {
            if let Some(o) = w.robots()[chaser].output() {
                if o.report.behaviour == Behaviour::Follow {
                    view += 1;
                    if FollowState::from_index(o.report.state.into()).is_goal() {
                        goal += 1;
                    }
                }
            }
        }),
    )?;
    let target = first_of(&w, Kind::Target);
    let gap = target.map(|t| mean_gap(&w, chaser, t)).unwrap_or(f64::NAN);
    let n = ran.steps.max(1) as f64;
    Ok((
        FollowTest {
            seconds: secs,
            goal_pct: 100.0 * goal as f64 / n,
            in_view_pct: 100.0 * view as f64 / n,
            mean_gap_cm: gap,
        },
        w,
    ))
}

/// Mean distance from each point of robot `a`'s trail to the nearest point of robot `b`'s.
fn mean_gap(w: &World, a: usize, b: usize) -> f64 {
    let pa = w.robots()[a].trail().points();
    let pb = w.robots()[b].trail().points();
    if pa.is_empty() || pb.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = pa
        .iter()
        .map(|p| {
            pb.iter()
                .map(|q| (p.p - q.p).len())
                .fold(f64::MAX, f64::min)
        })
        .sum();
    sum / pa.len() as f64
}
