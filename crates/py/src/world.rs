//! `teachbots.World`: one simulated world, stepped from Python, read and written as numpy
//! arrays (one array per quantity for all robots, never an object per robot).

use std::path::{Path, PathBuf};

use numpy::PyArrayDyn;
use numpy::ndarray::ArrayD;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use teachbots_brain::{AvoidTable, FollowAction, FollowTable, Mode, MotorCommand, Q_MAX};
use teachbots_sim::{Pose, Scenario, Until};

use crate::arrays::{self, CARRIERS};
use crate::errors::{self, guard};
use crate::{args, chunks, render};

/// A built-in scenario name or a TOML path, with an optional seed.
pub fn scenario(name_or_path: &Path, seed: Option<u64>) -> PyResult<Scenario> {
    let mut s = Scenario::resolve(&name_or_path.to_string_lossy()).map_err(errors::scenario)?;
    if let Some(seed) = seed {
        s.seed = seed;
    }
    Ok(s)
}

/// A world built for `trial` (random placement and noise streams derive from seed and trial).
pub fn build(s: &Scenario, trial: u32) -> PyResult<teachbots_sim::World> {
    let mut w = teachbots_sim::World::new(s).map_err(errors::sim)?;
    if trial != 0 {
        w.reset_trial(trial).map_err(errors::sim)?;
    }
    Ok(w)
}

/// A follow action from its index (0 turn right, 1 turn left, 2 forward, 3 stop).
pub fn action(a: i64) -> PyResult<FollowAction> {
    usize::try_from(a)
        .ok()
        .and_then(FollowAction::from_index)
        .ok_or_else(|| {
            errors::value(format!(
                "action {a} is not one of 0 (turn right), 1 (turn left), 2 (forward), 3 (stop)"
            ))
        })
}

/// A wheel command `(left, right)` in % of max speed, -100..=100.
pub fn command(left: i64, right: i64) -> PyResult<MotorCommand> {
    let pct = |v: i64, side: &str| {
        i8::try_from(v)
            .ok()
            .filter(|v| (-100..=100).contains(v))
            .ok_or_else(|| errors::value(format!("{side} wheel {v} is outside -100..=100 %")))
    };
    Ok(MotorCommand {
        left: pct(left, "left")?,
        right: pct(right, "right")?,
    })
}

