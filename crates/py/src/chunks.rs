//! Long calls in chunks, so that Ctrl-C reaches them.
//!
//! Python's SIGINT handler only sets a flag, which the interpreter looks at between
//! bytecodes; a call into Rust that steps worlds for minutes never looks, so Ctrl-C would wait
//! for it to end. The calls that may run long (`World.step(n)`, `VecWorld.step(k)`,
//! `Lesson.run`) therefore work in chunks of about [`ROBOT_STEPS`] robot-steps (a few tens
//! of milliseconds; the GIL released during each) and call `Python::check_signals` between
//! them, with the GIL taken back for that moment: a `KeyboardInterrupt` ends the call there,
//! after a whole number of chunks. Chunks change nothing else: a world steps the same whether
//! its steps come in one run or in several.

use pyo3::prelude::*;

/// Robot-steps per chunk (each robot of each world, one control step): 65,536 take about
/// 50 ms at the release build's speed on one core.
pub const ROBOT_STEPS: u64 = 1 << 16;

/// Control steps per chunk for `robots` robots in all.
pub fn steps_per_chunk(robots: usize) -> u64 {
    ROBOT_STEPS / (robots.max(1) as u64).min(ROBOT_STEPS)
}

/// `total` steps in chunks of at most `chunk`: `f(n)` runs `n` of them with the GIL released;
/// Python's signal handlers run between chunks, and an exception they raise ends the call.
pub fn detached(
    py: Python<'_>,
    total: u64,
    chunk: u64,
    mut f: impl FnMut(u64) -> PyResult<()> + Send,
) -> PyResult<()> {
    let chunk = chunk.max(1);
    let mut done = 0;
    while done < total {
        let n = chunk.min(total - done);
        py.detach(|| f(n))?;
        done += n;
        if done < total {
            py.check_signals()?;
        }
    }
    Ok(())
}
