//! # teachbots-py — teachbots from Python
//!
//! The extension module `teachbots._core` of the Python package `teachbots` (an abi3 wheel,
//! CPython 3.9 and newer, built by maturin from `crates/py/pyproject.toml`). The Python half
//! of the package lives in `crates/py/python/teachbots/` (the Gymnasium and PettingZoo
//! environments, the Ray sweep, the benchmark).
//!
//! Why this shape:
//! * **The step loops stay in Rust.** `World.step(n)`, `VecWorld.step(k)` (n worlds on
//!   rayon's pool, the GIL released), the environments' steps ([`envs`]) and the teaching
//!   session ([`lesson`]) run whole in Rust; Python sees one call per step, never per robot.
//! * **numpy in and out, no copies per robot.** Every reading is one flat buffer for all
//!   robots (and all worlds) handed to numpy as it is ([`arrays`]).
//! * **One path through the world.** Nothing here simulates or learns on its own: the worlds
//!   are `teachbots_sim::World`s stepped by its one loop, `World::run` (the environments'
//!   agents and training target are its hooks), the teaching is the lab's `Lesson` and its
//!   `run`, the runs are the lab's `reproduce`, the baseline agent is the brain's `QTable`;
//!   what a chaser perceives and where a segment ends are the brain's own functions.
//! * **No crash of the interpreter.** Errors keep the crates' messages (file, line, field) as
//!   Python exceptions; panics are caught at every entry point ([`errors`]); array arguments
//!   are checked where they come in ([`args`]); Ctrl-C reaches long calls ([`chunks`]).
//!
//! Modules: [`world`] (`World`), [`vec_world`] (`VecWorld`), [`envs`] (the environments'
//! cores), [`lesson`] (`Lesson`, `teach`), [`agent`] (`CompactQ`), [`lab`] (`reproduce`,
//! `merge`, table files), [`render`], [`arrays`], [`args`], [`chunks`], [`errors`].
#![deny(missing_docs)]

use pyo3::prelude::*;
use teachbots_brain::{FollowState, Lights};

pub mod agent;
pub mod args;
pub mod arrays;
pub mod chunks;
pub mod envs;
pub mod errors;
pub mod lab;
pub mod lesson;
pub mod render;
pub mod vec_world;
pub mod world;

/// The follow state (0..=8) the lights show, or None when the target light is off (what a
/// teacher can tell from the robot's lights; the lab's `state_from_lights`).
#[pyfunction]
fn state_from_lights(lights: u8) -> Option<usize> {
    teachbots_lab::teacher::state_from_lights(Lights(lights)).map(FollowState::index)
}

/// The expert's action (0 right, 1 left, 2 forward, 3 stop) in follow state `state`.
#[pyfunction]
fn expert_action(state: usize) -> PyResult<usize> {
    if state >= FollowState::COUNT {
        return Err(errors::value(format!("state {state} is outside 0..9")));
    }
    Ok(FollowState::from_index(state).expert_action().index())
}

/// A follow state's label, e.g. `left/far` (angle/distance).
#[pyfunction]
fn state_label(state: usize) -> PyResult<&'static str> {
    if state >= FollowState::COUNT {
        return Err(errors::value(format!("state {state} is outside 0..9")));
    }
    Ok(FollowState::from_index(state).label())
}

/// The paper's state-weight reward for reaching follow state `state` (2, 1 or -1).
#[pyfunction]
fn state_weight_reward(state: usize) -> PyResult<i8> {
    if state >= FollowState::COUNT {
        return Err(errors::value(format!("state {state} is outside 0..9")));
    }
    Ok(envs::reward(FollowState::from_index(state)))
}

/// Panic inside the guard (tests check that it arrives as `InternalError`).
#[pyfunction]
fn _panic_for_test(message: String) -> PyResult<()> {
    errors::guard(|| -> PyResult<()> { std::panic::panic_any(message) })
}

/// teachbots' Rust core: worlds, batched worlds, environment cores, the teaching session,
/// the brain's compact Q-learning, and the lab's runs.
#[pymodule]
#[pyo3(name = "_core")]
fn core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<world::World>()?;
    m.add_class::<vec_world::VecWorld>()?;
    m.add_class::<envs::FollowCore>()?;
    m.add_class::<envs::MultiCore>()?;
    m.add_class::<lesson::Lesson>()?;
    m.add_class::<agent::CompactQ>()?;
    m.add_function(wrap_pyfunction!(lesson::teach, m)?)?;
    m.add_function(wrap_pyfunction!(lab::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(lab::merge, m)?)?;
    m.add_function(wrap_pyfunction!(lab::load_tables, m)?)?;
    m.add_function(wrap_pyfunction!(lab::save_tables, m)?)?;
    m.add_function(wrap_pyfunction!(state_from_lights, m)?)?;
    m.add_function(wrap_pyfunction!(expert_action, m)?)?;
    m.add_function(wrap_pyfunction!(state_label, m)?)?;
    m.add_function(wrap_pyfunction!(state_weight_reward, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("TeachbotsError", py.get_type::<errors::TeachbotsError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("SimError", py.get_type::<errors::SimError>())?;
    m.add("TableError", py.get_type::<errors::TableError>())?;
    m.add("LabError", py.get_type::<errors::LabError>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    m.add("Q_MAX", teachbots_brain::Q_MAX)?;
    m.add("LOST_REWARD", envs::LOST_REWARD)?;
    m.add("NO_TARGET", envs::NO_TARGET)?;
    m.add("FOLLOW_PERCEPT", envs::FOLLOW_PERCEPT)?;
    m.add("MULTI_PERCEPT", envs::MULTI_PERCEPT)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
