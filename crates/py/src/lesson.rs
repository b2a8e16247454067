//! Teaching from Python, in the lab's one teaching session.
//!
//! `teachbots.Lesson` is `teachbots_lab::lesson::Lesson` over the lab's `SimPupil` — the very
//! session E3, E5, the teaching page and `teachbots emulate` step — with the teacher chosen in
//! Python: one of the lab's (`"scripted"`, `"simulated_human"`, `"none"`) or any Python
//! callable `teacher(now_ms, lights) -> action | None`, which is put behind the lab's `Teacher`
//! trait. `Lesson.step` is the lab's `Lesson::step` and `Lesson.run` the lab's `Lesson::run`
//! (in chunks, so that Ctrl-C and a Python teacher's exception reach Python: [`Halting`]).
//! The session's `Tally` then keeps the numbers by the lab's rules, so a Python teacher's
//! criterion time is the same kind of number as E3's.
//!
//! `teachbots.teach` runs E3's own function (`teachbots_lab::follow::teach`) for one of the
//! lab's teachers, so the two can be compared (the tests do).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use teachbots_brain::{FollowAction, FollowTable, Lights};
use teachbots_lab::follow::{Arm, TeachResult, TeacherKind, follow_test, teach as lab_teach};
use teachbots_lab::lesson::{self as lab, Pupil, SimPupil, Tally};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::{Nobody, Scripted, SimulatedHuman, Teacher};
use teachbots_sim::{Scenario, SimError};

use crate::errors::{self, guard};
use crate::world::{scenario, table};
use crate::{arrays, chunks, render};

/// Control steps of a chunk of `Lesson.run` with a Python teacher (signals are checked
/// between chunks; a lab teacher's chunks are [`chunks::steps_per_chunk`]).
const PYTHON_CHUNK_STEPS: u64 = 256;

/// Who holds the remote.
enum Who {
    Scripted(Scripted),
    Human(SimulatedHuman),
    Nobody(Nobody),
    Python(Py<PyAny>),
}

/// A Python callable behind the lab's `Teacher` trait. An exception it raises is kept and
/// raised in Python after the step (the step itself runs with no button held); asked again
/// (the next step of a run), it raises `stop`, so that the [`Halting`] pupil ends the run.
struct PyTeacher<'a, 'py> {
    f: &'a Bound<'py, PyAny>,
    err: &'a mut Option<PyErr>,
    stop: &'a AtomicBool,
}

/// The lab's [`SimPupil`], which refuses to step once `stop` is raised: how a Python
/// teacher's exception ends the lab's `Lesson::run`, which has no other way out than an error
/// of its pupil.
pub struct Halting {
    sim: SimPupil,
    stop: Arc<AtomicBool>,
}

/// Why a step of the pupil did not happen.
pub enum Refused {
    /// The simulator refused.
    Sim(SimError),
    /// The Python teacher has failed.
    Teacher,
}

impl Pupil for Halting {
    type Error = Refused;
    fn now_ms(&self) -> u64 {
        self.sim.now_ms()
    }
    fn lights(&self) -> Lights {
        self.sim.lights()
    }
    fn learning(&self) -> bool {
        self.sim.learning()
    }
    fn set_learning(&mut self, learning: bool) -> Result<(), Refused> {
        self.sim.set_learning(learning).map_err(Refused::Sim)
    }
    fn table(&self) -> Option<FollowTable> {
        self.sim.table()
    }
    fn step(&mut self, button: Option<FollowAction>) -> Result<lab::Seen, Refused> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Refused::Teacher);
        }
        self.sim.step(button).map_err(Refused::Sim)
    }
}

