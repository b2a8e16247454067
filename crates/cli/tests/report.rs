//! `teachbots report SESSION_DIR` on the session the teaching page's engine recorded (the
//! fixture `crates/web/tests/fixtures/page-session`, which `crates/web/tests/fixture.rs`
//! proves is the page's own recording): the report replays it and shows the criterion time,
//! the states met and the time taught that the page showed.

use std::path::{Path, PathBuf};

use crate::{teachbots, temp_dir};

fn page_session() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../web/tests/fixtures/page-session")
}

#[test]
fn report_replays_a_recorded_session_to_the_criterion_time_the_page_showed() {
    let dir = page_session();
    let shown: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("shown.json")).unwrap()).unwrap();
    let criterion_ms = shown["criterion_ms"]
        .as_u64()
        .expect("the fixture's page showed the criterion reached");
    let out = temp_dir("report").join("report");
    let o = teachbots(&[
        "report",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    println!("{said}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["criterion_ms"].as_u64(), Some(criterion_ms), "{s}");
    let met = shown["met"].as_array().unwrap();
    let met_count = met.iter().filter(|m| m.as_bool() == Some(true)).count() as u64;
    assert_eq!(s["states_met"].as_u64(), Some(met_count));
    assert_eq!(
        s["taught_s"].as_f64(),
        Some(shown["taught_ms"].as_u64().unwrap() as f64 / 1000.0)
    );
    assert!(s["test"]["goal_pct"].is_number(), "{s}");
    assert!(said.contains(&format!("criterion {:.3} s", criterion_ms as f64 / 1000.0)));
    for f in [
        "report.md",
        "figures/track.png",
        "figures/learning.png",
        "tables/taught.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The report reads the session and writes only under --out.
    assert!(!dir.join("report").exists());
    // A folder with no session is a clear error.
    let o = teachbots(&["report", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no teaching session here"));
}
