//! The recorded page session in `tests/fixtures/page-session/` is what the page's engine
//! records: the lab replays it (`crates/lab/tests/page_session.rs`) to the criterion time the
//! page showed, so the fixture must stay the page's own recording, byte for byte.
//!
//! It is recorded here as the page records a session (the engine's `PageLesson`, one log line
//! per control step), with a teacher who presses the expert's button for the lights the page
//! shows (the scripted teacher), a few seconds of test mode at 10 s, until the page's frame
//! shows the criterion reached and 100 steps more; `shown.json` is what the page's last frame
//! showed. To renew it on purpose (a change of the simulator, the brain or the seed scheme):
//! `TEACHBOTS_RENEW_FIXTURES=1 cargo test -p teachbots-web --test tests fixture`.

use std::path::{Path, PathBuf};

use serde_json::json;
use teachbots_lab::teacher::{Scripted, Teacher};
use teachbots_sim::Scenario;
use teachbots_web::lesson::PageLesson;
use teachbots_web::session::{self, Line, Paths};

use crate::common::temp_dir;

/// The fixture's folder.
pub fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/page-session")
}

/// Record the session into `dir` (a fresh folder).
fn record(dir: &Path) {
    let paths = Paths::new(dir);
    let text = Scenario::builtin_text("follow-training").unwrap();
    let scenario = Scenario::builtin("follow-training").unwrap();
    session::create(&paths, &scenario.name, None, text, None).unwrap();
    let mut page = PageLesson::new(scenario).unwrap();
    let mut log = String::new();
    let mut after = None;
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
        if after.is_none() && !page.frame()["criterion_ms"].is_null() {
            after = Some(step + 100);
        }
        if after == Some(step) {
            break;
        }
    }
    assert!(
        after.is_some(),
        "the scripted teacher reaches the criterion in 20 minutes"
    );
    std::fs::write(paths.log(), &log).unwrap();
    let f = page.frame();
    let shown = json!({
        "t": f["t"],
        "criterion_ms": f["criterion_ms"],
        "met": f["met"],
        "taught_ms": f["taught_ms"],
        "like_expert": f["like_expert"],
        "cum_reward": f["cum_reward"],
        "table": f["table"],
    });
    let text = serde_json::to_string_pretty(&shown).unwrap() + "\n";
    std::fs::write(dir.join("shown.json"), text).unwrap();
}

const FILES: [&str; 4] = ["session.json", "scenario.toml", "log.jsonl", "shown.json"];

#[test]
fn the_page_session_fixture_is_what_the_page_records() {
    let dir = temp_dir("fixture").join("page-session");
    record(&dir);
    let fixture = fixture_dir();
    if std::env::var_os("TEACHBOTS_RENEW_FIXTURES").is_some() {
        std::fs::create_dir_all(&fixture).unwrap();
        for f in FILES {
            std::fs::copy(dir.join(f), fixture.join(f)).unwrap();
        }
        println!("renewed {}", fixture.display());
    }
    for f in FILES {
        let want = std::fs::read(fixture.join(f)).unwrap_or_default();
        let got = std::fs::read(dir.join(f)).unwrap();
        assert!(
            want == got,
            "{f}: the page records another session than {} holds (renew it on purpose: see this file's docs)",
            fixture.display()
        );
    }
    // And the page's own replay (`teachbots report`'s) lands on every logged step.
    let replayed = teachbots_web::replay_session(&fixture).unwrap();
    let shown: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture.join("shown.json")).unwrap()).unwrap();
    assert_eq!(
        replayed.tally().criterion_ms,
        shown["criterion_ms"].as_u64()
    );
}
