//! Checks of `shard.json` files before `teachbots merge` trusts them.
//!
//! A shard file is data a person can edit, or one written by an older teachbots: its counts
//! must not allocate without bound, every vector the report reads from must be there with the
//! right shape, and the E4 trials must be exactly the ones the shard was given (each index
//! `< settings.trials`, `index % N == K`, none twice, none missing). Every error names the
//! file and the field, as the scenario and table files' errors do. (The Q-tables are typed,
//! so a table of the wrong shape or with a value above `Q_MAX` is refused as the file is read
//! (`teachbots_tables::rows`), with the line and column.)

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::follow::TeacherKind;
use crate::reproduce::{LabError, Shard};
use crate::settings::MAX_TRIALS;

fn bad(path: &Path, field: impl Into<String>, message: impl Into<String>) -> LabError {
    LabError::Shard {
        path: path.to_owned(),
        field: field.into(),
        message: message.into(),
    }
}

fn finite_in(path: &Path, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), LabError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(bad(path, field, format!("is {v:e}, outside {lo}..={hi}")))
    }
}

/// One shard on its own: settings, shapes and its own trials.
fn check_one(path: &Path, s: &Shard) -> Result<(), LabError> {
    let set = &s.settings;
    if set.trials > MAX_TRIALS {
        return Err(bad(
            path,
            "settings.trials",
            format!("is {}, at most {MAX_TRIALS}", set.trials),
        ));
    }
    finite_in(path, "settings.limit_s", set.limit_s, 1.0, 86_400.0)?;
    let (k, n) = s.shard;
    if n == 0 || n > MAX_TRIALS || k >= n {
        return Err(bad(
            path,
            "shard",
            format!("is [{k}, {n}]: need 0 <= K < N <= {MAX_TRIALS}"),
        ));
    }
    for (name, r) in [("e1", &s.e1), ("e2", &s.e2)] {
        if r.robots == 0 || r.robots > 64 {
            return Err(bad(path, format!("{name}.robots"), "must be 1..=64"));
        }
        let want = r.robots;
        for (field, len) in [
            ("collisions_per_min", r.collisions_per_min.len()),
            (
                "learning_collisions_per_min",
                r.learning_collisions_per_min.len(),
            ),
            ("tables", r.tables.len()),
            ("rewards", r.rewards.len()),
        ] {
            if len != want {
                return Err(bad(
                    path,
                    format!("{name}.{field}"),
                    format!("has {len} entries for {} robot(s)", r.robots),
                ));
            }
        }
    }
    if s.e3.first().map(|r| r.teacher) != Some(TeacherKind::Scripted) {
        return Err(bad(
            path,
            "e3",
            "must start with the scripted teacher's run (the report's tables come from it)",
        ));
    }
    // E4: exactly this shard's trials.
    let want = set.trials.saturating_sub(k).div_ceil(n);
    let mut seen = BTreeSet::new();
    for (j, t) in s.e4.iter().enumerate() {
        let field = format!("e4[{j}]");
        if t.index >= set.trials {
            return Err(bad(
                path,
                format!("{field}.index"),
                format!("is {}, but the run has {} trials", t.index, set.trials),
            ));
        }
        if t.index % n != k {
            return Err(bad(
                path,
                format!("{field}.index"),
                format!(
                    "trial {} belongs to shard {}/{n}, not {k}/{n}",
                    t.index,
                    t.index % n
                ),
            ));
        }
        if !seen.insert(t.index) {
            return Err(bad(
                path,
                format!("{field}.index"),
                format!("trial {} is given twice", t.index),
            ));
        }
        for (name, v) in [("learned_s", t.learned_s), ("expert_s", t.expert_s)] {
            if let Some(v) = v {
                finite_in(path, &format!("{field}.{name}"), v, 0.0, set.limit_s)?;
            }
        }
        if t.learned_captured > 64 {
            return Err(bad(
                path,
                format!("{field}.learned_captured"),
                format!("is {}, more targets than a world holds", t.learned_captured),
            ));
        }
    }
    if seen.len() as u64 != u64::from(want) {
        return Err(bad(
            path,
            "e4",
            format!(
                "holds {} trials; shard {k}/{n} of {} trials has {want}",
                seen.len(),
                set.trials
            ),
        ));
    }
    Ok(())
}

/// Check every shard, and that they belong together: the same settings and results outside
/// E4 (every shard ran them with the same seed), one shard count, each shard once, none
/// missing.
pub(crate) fn check(shards: &[(PathBuf, Shard)]) -> Result<(), LabError> {
    let Some((first_path, first)) = shards.first() else {
        return Err(LabError::Merge("no shard folders given".into()));
    };
    for (p, s) in shards {
        check_one(p, s)?;
    }
    let n = first.shard.1;
    let same = |a: &Shard, b: &Shard| -> bool {
        let j = |s: &Shard| {
            serde_json::to_string(&(&s.e1, &s.e2, &s.e3, &s.e3_tones, &s.e5, &s.yardstick))
                .unwrap_or_default()
        };
        a.quick == b.quick && j(a) == j(b)
    };
    let mut seen = BTreeSet::new();
    for (p, s) in shards {
        if s.settings != first.settings || s.shard.1 != n {
            return Err(bad(
                p,
                "settings",
                format!(
                    "differ from {}'s (other settings or shard count)",
                    first_path.display()
                ),
            ));
        }
        if !same(s, first) {
            return Err(bad(
                p,
                "e1..e5",
                format!(
                    "differ from {}'s: shards of one run share E1–E3 and E5",
                    first_path.display()
                ),
            ));
        }
        if !seen.insert(s.shard.0) {
            return Err(bad(
                p,
                "shard",
                format!("shard {}/{n} is given twice", s.shard.0),
            ));
        }
    }
    if seen.len() as u64 != u64::from(n) {
        let missing = (0..n).find(|k| !seen.contains(k)).unwrap_or(0);
        return Err(LabError::Merge(format!("shard {missing}/{n} is missing")));
    }
    Ok(())
}
