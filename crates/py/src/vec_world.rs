//! `teachbots.VecWorld`: n worlds of one scenario stepped together in Rust, across threads
//! (rayon), read and written as batches `(n, R, …)`.
//!
//! World `k` is trial `trial + k` of the scenario (its own random placement and noise
//! streams), so world `k` of a batch is step for step the world `World(scenario, seed,
//! trial + k)`: batching changes the speed, never the trajectories. Each world is stepped
//! by one thread (the worlds are small, so no world is split); the GIL is released while the
//! batch steps.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use numpy::ndarray::ArrayD;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use teachbots_brain::MotorCommand;
use teachbots_sim::{SimError, Until, World};

use crate::arrays::{self, CARRIERS};
use crate::errors::{self, guard};
use crate::world::{action, build, command, scenario};
use crate::{args, chunks};

/// A batch of worlds.
///
/// `VecWorld(n, scenario="multi-target", seed=None, trial=0, threads=None)`; `threads`
/// sets the worker threads (default: one per core).
#[pyclass(module = "teachbots._core")]
pub struct VecWorld {
    worlds: Vec<World>,
    robots: usize,
    first_trial: u32,
    pool: Option<rayon::ThreadPool>,
}

impl VecWorld {
    fn run<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// A `(n, R, width)` batch filled world by world, in parallel.
    fn batch<T: Copy + Default + Send + Sync>(
        &self,
        width: usize,
        fill: impl Fn(&World, &mut [T]) + Send + Sync,
    ) -> Vec<T> {
        let per = self.robots * width;
        let mut v = vec![T::default(); self.worlds.len() * per];
        self.run(|| {
            v.par_chunks_mut(per.max(1))
                .zip(self.worlds.par_iter())
                .for_each(|(o, w)| fill(w, o));
        });
        v
    }

    fn shape(&self, tail: &[usize]) -> Vec<usize> {
        let mut s = vec![self.worlds.len(), self.robots];
        s.extend_from_slice(tail);
        s
    }
}

/// Step consecutive worlds `k` steps each, one after another; adds the captures of world `i`
/// to `caps[i]`.
fn step_run(worlds: &mut [World], caps: &mut [u64], k: u64) -> Result<(), SimError> {
    for (w, c) in worlds.iter_mut().zip(caps) {
        *c += w.run(Until::Steps(k), ())?.captures as u64;
    }
    Ok(())
}

/// One run of consecutive worlds and their capture counts, taken by the thread that steps it.
type Run<'a> = Mutex<Option<(&'a mut [World], &'a mut [u64])>>;