/// An action from Python: None, an index 0..=3, or a name (`right`, `left`, `forward`,
/// `stop`, also `turn_right` and `turn_left`).
pub fn parse_action(v: &Bound<'_, PyAny>) -> PyResult<Option<FollowAction>> {
    if v.is_none() {
        return Ok(None);
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_cow()?;
        let s = s.as_ref();
        let name = s.strip_prefix("turn_").unwrap_or(s);
        return FollowAction::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .map(Some)
            .ok_or_else(|| {
                errors::value(format!(
                    "teacher returned {s:?}: not an action (right, left, forward, stop)"
                ))
            });
    }
    let i: i64 = v.extract().map_err(|_| {
        errors::value(format!(
            "teacher returned {}: expected None, an action index 0..=3 or an action name",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    crate::world::action(i).map(Some)
}

impl Teacher for PyTeacher<'_, '_> {
    fn advise(&mut self, now_ms: u32, lights: Lights) -> Option<FollowAction> {
        if self.err.is_some() {
            self.stop.store(true, Ordering::Relaxed);
            return None;
        }
        match self
            .f
            .call1((now_ms, lights.0))
            .and_then(|v| parse_action(&v))
        {
            Ok(a) => a,
            Err(e) => {
                *self.err = Some(e);
                None
            }
        }
    }
    fn name(&self) -> &'static str {
        "python"
    }
}

/// A teaching session of the first chaser of a scenario.
///
/// `Lesson(teacher, scenario="follow-training", seed=1, training=True, table=None)`:
/// `teacher` is `"scripted"`, `"simulated_human"` (the scenario's `[teacher]`), `"none"`, a
/// callable `teacher(now_ms, lights) -> action | None`, or an object with such an `advise`
/// method; `training` moves the first target as the scenario's `[training]` target (the
/// paper's special training environment); `table` is the follow table to start from (an integer
/// array `(9, 4)`; default: small random values from the seed, as E3 starts).
#[pyclass(module = "teachbots._core")]
pub struct Lesson {
    lesson: lab::Lesson<Halting>,
    who: Who,
    /// The pupil's `stop` (see [`PyTeacher`]).
    stop: Arc<AtomicBool>,
    name: String,
    scenario: Scenario,
    start_ms: u64,
}

/// The Python exception of a refused step.
fn refused(e: Refused) -> PyErr {
    match e {
        Refused::Sim(e) => errors::sim(e),
        Refused::Teacher => {
            errors::InternalError::new_err("the lesson stopped for a teacher with no error")
        }
    }
}

impl Lesson {
    /// `f` with the teacher: the lab's own, or the Python callable behind [`PyTeacher`]. An
    /// exception the callable raised is returned after `f`, and `stop` is lowered again, so
    /// that a later call steps on.
    fn with_teacher<T>(
        &mut self,
        py: Python<'_>,
        f: impl FnOnce(&mut lab::Lesson<Halting>, &mut dyn Teacher) -> Result<T, Refused>,
    ) -> PyResult<T> {
        let r = match &mut self.who {
            Who::Scripted(t) => f(&mut self.lesson, t),
            Who::Human(t) => f(&mut self.lesson, t),
            Who::Nobody(t) => f(&mut self.lesson, t),
            Who::Python(callable) => {
                let mut err = None;
                let mut t = PyTeacher {
                    f: callable.bind(py),
                    err: &mut err,
                    stop: &self.stop,
                };
                let r = f(&mut self.lesson, &mut t);
                self.stop.store(false, Ordering::Relaxed);
                if let Some(e) = err {
                    return Err(e);
                }
                r
            }
        };
        r.map_err(refused)
    }

    /// One chunk of [`Lesson::run`](lab::Lesson::run): the lab's, with the GIL released for a
    /// lab teacher.
    fn run_chunk(&mut self, py: Python<'_>, seconds: f64, stop_at_criterion: bool) -> PyResult<()> {
        if matches!(self.who, Who::Python(_)) {
            return self.with_teacher(py, |l, t| l.run(t, seconds, stop_at_criterion));
        }
        let (lesson, who) = (&mut self.lesson, &mut self.who);
        py.detach(|| {
            let t: &mut dyn Teacher = match who {
                Who::Scripted(t) => t,
                Who::Human(t) => t,
                Who::Nobody(t) => t,
                Who::Python(_) => {
                    return Err(errors::InternalError::new_err(
                        "a Python teacher stepped without the interpreter",
                    ));
                }
            };
            guard(|| lesson.run(t, seconds, stop_at_criterion).map_err(refused))
        })
    }
}

#[pymethods]
impl Lesson {
    #[new]
    #[pyo3(signature = (teacher, scenario = PathBuf::from("follow-training"), seed = 1, training = true, table = None))]
    fn new(
        teacher: &Bound<'_, PyAny>,
        scenario: PathBuf,
        seed: u64,
        training: bool,
        table: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let s = self::scenario(&scenario, Some(seed))?;
        let lab = LabSections::of(&s).map_err(errors::scenario)?;
        let (who, name) = if let Ok(k) = teacher.cast::<PyString>() {
            let k = k.to_cow()?;
            let k = k.as_ref();
            let who = match k {
                "scripted" => Who::Scripted(Scripted),
                "simulated_human" => Who::Human(SimulatedHuman::new(lab.teacher, seed)),
                "none" => Who::Nobody(Nobody),
                other => {
                    return Err(errors::value(format!(
                        "teacher {other:?} is not one of \"scripted\", \"simulated_human\", \"none\" or a callable"
                    )));
                }
            };
            (who, k.to_owned())
        } else {
            let f = if teacher.is_callable() {
                teacher.clone()
            } else {
                teacher.getattr("advise").map_err(|_| {
                    errors::value("teacher must be a name, a callable or have an advise method")
                })?
            };
            let name = teacher
                .getattr("__name__")
                .or_else(|_| teacher.get_type().getattr("__name__"))
                .and_then(|n| n.extract::<String>())
                .unwrap_or_else(|_| "python".into());
            (Who::Python(f.unbind()), name)
        };
        let given: Option<FollowTable> = match &table {
            Some(a) => Some(self::table(a, "follow")?),
            None => None,
        };
        guard(|| {
            // The lab's one recipe of a taught pupil: the first chaser from its small random
            // table of the session's root (the seed), unless one is given.
            let sim = SimPupil::recipe(&s)
                .table(given)
                .training(training.then_some(lab.training))
                .build()
                .map_err(errors::sim)?;
            let start_ms = sim.now_ms();
            let stop = Arc::new(AtomicBool::new(false));
            let pupil = Halting {
                sim,
                stop: Arc::clone(&stop),
            };
            Ok(Self {
                lesson: lab::Lesson::new(pupil),
                who,
                stop,
                name,
                scenario: s,
                start_ms,
            })
        })
    }

    /// The teacher's name (`scripted`, …, or the callable's `__name__`).
    #[getter]
    fn teacher(&self) -> String {
        self.name.clone()
    }

    /// One control step: the teacher sees the lights and holds a button (while learning), the
    /// chaser steps, the tally reads it. Returns `(t_ms, button, behaviour, state, action,
    /// reward)` (button and reward None when there was none; behaviour 0 avoid, 1 follow).
    #[allow(clippy::type_complexity)]
    fn step(&mut self, py: Python<'_>) -> PyResult<(u64, Option<u8>, u8, u8, u8, Option<i8>)> {
        guard(|| {
            let s = self.with_teacher(py, |l, t| l.step(t))?;
            let o = s.output.map(|o| o.report);
            Ok((
                s.t_ms,
                s.button.map(|b| b.index() as u8),
                o.map(|r| u8::from(r.behaviour == teachbots_brain::Behaviour::Follow))
                    .unwrap_or(arrays::NO_OUTPUT),
                o.map(|r| r.state).unwrap_or(0),
                o.map(|r| r.action).unwrap_or(0),
                o.and_then(|r| r.reward),
            ))
        })
    }

    /// Teach for `seconds` of simulated time (stopping at the follow criterion if asked): the
    /// lab's `Lesson::run`, in chunks between which Ctrl-C is heard (`KeyboardInterrupt`; the
    /// lesson keeps the steps it made). A teacher's exception ends it after the step it was
    /// raised in.
    #[pyo3(signature = (seconds, stop_at_criterion = false))]
    fn run(&mut self, py: Python<'_>, seconds: f64, stop_at_criterion: bool) -> PyResult<()> {
        if !(0.0..=1e7).contains(&seconds) {
            return Err(errors::value("seconds must be a non-negative number"));
        }
        // The lab's end of the run, which the chunks add up to: each runs the lab's run to
        // its own end, and the next begins where it stopped, so the steps are those of one
        // run of `seconds` (ms are whole, so `ms / 1000` seconds come back to `ms`).
        let end = self.lesson.pupil().now_ms() + (seconds * 1000.0).round() as u64;
        let world = self.lesson.pupil().sim.world();
        let steps = match self.who {
            Who::Python(_) => PYTHON_CHUNK_STEPS,
            _ => chunks::steps_per_chunk(world.robots().len()),
        };
        let chunk_ms = steps * u64::from(world.step_ms().max(1));
        loop {
            let now = self.lesson.pupil().now_ms();
            if now >= end {
                return Ok(());
            }
            let ms = (end - now).min(chunk_ms);
            guard(|| self.run_chunk(py, ms as f64 / 1000.0, stop_at_criterion))?;
            if stop_at_criterion && self.lesson.tally().criterion_ms.is_some() {
                return Ok(());
            }
            py.check_signals()?;
        }
    }

    /// Whether the chaser's follow table learns (False: test mode, no button is held).
    #[getter]
    fn learning(&self) -> bool {
        self.lesson.pupil().learning()
    }

    #[setter]
    fn set_learning(&mut self, learning: bool) -> PyResult<()> {
        self.lesson
            .pupil_mut()
            .set_learning(learning)
            .map_err(refused)
    }

    /// Simulated time, ms.
    #[getter]
    fn time_ms(&self) -> u64 {
        self.lesson.pupil().now_ms()
    }

    /// The lights the teacher sees now.
    #[getter]
    fn lights(&self) -> u8 {
        self.lesson.pupil().lights().0
    }

    /// The chaser's follow table now, `(9, 4)` uint8.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let t = self
            .lesson
            .pupil()
            .table()
            .unwrap_or_else(FollowTable::zeroed);
        arrays::array(py, &[9, 4], t.rows().as_flattened().to_vec())
    }

    /// The session's tally (the lab's rules), as a dict.
    #[getter]
    fn tally<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        tally_dict(py, self.lesson.tally())
    }

    /// The lab's E3 summary of this teaching (`TeachResult`: criterion, states met, like
    /// expert, ties, false punishments, the table, the learning curve), and with `test_s` the
    /// follow test of the taught table (E3's 2-minute test is `test_s=120`).
    #[pyo3(signature = (test_s = None))]
    fn result<'py>(&self, py: Python<'py>, test_s: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let pupil = &self.lesson.pupil().sim;
        let t = pupil.table().unwrap_or_else(FollowTable::zeroed);
        let step_ms = pupil.world().step_ms();
        let teach_s = (pupil.now_ms() - self.start_ms) as f64 / 1000.0;
        let mut r = TeachResult::of(
            TeacherKind::Person,
            teach_s,
            self.lesson.tally(),
            &t,
            step_ms,
        );
        if let Some(secs) = test_s {
            if !(secs.is_finite() && secs > 0.0 && secs <= 1e6) {
                return Err(errors::value("test_s must be a positive number of seconds"));
            }
            let (test, _) = guard(|| {
                follow_test(&self.scenario, pupil.chaser(), &t, secs).map_err(errors::sim)
            })?;
            r.test = Some(test);
        }
        let d = json(py, &r)?;
        d.set_item("teacher", &self.name)?;
        Ok(d.into_any())
    }

    /// The arena with the trails, `(H, W, 3)` uint8.
    #[pyo3(signature = (max_px = 480))]
    fn render<'py>(&self, py: Python<'py>, max_px: u32) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        render::rgb(py, self.lesson.pupil().sim.world(), max_px)
    }
}

