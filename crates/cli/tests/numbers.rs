//! Numbers on the command line: a bad one is a usage error (exit 2) that says the real limit,
//! never a panic, and a long one is not echoed back whole.

use crate::{teachbots, temp_dir};

/// Run, expect a usage error, and return its text.
fn usage_error(args: &[&str]) -> String {
    let out = teachbots(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !err.contains("panicked"),
        "teachbots {args:?} panicked:\n{err}"
    );
    assert_eq!(out.status.code(), Some(2), "teachbots {args:?}:\n{err}");
    err
}

#[test]
fn a_pace_too_small_for_a_duration_is_refused_not_a_panic() {
    let out = temp_dir("pace");
    let out = out.to_str().unwrap();
    for pace in ["1e-300", "0", "-1", "NaN", "inf", "1e300"] {
        let err = usage_error(&[
            "run",
            "open",
            "--seconds",
            "1",
            &format!("--pace={pace}"),
            "--out",
            out,
        ]);
        assert!(err.contains("--pace"), "{pace}: {err}");
        assert!(
            err.contains("0.01") && err.contains("10000"),
            "{pace}: {err}"
        );
    }
    // In range, it runs (paced: 0.1 s of simulated time at 10× takes 10 ms).
    let ok = teachbots(&[
        "run",
        "open",
        "--seconds",
        "0.1",
        "--pace",
        "10",
        "--out",
        out,
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn range_errors_say_the_real_limit() {
    let out = temp_dir("seconds");
    let out = out.to_str().unwrap();
    let err = usage_error(&["run", "open", "--seconds", "1e12", "--out", out]);
    assert!(err.contains("--seconds"), "{err}");
    assert!(err.contains("at most 10000000"), "{err}");
    assert!(!err.contains("positive number"), "{err}");
    let err = usage_error(&["run", "open", "--seconds", "0", "--out", out]);
    assert!(err.contains("more than 0"), "{err}");
    let err = usage_error(&["run", "open", "--seconds", "soon", "--out", out]);
    assert!(err.contains("not a number"), "{err}");
    let err = usage_error(&["teach", "--speed", "8"]);
    assert!(
        err.contains("--speed") && err.contains("0.25") && err.contains("4"),
        "{err}"
    );
    let err = usage_error(&["reproduce", "--trials", "4294967295"]);
    assert!(
        err.contains("--trials") && err.contains("at most 1000000"),
        "{err}"
    );
    let err = usage_error(&["reproduce", "--jobs", "0"]);
    assert!(
        err.contains("--jobs") && err.contains("at least 1"),
        "{err}"
    );
    let err = usage_error(&["run", "open", "--trial=-3", "--out", out]);
    assert!(err.contains("--trial") && err.contains("negative"), "{err}");
}

#[test]
fn a_300_digit_number_is_not_echoed_back() {
    let huge = "9".repeat(300);
    let out = temp_dir("huge");
    let out = out.to_str().unwrap();
    for args in [
        vec!["run", "open", "--seconds", &huge, "--out", out],
        vec!["run", "open", "--trial", &huge, "--out", out],
        vec!["run", "open", "--pace", &huge, "--out", out],
        vec!["reproduce", "--trials", &huge],
        vec!["reproduce", "--shard", &huge],
        vec!["teach", "--speed", &huge],
        vec!["teach", "--port", &huge],
        vec!["emulate", "--speed", &huge],
        vec!["emulate", "--steps", &huge],
        vec![
            "robot",
            "--port",
            "/dev/null",
            "--timeout-ms",
            &huge,
            "hello",
        ],
        vec!["bench", "sim", "--scale", &huge],
    ] {
        let err = usage_error(&args);
        assert!(
            !err.contains(&"9".repeat(40)) && !err.contains(&"0".repeat(40)),
            "{args:?} echoed the number back:\n{err}"
        );
        assert!(err.contains("300 characters"), "{args:?}: {err}");
    }
}
