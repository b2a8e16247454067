//! The lab's runs and files from Python: `reproduce` (one shard or the whole run) and `merge`
//! (what `teachbots reproduce` and `teachbots merge` run), which `teachbots.sweep` spreads
//! over Ray tasks; and Q-table files (`teachbots-tables`: versioned, checksummed JSON).

use std::path::PathBuf;

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use teachbots_lab::reproduce::{self as lab_run, Options};
use teachbots_lab::settings::Settings;
use teachbots_tables::Tables;

use crate::arrays;
use crate::errors::{self, guard};
use crate::world::table;

/// Run `teachbots reproduce` into `out` and return the path it reports (the report, or the
/// shard's `shard.json`). `quick`, `seed`, `trials` as the CLI's flags; `shard=(k, n)` runs
/// only the E4 trials with `index % n == k` (`--shard K/N`); `jobs` worker threads (default:
/// all cores); progress goes to stderr unless `quiet`.
#[pyfunction]
#[pyo3(signature = (out, quick = false, seed = 1, trials = None, shard = None, jobs = None, quiet = true))]
#[allow(clippy::too_many_arguments)]
pub fn reproduce(
    py: Python<'_>,
    out: PathBuf,
    quick: bool,
    seed: u64,
    trials: Option<u32>,
    shard: Option<(u32, u32)>,
    jobs: Option<usize>,
    quiet: bool,
) -> PyResult<PathBuf> {
    if let Some((k, n)) = shard {
        if n == 0 || k >= n {
            return Err(errors::value(format!("shard {k}/{n}: need 0 <= K < N")));
        }
    }
    let mut settings = if quick {
        Settings::quick(seed)
    } else {
        Settings::full(seed)
    };
    if let Some(t) = trials {
        settings.trials = t;
    }
    let opts = Options {
        settings,
        out,
        shard,
        quiet,
        quick,
    };
    let pool = match jobs {
        Some(0) => return Err(errors::value("jobs must be at least 1")),
        Some(j) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(j)
                .build()
                .map_err(|e| errors::value(e.to_string()))?,
        ),
        None => None,
    };
    py.detach(|| {
        guard(|| {
            let go = || lab_run::run(&opts).map(|w| w.path).map_err(errors::lab);
            match &pool {
                Some(p) => p.install(go),
                None => go(),
            }
        })
    })
}

/// `teachbots merge --out OUT DIRS...`: combine shard folders into one report; returns its
/// path.
#[pyfunction]
pub fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: PathBuf) -> PyResult<PathBuf> {
    py.detach(|| {
        guard(|| {
            lab_run::merge(&dirs, &out)
                .map(|w| w.path)
                .map_err(errors::lab)
        })
    })
}

/// Read and check a Q-table file: a dict with `avoid` `(16, 3)` and `follow` `(9, 4)`
/// (uint8, None where the file has none) and `note`.
#[pyfunction]
pub fn load_tables<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let t = guard(|| teachbots_tables::load(&path).map_err(errors::table))?;
    let d = PyDict::new(py);
    let avoid: Option<Bound<'py, PyArrayDyn<u8>>> = t
        .avoid
        .map(|a| arrays::array(py, &[16, 3], a.rows().as_flattened().to_vec()))
        .transpose()?;
    let follow: Option<Bound<'py, PyArrayDyn<u8>>> = t
        .follow
        .map(|f| arrays::array(py, &[9, 4], f.rows().as_flattened().to_vec()))
        .transpose()?;
    d.set_item("avoid", avoid)?;
    d.set_item("follow", follow)?;
    d.set_item("note", t.note)?;
    Ok(d)
}

/// Write a Q-table file atomically (a temporary file, then a rename): either table or both.
#[pyfunction]
#[pyo3(signature = (path, avoid = None, follow = None, note = String::new()))]
pub fn save_tables(
    path: PathBuf,
    avoid: Option<Bound<'_, PyAny>>,
    follow: Option<Bound<'_, PyAny>>,
    note: String,
) -> PyResult<()> {
    if avoid.is_none() && follow.is_none() {
        return Err(errors::value("save_tables needs avoid, follow or both"));
    }
    let t = Tables {
        avoid: avoid.as_ref().map(|a| table(a, "avoid")).transpose()?,
        follow: follow.as_ref().map(|f| table(f, "follow")).transpose()?,
        note,
    };
    guard(|| teachbots_tables::save(&path, &t).map_err(errors::table))
}