/// A `(S, A)` table from the array argument `what` (any integer dtype, [`args::ints`]), every
/// value checked against `Q_MAX`.
pub fn table<const S: usize, const A: usize>(
    a: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<teachbots_brain::QTable<S, A>> {
    let v: ArrayD<u8> = args::ints(a, what)?;
    if v.shape() != [S, A] {
        return Err(errors::value(format!(
            "{what} table must have shape ({S}, {A}), not {:?}",
            v.shape()
        )));
    }
    let mut rows = [[0_u8; A]; S];
    for (s, row) in rows.iter_mut().enumerate() {
        for (k, q) in row.iter_mut().enumerate() {
            let x = v[[s, k]];
            if x > Q_MAX {
                return Err(errors::value(format!(
                    "{what} table [{s}, {k}] = {x} is above the largest Q-value {Q_MAX}"
                )));
            }
            *q = x;
        }
    }
    Ok(teachbots_brain::QTable::from_rows(rows))
}

/// One simulated world.
///
/// `World(scenario="multi-target", seed=None, trial=0)`: `scenario` is a built-in name
/// (`open`, `follow-training`, `multi-target`, `stand-in`) or a TOML file; `seed` replaces the
/// scenario's; `trial` picks the random placement and noise streams.
#[pyclass(module = "teachbots._core")]
pub struct World {
    pub(crate) w: teachbots_sim::World,
}

impl World {
    fn check(&self, i: usize) -> PyResult<()> {
        self.w.robot(i).map(|_| ()).map_err(errors::sim)
    }
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (scenario = PathBuf::from("multi-target"), seed = None, trial = 0))]
    fn new(scenario: PathBuf, seed: Option<u64>, trial: u32) -> PyResult<Self> {
        guard(|| {
            let s = self::scenario(&scenario, seed)?;
            Ok(Self {
                w: build(&s, trial)?,
            })
        })
    }

    /// Step `n` control steps (32 ms each by default); returns the captures in them. Ctrl-C
    /// stops a long call between chunks of steps (`KeyboardInterrupt`; the world keeps the
    /// steps it made).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<usize> {
        let chunk = chunks::steps_per_chunk(self.w.robots().len());
        let w = &mut self.w;
        let mut captures = 0;
        let mut run = |k: u64| {
            guard(|| {
                let ran = w.run(Until::Steps(k), ()).map_err(errors::sim)?;
                captures += ran.captures;
                Ok(())
            })
        };
        if n <= 16 {
            // Short calls keep the GIL: releasing it costs more than such a step.
            run(n)?;
        } else {
            chunks::detached(py, n, chunk, run)?;
        }
        Ok(captures)
    }

    /// Start trial `trial` (default: the same one again): new placement, brains' episodes
    /// reset (tables and modes kept), time and trails cleared.
    #[pyo3(signature = (trial = None))]
    fn reset(&mut self, trial: Option<u32>) -> PyResult<()> {
        let t = trial.unwrap_or(self.w.trial());
        guard(|| self.w.reset_trial(t).map_err(errors::sim))
    }

    /// Number of robots.
    #[getter]
    fn n_robots(&self) -> usize {
        self.w.robots().len()
    }

    /// Simulated time of this trial, ms.
    #[getter]
    fn time_ms(&self) -> u64 {
        self.w.time_ms()
    }

    /// Control steps since the trial began.
    #[getter]
    fn steps(&self) -> u64 {
        self.w.steps()
    }

    /// The control step, ms.
    #[getter]
    fn step_ms(&self) -> u32 {
        self.w.step_ms()
    }

    /// The current trial.
    #[getter]
    fn trial(&self) -> u32 {
        self.w.trial()
    }

    /// The seed of every random stream.
    #[getter]
    fn seed(&self) -> u64 {
        self.w.scenario().seed
    }

    /// The scenario's name.
    #[getter]
    fn scenario_name(&self) -> String {
        self.w.scenario().name.clone()
    }

    /// The arena `(width, height)`, cm.
    #[getter]
    fn arena(&self) -> (f64, f64) {
        let s = &self.w.scenario().world;
        (s.width, s.height)
    }

    /// Robot kinds, shape `(R,)`: 0 chaser, 1 target.
    fn kinds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let v = self.w.robots().iter().map(|r| arrays::kind_code(r.kind()));
        arrays::array(py, &[self.n_robots()], v.collect())
    }

    /// Robot IDs (= IR carriers), shape `(R,)`.
    fn ids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let v = self.w.robots().iter().map(|r| r.id());
        arrays::array(py, &[self.n_robots()], v.collect())
    }

    /// Poses, shape `(R, 3)`: x cm, y cm, heading rad. With `out` (a writeable, C-contiguous
    /// float64 array of shape `(R, 3)`), fills it and returns it.
    #[pyo3(signature = (out = None))]
    fn poses<'py>(
        &self,
        py: Python<'py>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n_robots();
        match out {
            Some(o) => {
                {
                    let mut rw = args::out_f64(&o, "out", &[n, 3])?;
                    let s = rw
                        .as_slice_mut()
                        .map_err(|e| errors::value(format!("out: {e}")))?;
                    arrays::poses(&self.w, s);
                }
                Ok(o.cast_into::<PyArrayDyn<f64>>()?)
            }
            None => {
                let mut v = vec![0.0; n * 3];
                arrays::poses(&self.w, &mut v);
                arrays::array(py, &[n, 3], v)
            }
        }
    }

    /// Wheel ground speeds, shape `(R, 2)`: left, right, cm/s.
    fn wheels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n_robots();
        let mut v = vec![0.0; n * 2];
        arrays::wheels(&self.w, &mut v);
        arrays::array(py, &[n, 2], v)
    }

    /// The raw readings the controllers got in the last step: `distance` `(R, 4)` uint8 (ADC:
    /// front-left, front-right, left, right), `ir` `(R, 16, 3)` uint32 (strength per carrier
    /// and receiver; 0: not heard), `payload` `(R, 16, 2)` uint8 (`[from, captive]` heard per
    /// carrier; 255: none).
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.n_robots();
        let mut d = vec![0; n * 4];
        arrays::distance(&self.w, &mut d);
        let (mut s, mut p) = (vec![0; n * CARRIERS * 3], vec![0; n * CARRIERS * 2]);
        arrays::ir(&self.w, &mut s, &mut p);
        let out = PyDict::new(py);
        out.set_item("distance", arrays::array(py, &[n, 4], d)?)?;
        out.set_item("ir", arrays::array(py, &[n, CARRIERS, 3], s)?)?;
        out.set_item("payload", arrays::array(py, &[n, CARRIERS, 2], p)?)?;
        Ok(out)
    }

    /// What each controller did in the last step, a dict of `(R, …)` arrays: `motor` (int8
    /// `[left, right]` %), `lights` (the light bits), `behaviour` (0 avoid, 1 follow, 2
    /// captured, 255 before the first step), `state`, `action`, `advised`, `reward` (with `rewarded`: whether
    /// the brain reported one) and `captured` (the target captured in this step, 255: none).
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut o = arrays::Outputs::with_capacity(self.n_robots());
        o.push(&self.w);
        o.into_dict(py, &[self.n_robots()])
    }

    /// The captures of this trial, a dict of arrays: `time_ms`, `chaser_index`, `chaser`,
    /// `target`, `x`, `y`.
    fn captures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.w.captures();
        let k = c.len();
        let d = PyDict::new(py);
        d.set_item(
            "time_ms",
            arrays::array(py, &[k], c.iter().map(|c| c.time_ms).collect())?,
        )?;
        d.set_item(
            "chaser_index",
            arrays::array(py, &[k], c.iter().map(|c| c.chaser_index as u32).collect())?,
        )?;
        d.set_item(
            "chaser",
            arrays::array(py, &[k], c.iter().map(|c| c.chaser).collect())?,
        )?;
        d.set_item(
            "target",
            arrays::array(py, &[k], c.iter().map(|c| c.target).collect())?,
        )?;
        d.set_item(
            "x",
            arrays::array(py, &[k], c.iter().map(|c| c.at.x).collect())?,
        )?;
        d.set_item(
            "y",
            arrays::array(py, &[k], c.iter().map(|c| c.at.y).collect())?,
        )?;
        Ok(d)
    }

    /// Whether every target has been captured in this trial.
    fn all_captured(&self) -> bool {
        self.w.all_captured()
    }

    /// Hold the remote's button for chaser `i` (an action index, or None to release); it stays
    /// until changed. A chaser in learning mode learns from it.
    #[pyo3(signature = (i, action))]
    fn set_advice(&mut self, i: usize, action: Option<i64>) -> PyResult<()> {
        let a = action.map(self::action).transpose()?;
        guard(|| self.w.set_advice(i, a).map_err(errors::sim))
    }

    /// Hold robot `i`'s wheels at `(left, right)` % of max speed, or give them back to its
    /// controller with None (`World::override_wheels` in the simulator). Its controller still
    /// steps: its lights, IR payload and captures go on.
    #[pyo3(signature = (i, wheels))]
    fn set_manual(&mut self, i: usize, wheels: Option<(i64, i64)>) -> PyResult<()> {
        let cmd = wheels.map(|(l, r)| command(l, r)).transpose()?;
        guard(|| self.w.override_wheels(i, cmd).map_err(errors::sim))
    }

    /// The same as `set_manual` (the simulator's name).
    #[pyo3(signature = (i, wheels))]
    fn override_wheels(&mut self, i: usize, wheels: Option<(i64, i64)>) -> PyResult<()> {
        self.set_manual(i, wheels)
    }

    /// Put robot `i` at `(x, y)` cm facing `heading` rad; its wheels stop. Every chaser's
    /// segment in progress ends unrewarded (the jump is no transition an action caused). A
    /// spot where its body would overlap a wall, a box or a cylinder, or stand inside one or
    /// outside the arena, is refused (`SimError`) and nothing moves.
    fn place(&mut self, i: usize, x: f64, y: f64, heading: f64) -> PyResult<()> {
        if !(x.is_finite() && y.is_finite() && heading.is_finite()) {
            return Err(errors::value(
                "place: x, y and heading must be finite numbers",
            ));
        }
        guard(|| self.w.place(i, Pose { x, y, heading }).map_err(errors::sim))
    }

    /// Which of robot `i`'s tables learn: `(learn_avoid, learn_follow)`.
    fn mode(&self, i: usize) -> PyResult<(bool, bool)> {
        let m = self.w.robot(i).map_err(errors::sim)?.mode();
        Ok((m.learn_avoid, m.learn_follow))
    }

    /// Set which of robot `i`'s tables learn.
    #[pyo3(signature = (i, learn_avoid = false, learn_follow = false))]
    fn set_mode(&mut self, i: usize, learn_avoid: bool, learn_follow: bool) -> PyResult<()> {
        let m = Mode {
            learn_avoid,
            learn_follow,
        };
        guard(|| self.w.set_mode(i, m).map_err(errors::sim))
    }

    /// Robot `i`'s follow table, `(9, 4)` uint8 (None for a target).
    fn follow_table<'py>(
        &self,
        py: Python<'py>,
        i: usize,
    ) -> PyResult<Option<Bound<'py, PyArrayDyn<u8>>>> {
        let r = self.w.robot(i).map_err(errors::sim)?;
        r.follow_table()
            .map(|t| arrays::array(py, &[9, 4], t.rows().as_flattened().to_vec()))
            .transpose()
    }

    /// Robot `i`'s avoidance table, `(16, 3)` uint8.
    fn avoid_table<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let r = self.w.robot(i).map_err(errors::sim)?;
        let v = r.avoid_table().rows().as_flattened().to_vec();
        arrays::array(py, &[16, 3], v)
    }

    /// Every robot's tables: `avoid` `(R, 16, 3)` and `follow` `(R, 9, 4)` (zeros for targets).
    fn tables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.n_robots();
        let (mut a, mut f) = (vec![0; n * 48], vec![0; n * 36]);
        arrays::avoid_tables(&self.w, &mut a);
        arrays::follow_tables(&self.w, &mut f);
        let d = PyDict::new(py);
        d.set_item("avoid", arrays::array(py, &[n, 16, 3], a)?)?;
        d.set_item("follow", arrays::array(py, &[n, 9, 4], f)?)?;
        Ok(d)
    }

    /// Replace robot `i`'s tables (integer arrays, values 0..=240; None keeps one). The
    /// brain's learning history is forgotten.
    #[pyo3(signature = (i, avoid = None, follow = None))]
    fn set_tables(
        &mut self,
        i: usize,
        avoid: Option<Bound<'_, PyAny>>,
        follow: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        self.check(i)?;
        let a: AvoidTable = match &avoid {
            Some(a) => table(a, "avoid")?,
            None => *self.w.robots()[i].avoid_table(),
        };
        let f: Option<FollowTable> = follow.as_ref().map(|f| table(f, "follow")).transpose()?;
        guard(|| self.w.set_tables(i, a, f).map_err(errors::sim))
    }

    /// The arena with every trail as an RGB image, `(H, W, 3)` uint8 (`max_px`: longer side).
    #[pyo3(signature = (max_px = 600))]
    fn render<'py>(&self, py: Python<'py>, max_px: u32) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        render::rgb(py, &self.w, max_px)
    }

    /// FNV-1a hash of every pose's bits: a trajectory fingerprint.
    fn pose_hash(&self) -> u64 {
        self.w.pose_hash()
    }

    fn __repr__(&self) -> String {
        format!(
            "World(scenario={:?}, seed={}, trial={}, robots={}, time_ms={})",
            self.w.scenario().name,
            self.w.scenario().seed,
            self.w.trial(),
            self.w.robots().len(),
            self.w.time_ms()
        )
    }
}
