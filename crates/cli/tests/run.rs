//! `teachbots run` checks the lab's sections of the scenario it runs: a bad `[teacher]` or
//! `[training]` field is refused with its file, line and field (and nothing is written).

use teachbots_sim::Scenario;

use crate::{teachbots, temp_dir};

/// `follow-training` with the line that starts with `key =` replaced by `line`; the 1-based
/// line number it is on.
fn with_line(key: &str, line: &str) -> (String, usize) {
    let text = Scenario::builtin_text("follow-training").unwrap();
    let mut at = 0;
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if l.trim_start().starts_with(&format!("{key} =")) {
                at = i + 1;
                line.to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect();
    assert!(at > 0, "follow-training has a `{key}` line");
    (out.join("\n") + "\n", at)
}

#[test]
fn run_refuses_a_bad_teacher_or_training_field_with_file_line_and_field() {
    let dir = temp_dir("run-lab-sections");
    for (key, line, field, says) in [
        (
            "error_rate",
            "error_rate = 1.5",
            "teacher.error_rate",
            "outside 0..=1",
        ),
        (
            "turn_pct",
            "turn_pct = 120",
            "training.turn_pct",
            "-100..=100",
        ),
        (
            "turn_pct",
            "turn_pcts = 40",
            "training.turn_pcts",
            "unknown field",
        ),
    ] {
        let (text, at) = with_line(key, line);
        let file = dir.join(format!("{key}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.join(format!("{key}-out"));
        let o = teachbots(&[
            "run",
            file.to_str().unwrap(),
            "--seconds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{line}: accepted");
        let place = format!("{}:{at}:", file.display());
        assert!(err.contains(&place), "{line}: no {place} in {err}");
        assert!(
            err.contains(&format!("`{field}`")),
            "{line}: no {field} in {err}"
        );
        assert!(err.contains(says), "{line}: no {says:?} in {err}");
        assert!(!out.exists(), "{line}: {} written", out.display());
    }
    // The unchanged file runs.
    let (text, _) = with_line("error_rate", "error_rate = 0.10");
    let file = dir.join("good.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("good-out");
    let o = teachbots(&[
        "run",
        file.to_str().unwrap(),
        "--seconds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("summary.json").exists());
}
