//! `merge` with shard files that were edited or come from another version: each is a clear
//! error naming the file and the field, never a panic, a huge allocation or a wrong report.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use teachbots_lab::reproduce::{Options, merge, run};
use teachbots_lab::settings::Settings;

fn settings() -> Settings {
    Settings {
        trials: 6,
        limit_s: 20.0,
        e1_learn_s: 10.0,
        e2_learn_s: 10.0,
        e3_teach_s: 10.0,
        e3_tones_teach_s: 10.0,
        e5_seeds: 2,
        e5_long_s: 10.0,
        ..Settings::quick(5)
    }
}

/// Two good shard folders (0/2 and 1/2) of one run, made once per test.
fn good_shards(name: &str) -> (PathBuf, [Value; 2]) {
    let base = crate::temp_dir(name);
    let mut v = Vec::new();
    for k in 0..2 {
        let d = base.join(format!("good{k}"));
        run(&Options {
            settings: settings(),
            out: d.clone(),
            shard: Some((k, 2)),
            quiet: true,
            quick: true,
        })
        .unwrap();
        v.push(serde_json::from_slice(&std::fs::read(d.join("shard.json")).unwrap()).unwrap());
    }
    let [a, b] = <[Value; 2]>::try_from(v).unwrap();
    (base, [a, b])
}

/// Write two shard files into fresh folders and merge them: the error text (or what was
/// written), the first file, and whether a report was written.
fn merge_error(base: &Path, case: &str, shards: [&Value; 2]) -> (String, PathBuf, bool) {
    let mut dirs = Vec::new();
    for (k, s) in shards.into_iter().enumerate() {
        let d = base.join(format!("{case}-{k}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("shard.json"), s.to_string()).unwrap();
        dirs.push(d);
    }
    let out = base.join(format!("{case}-merged"));
    let e = merge(&dirs, &out)
        .map(|w| format!("merged without an error into {}", w.path.display()))
        .unwrap_or_else(|e| e.to_string());
    let wrote = out.join("summary.json").exists();
    (e, dirs[0].join("shard.json"), wrote)
}

fn expect(base: &Path, case: &str, shards: [&Value; 2], field: &str, says: &str) {
    let (e, first, wrote) = merge_error(base, case, shards);
    assert!(!wrote, "{case}: a report was written: {e}");
    let second = first
        .to_string_lossy()
        .replace("-0/shard.json", "-1/shard.json");
    assert!(
        e.contains(&*first.to_string_lossy()) || e.contains(&second),
        "{case}: the error names no file: {e}"
    );
    assert!(
        e.contains(field),
        "{case}: the error names no field {field:?}: {e}"
    );
    assert!(e.contains(says), "{case}: expected {says:?} in: {e}");
}

#[test]
fn the_good_shards_merge() {
    let (base, [a, b]) = good_shards("shards-good");
    let (e, _, wrote) = merge_error(&base, "good", [&a, &b]);
    assert!(e.starts_with("merged without an error") && wrote, "{e}");
}

#[test]
fn huge_counts_are_refused() {
    let (base, [a, b]) = good_shards("shards-counts");
    // Two shards that claim 4,294,967,295 trials but hold 6.
    let (mut a1, mut b1) = (a.clone(), b.clone());
    a1["settings"]["trials"] = json!(u32::MAX);
    b1["settings"]["trials"] = json!(u32::MAX);
    expect(
        &base,
        "trials",
        [&a1, &b1],
        "settings.trials",
        "at most 1000000",
    );
    // A shard count of u32::MAX (`vec![false; n]` would be 4 GB).
    let (mut a2, mut b2) = (a.clone(), b.clone());
    a2["shard"] = json!([0, u32::MAX]);
    b2["shard"] = json!([1, u32::MAX]);
    expect(&base, "count", [&a2, &b2], "shard", "N <= 1000000");
    // More trials claimed than the shards hold.
    let (mut a3, mut b3) = (a.clone(), b.clone());
    a3["settings"]["trials"] = json!(20);
    b3["settings"]["trials"] = json!(20);
    expect(&base, "claimed", [&a3, &b3], "e4", "holds 3 trials");
}

#[test]
fn empty_or_short_vectors_are_refused() {
    let (base, [a, b]) = good_shards("shards-empty");
    for (field, path) in [
        ("e1.tables", "/e1/tables"),
        ("e1.collisions_per_min", "/e1/collisions_per_min"),
        ("e3", "/e3"),
    ] {
        let (mut a1, mut b1) = (a.clone(), b.clone());
        *a1.pointer_mut(path).unwrap() = json!([]);
        *b1.pointer_mut(path).unwrap() = json!([]);
        expect(&base, &field.replace('.', "-"), [&a1, &b1], field, "");
    }
    // A table with rows missing (it would be filled with zeros) or a value above 240 (it
    // would be clamped): the tables are typed, so reading the file refuses them; the error
    // gives the line and column in place of the field.
    let (mut a2, mut b2) = (a.clone(), b.clone());
    for s in [&mut a2, &mut b2] {
        s["e3"][0]["table"].as_array_mut().unwrap().truncate(5);
    }
    expect(
        &base,
        "rows",
        [&a2, &b2],
        "line",
        "a table of 9 states has 5 rows",
    );
    let (mut a3, mut b3) = (a.clone(), b.clone());
    for s in [&mut a3, &mut b3] {
        s["e1"]["tables"][0][2][1] = json!(250);
    }
    expect(
        &base,
        "values",
        [&a3, &b3],
        "line",
        "table 0: row 2 holds 250, above the largest Q-value 240",
    );
}

#[test]
fn trials_outside_the_shard_or_twice_are_refused() {
    let (base, [a, b]) = good_shards("shards-trials");
    // Shard 0/2 holds trials 0, 2, 4.
    let (mut a1, b1) = (a.clone(), b.clone());
    a1["e4"][1]["index"] = json!(1);
    expect(
        &base,
        "foreign",
        [&a1, &b1],
        "e4[1].index",
        "belongs to shard 1/2",
    );
    let (mut a2, b2) = (a.clone(), b.clone());
    a2["e4"][1]["index"] = json!(0);
    expect(&base, "twice", [&a2, &b2], "e4[1].index", "given twice");
    let (mut a3, b3) = (a.clone(), b.clone());
    a3["e4"][2]["index"] = json!(4000);
    expect(
        &base,
        "beyond",
        [&a3, &b3],
        "e4[2].index",
        "the run has 6 trials",
    );
    let (mut a4, b4) = (a.clone(), b.clone());
    a4["e4"].as_array_mut().unwrap().pop();
    expect(&base, "missing", [&a4, &b4], "e4", "holds 2 trials");
    let (mut a5, b5) = (a.clone(), b.clone());
    a5["e4"][0]["learned_s"] = json!(-5.0);
    expect(&base, "time", [&a5, &b5], "e4[0].learned_s", "outside");
    // The same shard twice.
    expect(&base, "same", [&a, &a], "shard", "given twice");
    // Results outside E4 that differ between shards.
    let (a6, mut b6) = (a.clone(), b.clone());
    b6["e1"]["collisions_per_min"][0] = json!(0.5);
    expect(&base, "e1", [&a6, &b6], "e1..e5", "differ");
}
