//! A session recorded by the teaching page (the fixture `crates/web/tests/fixtures/page-session`,
//! which the web crate's tests keep equal to what the page records) replayed by the lab alone:
//! its teaching session ([`Lesson`] over [`SimPupil::taught_by_a_person`]) fed the logged
//! buttons and modes lands on every logged step and gets the criterion time, the states met and
//! the time taught that the page showed.

use std::path::{Path, PathBuf};

use serde_json::Value;
use teachbots_brain::{FollowAction, Lights};
use teachbots_lab::lesson::{Lesson, Pupil, SimPupil};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::Teacher;
use teachbots_sim::Scenario;

/// The button the page held in a logged step.
struct Logged(Option<FollowAction>);

impl Teacher for Logged {
    fn advise(&mut self, _now_ms: u32, _lights: Lights) -> Option<FollowAction> {
        self.0
    }
    fn name(&self) -> &'static str {
        "person"
    }
}

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../web/tests/fixtures/page-session")
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn a_recorded_page_session_replays_to_the_criterion_time_the_page_showed() {
    let dir = fixture();
    let header = json(&dir.join("session.json"));
    assert_eq!(header["format"], "teachbots-teach-session");
    // Version 2: recorded under the one seed scheme (the page's starting table and training
    // target come from the scenario's seed as in the lab).
    assert_eq!(header["version"], 2);
    let text = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    let scenario = Scenario::from_toml(&text, "scenario.toml", None).unwrap();
    let training = LabSections::of(&scenario).unwrap().training.for_a_person();
    let start = || Lesson::new(SimPupil::taught_by_a_person(&scenario, training).unwrap());
    let mut lesson = start();
    let log = std::fs::read_to_string(dir.join("log.jsonl")).unwrap();
    let mut steps = 0;
    for (n, line) in log.lines().enumerate() {
        let l: Value = serde_json::from_str(line).unwrap();
        if l.get("ev").is_some() {
            lesson = start();
            continue;
        }
        let learn = l["learn"].as_bool().unwrap();
        if learn != lesson.pupil().learning() {
            lesson.pupil_mut().set_learning(learn).unwrap();
        }
        let button = l["adv"]
            .as_u64()
            .map(|a| FollowAction::from_index(a as usize).unwrap());
        let seen = lesson.step(&mut Logged(button)).unwrap();
        let report = seen.output.unwrap().report;
        let following = report.behaviour == teachbots_brain::Behaviour::Follow;
        let what = |v: Option<u8>| v.map_or(Value::Null, Value::from);
        assert_eq!(
            (
                Value::from(seen.t_ms),
                what(following.then_some(report.state)),
                what(following.then_some(report.action)),
                report.reward.map_or(Value::Null, Value::from),
            ),
            (
                l["t"].clone(),
                l["s"].clone(),
                l["a"].clone(),
                l["r"].clone()
            ),
            "log line {}: the lab's session went elsewhere than the page's",
            n + 1
        );
        steps += 1;
    }
    let shown = json(&dir.join("shown.json"));
    let t = lesson.tally();
    println!(
        "{steps} steps replayed: criterion {:?} ms (the page showed {}), states met {}, taught {} ms",
        t.criterion_ms,
        shown["criterion_ms"],
        t.met_count(),
        t.taught_ms
    );
    assert!(steps > 1000, "a real session ({steps} steps)");
    let criterion = shown["criterion_ms"].as_u64();
    assert!(criterion.is_some(), "the page showed the criterion reached");
    assert_eq!(t.criterion_ms, criterion);
    assert_eq!(Value::from(t.met.to_vec()), shown["met"]);
    assert_eq!(Some(t.taught_ms), shown["taught_ms"].as_u64());
    assert_eq!(Some(t.reward_sum), shown["cum_reward"].as_i64());
    assert_eq!(Some(lesson.pupil().now_ms()), shown["t"].as_u64());
}
