//! `teachbots report SESSION_DIR` on a session recorded by the teaching page's engine: the
//! report replays it and shows the criterion time the page showed.

use teachbots_lab::teacher::{Scripted, Teacher};
use teachbots_sim::Scenario;
use teachbots_web::lesson::PageLesson;
use teachbots_web::session::{self, Line, Paths};

use crate::{teachbots, temp_dir};

/// Record a session as the page does (the engine's `PageLesson`, every step a log line), with
/// a teacher who presses the expert's button for the lights the page shows, until the page's
/// frame shows the criterion reached (and a few seconds more); then `teachbots report` must
/// give that very criterion time, the same states met and the same time taught.
#[test]
fn report_replays_a_recorded_session_to_the_criterion_time_the_page_showed() {
    let dir = temp_dir("report").join("lesson");
    let paths = Paths::new(&dir);
    let text = Scenario::builtin_text("follow-training").unwrap();
    let scenario = Scenario::builtin("follow-training").unwrap();
    session::create(&paths, &scenario.name, None, text, None).unwrap();
    let mut page = PageLesson::new(scenario).unwrap();
    let mut log = String::new();
    let mut shown = serde_json::Value::Null;
    let mut after = 0;
    // Up to 20 simulated minutes; a few seconds of test mode at 10 s to make the log varied.
    for step in 0..37_500 {
        if step == 312 || step == 400 {
            page.set_learn(step == 400).unwrap();
        }
        let w = page.world();
        let lights = w.robots()[page.chaser()]
            .output()
            .map(|o| o.lights)
            .unwrap_or_default();
        let button = Scripted.advise(w.time_ms() as u32, lights);
        let line = page.step(button).unwrap();
        log.push_str(&serde_json::to_string(&Line::Step(line)).unwrap());
        log.push('\n');
        let frame = page.frame();
        if !frame["criterion_ms"].is_null() {
            shown = frame;
            after += 1;
            if after > 100 {
                break;
            }
        }
    }
    std::fs::write(paths.log(), &log).unwrap();
    let criterion_ms = shown["criterion_ms"]
        .as_u64()
        .expect("the scripted teacher reaches the criterion within 20 minutes");
    let out = dir.join("report");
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
    // A folder with no session is a clear error.
    let o = teachbots(&["report", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no teaching session here"));
}