/// Step every world `k` steps on `threads` threads, `broadcast` running its argument once on
/// each with the thread's index. Thread `t` owns block `t` of the worlds (the same worlds at
/// every call, so they stay in its core's cache: a core's L2 holds half of a 256-world batch,
/// not all of it) and steps its runs in order; a thread done with its own block then takes
/// the runs still waiting in the others' (a thread the OS holds back leaves its work to the
/// rest). Which thread steps a world changes nothing in it.
fn step_blocks(
    worlds: &mut [World],
    caps: &mut [u64],
    k: u64,
    threads: usize,
    broadcast: impl FnOnce(&(dyn Fn(usize) + Sync)),
) -> Result<(), SimError> {
    let block = worlds.len().div_ceil(threads).max(1);
    // A few runs per block, so that there is something left to take from a held-back thread.
    let run = block.div_ceil(4).max(1);
    let blocks: Vec<Vec<Run<'_>>> = worlds
        .chunks_mut(block)
        .zip(caps.chunks_mut(block))
        .map(|(ws, cs)| {
            ws.chunks_mut(run)
                .zip(cs.chunks_mut(run))
                .map(|r| Mutex::new(Some(r)))
                .collect()
        })
        .collect();
    let next: Vec<AtomicUsize> = blocks.iter().map(|_| AtomicUsize::new(0)).collect();
    let failed: Mutex<Option<SimError>> = Mutex::new(None);
    broadcast(&|t: usize| {
        for b in (0..blocks.len()).map(|j| (t + j) % blocks.len()) {
            loop {
                let i = next[b].fetch_add(1, Ordering::Relaxed);
                let Some(slot) = blocks[b].get(i) else { break };
                let taken = slot.lock().unwrap_or_else(|e| e.into_inner()).take();
                if let Some((ws, cs)) = taken {
                    if let Err(e) = step_run(ws, cs, k) {
                        let mut f = failed.lock().unwrap_or_else(|e| e.into_inner());
                        f.get_or_insert(e);
                    }
                }
            }
        }
    });
    match failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[pymethods]
impl VecWorld {
    #[new]
    #[pyo3(signature = (n, scenario = PathBuf::from("multi-target"), seed = None, trial = 0, threads = None))]
    fn new(
        n: usize,
        scenario: PathBuf,
        seed: Option<u64>,
        trial: u32,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(errors::value("VecWorld needs at least one world"));
        }
        let last = u32::try_from(n - 1)
            .ok()
            .and_then(|k| trial.checked_add(k))
            .ok_or_else(|| errors::value("trial + n - 1 does not fit in 32 bits"))?;
        let pool = match threads {
            Some(0) => return Err(errors::value("threads must be at least 1")),
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| errors::value(e.to_string()))?,
            ),
            None => None,
        };
        guard(|| {
            let s = self::scenario(&scenario, seed)?;
            // World 0 as `World(scenario, seed, trial)` builds it, the others its siblings:
            // the same worlds, sharing one copy of the scenario's fixed parts (static shapes,
            // their grids, the derived parameters), which keeps the batch small in the cache.
            let first = build(&s, trial)?;
            let mut worlds = Vec::with_capacity(n);
            for t in trial + 1..=last {
                worlds.push(first.sibling(t).map_err(errors::sim)?);
            }
            worlds.insert(0, first);
            let robots = worlds[0].robots().len();
            Ok(Self {
                worlds,
                robots,
                first_trial: trial,
                pool,
            })
        })
    }

    /// Number of worlds.
    #[getter]
    fn n(&self) -> usize {
        self.worlds.len()
    }

    /// Robots per world.
    #[getter]
    fn n_robots(&self) -> usize {
        self.robots
    }

    /// Worker threads used by a step.
    #[getter]
    fn threads(&self) -> usize {
        match &self.pool {
            Some(p) => p.current_num_threads(),
            None => rayon::current_num_threads(),
        }
    }

    fn __len__(&self) -> usize {
        self.worlds.len()
    }

    /// Step every world `k` control steps; returns the captures per world, `(n,)`.
    ///
    /// Each thread steps its own block of worlds (the same at every call, so they stay in its
    /// core's cache), in runs of consecutive worlds, one world after another (a world's steps
    /// of a chunk in a row); a thread done early takes the runs left in the other blocks. A
    /// large `k` is stepped in chunks, and Ctrl-C stops the call between two of them
    /// (`KeyboardInterrupt`; every world has then made the same number of steps).
    #[pyo3(signature = (k = 1))]
    fn step<'py>(&mut self, py: Python<'py>, k: u64) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let threads = self.threads();
        let chunk = chunks::steps_per_chunk(self.worlds.len() * self.robots);
        let worlds = &mut self.worlds;
        let pool = &self.pool;
        let mut caps = vec![0_u64; worlds.len()];
        chunks::detached(py, k, chunk, |n| {
            guard(|| {
                step_blocks(worlds, &mut caps, n, threads, |f| {
                    let each = |c: rayon::BroadcastContext<'_>| f(c.index());
                    match pool {
                        Some(p) => {
                            p.broadcast(each);
                        }
                        None => {
                            rayon::broadcast(each);
                        }
                    }
                })
                .map_err(errors::sim)
            })
        })?;
        arrays::array(py, &[caps.len()], caps)
    }

    /// Start world `i` anew at its own trial (`i=None`: every world).
    #[pyo3(signature = (i = None))]
    fn reset(&mut self, i: Option<usize>) -> PyResult<()> {
        let first = self.first_trial;
        guard(|| match i {
            Some(i) => {
                let n = self.worlds.len();
                let w = self.worlds.get_mut(i).ok_or_else(|| {
                    pyo3::exceptions::PyIndexError::new_err(format!("no world {i} (there are {n})"))
                })?;
                w.reset_trial(first + i as u32).map_err(errors::sim)
            }
            None => {
                for (k, w) in self.worlds.iter_mut().enumerate() {
                    w.reset_trial(first + k as u32).map_err(errors::sim)?;
                }
                Ok(())
            }
        })
    }

    /// Simulated time per world, ms, `(n,)`.
    fn time_ms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let v = self.worlds.iter().map(World::time_ms).collect();
        arrays::array(py, &[self.worlds.len()], v)
    }

    /// Whether every target of each world is captured, `(n,)`.
    fn all_captured<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let v = self.worlds.iter().map(World::all_captured).collect();
        arrays::array(py, &[self.worlds.len()], v)
    }

    /// Poses `(n, R, 3)`: x cm, y cm, heading rad.
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v = self.batch(3, arrays::poses);
        arrays::array(py, &self.shape(&[3]), v)
    }

    /// Wheel ground speeds `(n, R, 2)`, cm/s.
    fn wheels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v = self.batch(2, arrays::wheels);
        arrays::array(py, &self.shape(&[2]), v)
    }

    /// Raw readings as `World.sensors()`, batched: `distance` `(n, R, 4)`, `ir`
    /// `(n, R, 16, 3)`, `payload` `(n, R, 16, 2)`.
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.batch(4, arrays::distance);
        let (sw, pw) = (self.robots * CARRIERS * 3, self.robots * CARRIERS * 2);
        let mut s = vec![0_u32; self.worlds.len() * sw];
        let mut p = vec![0_u8; self.worlds.len() * pw];
        self.run(|| {
            s.par_chunks_mut(sw.max(1))
                .zip(p.par_chunks_mut(pw.max(1)))
                .zip(self.worlds.par_iter())
                .for_each(|((s, p), w)| arrays::ir(w, s, p));
        });
        let out = PyDict::new(py);
        out.set_item("distance", arrays::array(py, &self.shape(&[4]), d)?)?;
        out.set_item("ir", arrays::array(py, &self.shape(&[CARRIERS, 3]), s)?)?;
        out.set_item(
            "payload",
            arrays::array(py, &self.shape(&[CARRIERS, 2]), p)?,
        )?;
        Ok(out)
    }

    /// `World.outputs()`, batched: a dict of `(n, R, …)` arrays.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut o = arrays::Outputs::with_capacity(self.worlds.len() * self.robots);
        for w in &self.worlds {
            o.push(w);
        }
        o.into_dict(py, &[self.worlds.len(), self.robots])
    }

    /// Every robot's tables: `avoid` `(n, R, 16, 3)`, `follow` `(n, R, 9, 4)`.
    fn tables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = self.batch(48, arrays::avoid_tables);
        let f = self.batch(36, arrays::follow_tables);
        let d = PyDict::new(py);
        d.set_item("avoid", arrays::array(py, &self.shape(&[16, 3]), a)?)?;
        d.set_item("follow", arrays::array(py, &self.shape(&[9, 4]), f)?)?;
        Ok(d)
    }

    /// Hold buttons for every chaser: `actions` `(n, R)`, an integer array, -1 for none
    /// (ignored for targets, which have no remote).
    fn set_advice(&mut self, actions: Bound<'_, PyAny>) -> PyResult<()> {
        let want = [self.worlds.len(), self.robots];
        let a: ArrayD<i64> = args::ints(&actions, "actions")?;
        if a.shape() != want {
            return Err(errors::value(format!(
                "actions must have shape {want:?}, not {:?}",
                a.shape()
            )));
        }
        guard(|| {
            for (k, w) in self.worlds.iter_mut().enumerate() {
                for i in 0..self.robots {
                    if w.robots()[i].kind() != teachbots_sim::Kind::Chaser {
                        continue;
                    }
                    let x = a[[k, i]];
                    let adv = if x < 0 { None } else { Some(action(x)?) };
                    w.set_advice(i, adv).map_err(errors::sim)?;
                }
            }
            Ok(())
        })
    }

    /// Hold wheels: `wheels` `(n, R, 2)`, an integer array (% of max speed), where `mask`
    /// `(n, R)` (bool) is true; robots where it is false get their wheels back.
    fn set_manual(
        &mut self,
        wheels: Bound<'_, PyAny>,
        mask: PyReadonlyArrayDyn<'_, bool>,
    ) -> PyResult<()> {
        let (n, r) = (self.worlds.len(), self.robots);
        let wv: ArrayD<i64> = args::ints(&wheels, "wheels")?;
        if wv.shape() != [n, r, 2] || mask.shape() != [n, r] {
            return Err(errors::value(format!(
                "wheels must have shape ({n}, {r}, 2) and mask ({n}, {r}), not {:?} and {:?}",
                wv.shape(),
                mask.shape()
            )));
        }
        let mv = mask.as_array();
        let mut cmds: Vec<Option<MotorCommand>> = Vec::with_capacity(n * r);
        for k in 0..n {
            for i in 0..r {
                cmds.push(if mv[[k, i]] {
                    Some(command(wv[[k, i, 0]], wv[[k, i, 1]])?)
                } else {
                    None
                });
            }
        }
        guard(|| {
            for (w, c) in self.worlds.iter_mut().zip(cmds.chunks_exact(r)) {
                for (i, c) in c.iter().enumerate() {
                    w.override_wheels(i, *c).map_err(errors::sim)?;
                }
            }
            Ok(())
        })
    }

    /// The pose hash of each world, `(n,)`.
    fn pose_hashes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let v = self.worlds.iter().map(World::pose_hash).collect();
        arrays::array(py, &[self.worlds.len()], v)
    }

    fn __repr__(&self) -> String {
        format!(
            "VecWorld(n={}, scenario={:?}, robots={}, threads={})",
            self.worlds.len(),
            self.worlds[0].scenario().name,
            self.robots,
            self.threads()
        )
    }
}
