//! Errors cross into Python as exceptions, never as a crash of the interpreter.
//!
//! * The crates' own errors keep their messages: a bad scenario file says its file, line and
//!   field exactly as `teachbots run` prints it (the CLI prints the same `Display`).
//! * Arguments that Python got wrong (a table of the wrong shape, a robot index out of range)
//!   are `ValueError`s and `IndexError`s, as Python users expect.
//! * A panic in Rust (a bug) must not unwind into the interpreter: every entry point runs in
//!   [`guard`], which catches it and raises `teachbots.InternalError` with the panic message.
//!   (PyO3 would also catch it at the boundary, but as a `BaseException` that ordinary
//!   `except Exception` does not catch.)

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::exceptions::{PyException, PyIndexError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    teachbots,
    TeachbotsError,
    PyException,
    "Base class of teachbots' own errors."
);
pyo3::create_exception!(
    teachbots,
    ScenarioError,
    TeachbotsError,
    "A scenario (built-in name or TOML file) that cannot be read: file, line and field."
);
pyo3::create_exception!(
    teachbots,
    SimError,
    TeachbotsError,
    "The simulator refused: no free spot to place a robot, no such robot, not a chaser."
);
pyo3::create_exception!(
    teachbots,
    TableError,
    TeachbotsError,
    "A Q-table file that cannot be read or written: file, line or field."
);
pyo3::create_exception!(
    teachbots,
    LabError,
    TeachbotsError,
    "A reproduce run or a merge of shards failed (the message names the folder or shard)."
);
pyo3::create_exception!(
    teachbots,
    InternalError,
    TeachbotsError,
    "A bug in teachbots (a Rust panic, caught before it reached the interpreter)."
);

/// The Python exception for a simulator error.
pub fn sim(e: teachbots_sim::SimError) -> PyErr {
    match e {
        teachbots_sim::SimError::NoSuchRobot(_) => PyIndexError::new_err(e.to_string()),
        _ => SimError::new_err(e.to_string()),
    }
}

/// The Python exception for a scenario error (the CLI's message).
pub fn scenario(e: teachbots_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// The Python exception for a table file error.
pub fn table(e: teachbots_tables::TableError) -> PyErr {
    TableError::new_err(e.to_string())
}

/// The Python exception for a lab error.
pub fn lab(e: teachbots_lab::reproduce::LabError) -> PyErr {
    use teachbots_lab::reproduce::LabError as L;
    match e {
        L::Scenario(e) => scenario(e),
        L::Sim(e) => sim(e),
        L::Table(e) => table(e),
        e => LabError::new_err(e.to_string()),
    }
}

/// A `ValueError`.
pub fn value(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Run `f`, turning a panic into `InternalError` (see the module docs).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            Err(InternalError::new_err(format!(
                "internal error (a bug in teachbots, please report it): {msg}"
            )))
        }
    }
}