/// A serialisable value as a Python dict (through JSON).
fn json<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyDict>> {
    let text =
        serde_json::to_string(v).map_err(|e| errors::InternalError::new_err(e.to_string()))?;
    let obj = py.import("json")?.call_method1("loads", (text,))?;
    Ok(obj.cast_into::<PyDict>()?)
}

fn tally_dict<'py>(py: Python<'py>, t: &Tally) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("taught_ms", t.taught_ms)?;
    d.set_item("met", t.met.to_vec())?;
    d.set_item("met_count", t.met_count())?;
    d.set_item("all_met_ms", t.all_met_ms)?;
    d.set_item("criterion_ms", t.criterion_ms)?;
    d.set_item("rewards", t.rewards)?;
    d.set_item("reward_sum", t.reward_sum)?;
    d.set_item("false_punishments", t.false_punishments)?;
    d.set_item("follow_steps", t.follow_steps)?;
    d.set_item("state_flips", t.state_flips)?;
    d.set_item("stops", t.stops)?;
    d.set_item("flips_after_stop", t.flips_after_stop)?;
    d.set_item("curve", t.curve.clone())?;
    d.set_item("reward_curve", t.reward_curve.clone())?;
    d.set_item("last_ms", t.last_ms)?;
    Ok(d)
}

