//! The files of a run's folder besides the report: the learned tables, the data, the shard's
//! figures copied into a merged folder. Every file is written atomically (a temporary file,
//! then a rename), so a run killed half way never leaves a half-written file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use teachbots_tables::{Tables, to_c_header, write_atomic};

use crate::multi_target::{Cause, Trial};

use super::{LabError, Shard};

pub(crate) fn file_err(path: &Path, e: impl std::fmt::Display) -> LabError {
    LabError::File {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

pub(crate) fn write(path: &Path, text: &str) -> Result<(), LabError> {
    write_bytes(path, text.as_bytes())
}

pub(crate) fn write_png_bytes(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    write_bytes(path, bytes)
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| file_err(d, e))?;
    }
    write_atomic(path, bytes).map_err(LabError::from)
}

/// Copy the figures and scenarios of the first shard's folder `from` (identical in every
/// shard) into `out`, unless they are the same folder.
pub(super) fn copy_shared(from: &Path, out: &Path) -> Result<(), LabError> {
    if from == out {
        return Ok(());
    }
    for sub in ["figures", "scenarios"] {
        let from = from.join(sub);
        if let Ok(rd) = std::fs::read_dir(&from) {
            for e in rd.flatten() {
                let to: PathBuf = out.join(sub).join(e.file_name());
                std::fs::create_dir_all(out.join(sub)).map_err(|x| file_err(&to, x))?;
                std::fs::copy(e.path(), &to).map_err(|x| file_err(&to, x))?;
            }
        }
    }
    Ok(())
}

/// `tables/`: the learned tables as JSON (and C headers for a firmware build).
pub(super) fn tables(first: &Shard, out: &Path) -> Result<(), LabError> {
    let both = Tables::both(
        first.e1.tables[0],
        first.e3[0].table,
        format!(
            "teachbots reproduce, seed {}: avoidance from E1, follow taught by the scripted teacher in E3",
            first.settings.seed
        ),
    );
    write(&out.join("tables/learned.json"), &both.to_json())?;
    write(&out.join("tables/learned.h"), &to_c_header(&both))?;
    for r in &first.e3 {
        let t = Tables {
            avoid: None,
            follow: Some(r.table),
            note: format!("E3 follow table, teacher {}", r.teacher.name()),
        };
        write(
            &out.join(format!("tables/e3_follow_{}.json", r.teacher.name())),
            &t.to_json(),
        )?;
    }
    if let Some(r) = &first.e3_tones {
        let t = Tables {
            avoid: None,
            follow: Some(r.table),
            note: "E3b follow table, tone detectors (the real robot's locator), taught by the simulated human".into(),
        };
        write(&out.join("tables/e3_follow_tones.json"), &t.to_json())?;
        write(&out.join("tables/e3_follow_tones.h"), &to_c_header(&t))?;
    }
    Ok(())
}

/// `data/`: every E4 trial and E2's reward records as CSV, E1–E3, E5 and the yardstick as
/// JSON.
pub(super) fn data(first: &Shard, trials: &[Trial], out: &Path) -> Result<(), LabError> {
    let mut csv =
        String::from("trial,learned_s,expert_s,learned_captured,hand_s,learned_cause,hand_cause\n");
    for t in trials {
        let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_default();
        let c = |v: Option<Cause>| v.map(Cause::name).unwrap_or_default();
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            t.index,
            f(t.learned_s),
            f(t.expert_s),
            t.learned_captured,
            f(t.hand_s),
            c(t.learned_cause),
            c(t.hand_cause)
        );
    }
    write(&out.join("data/e4_trials.csv"), &csv)?;
    let mut rcsv = String::from("robot,seconds,cumulative_reward\n");
    for r in &first.e2.rewards {
        for (t, v) in &r.points {
            let _ = writeln!(rcsv, "{},{t:.3},{v}", r.id);
        }
    }
    write(&out.join("data/e2_rewards.csv"), &rcsv)?;
    for (name, v) in [
        ("e1", serde_json::to_value(&first.e1)),
        ("e2", serde_json::to_value(&first.e2)),
        ("e3", serde_json::to_value(&first.e3)),
        ("e3_tones", serde_json::to_value(&first.e3_tones)),
        ("e5", serde_json::to_value(&first.e5)),
        ("yardstick", serde_json::to_value(&first.yardstick)),
    ] {
        let v = v.map_err(|e| file_err(out, e))?;
        write(
            &out.join(format!("data/{name}.json")),
            &serde_json::to_string_pretty(&v).unwrap_or_default(),
        )?;
    }
    Ok(())
}