/// E3's teaching of one chaser by one of the lab's teachers, exactly as `reproduce` runs it
/// (`teachbots_lab::follow::teach`): `teacher` `"scripted"`, `"simulated_human"` or `"none"`;
/// the training target and the simulated person from the scenario's `[training]` and
/// `[teacher]`; with `test_s`, the follow test. Returns the `TeachResult` as a dict.
#[pyfunction]
#[pyo3(signature = (teacher, seconds, seed = 1, scenario = PathBuf::from("follow-training"), test_s = None, stop_at_criterion = false))]
pub fn teach<'py>(
    py: Python<'py>,
    teacher: &str,
    seconds: f64,
    seed: u64,
    scenario: PathBuf,
    test_s: Option<f64>,
    stop_at_criterion: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = match teacher {
        "scripted" => TeacherKind::Scripted,
        "simulated_human" => TeacherKind::SimulatedHuman,
        "none" => TeacherKind::None,
        other => {
            return Err(errors::value(format!(
                "teacher {other:?} is not one of \"scripted\", \"simulated_human\", \"none\""
            )));
        }
    };
    if !(0.0..=1e7).contains(&seconds) {
        return Err(errors::value("seconds must be a non-negative number"));
    }
    let s = self::scenario(&scenario, None)?;
    let lab = LabSections::of(&s).map_err(errors::scenario)?;
    let arm = Arm {
        scenario: &s,
        teacher: kind,
        teach_s: seconds,
        stop_at_criterion,
        training: Some(lab.training),
        config: None,
    };
    let (r, _) =
        py.detach(|| guard(|| lab_teach(&arm, lab.teacher, seed, test_s).map_err(errors::sim)))?;
    json(py, &r)
}
