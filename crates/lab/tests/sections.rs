//! The lab's sections of a scenario file, `[teacher]` and `[training]`: defaults, and bad
//! values refused with file, line and field.

use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::HumanParams;
use teachbots_lab::trainer::TrainingTarget;
use teachbots_sim::{Scenario, ScenarioError};

const FILE: &str = "my-arena.toml";

fn base() -> String {
    Scenario::builtin_text("multi-target").unwrap().to_owned()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn sections(text: &str) -> Result<LabSections, ScenarioError> {
    LabSections::of(&Scenario::from_toml(text, FILE, None).unwrap())
}

fn refuse(text: &str) -> (ScenarioError, String) {
    let e = sections(text).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    (e, msg)
}

/// The teacher and the training target live in the scenario too (`[teacher]`, `[training]`,
/// read by the lab):
/// read with their defaults when absent, and a bad value is refused with its line and field.
#[test]
fn teacher_and_training_sections_are_checked() {
    let ft = Scenario::builtin_text("follow-training").unwrap();
    let s = LabSections::of(&Scenario::builtin("follow-training").unwrap()).unwrap();
    assert_eq!(s.teacher.reaction_ms, 400);
    assert_eq!(s.training.relocate_ms, [1500, 3000]);
    // Absent sections give the defaults.
    let mt = LabSections::of(&Scenario::builtin("multi-target").unwrap()).unwrap();
    assert_eq!(mt.teacher, HumanParams::default());
    assert_eq!(mt.training, TrainingTarget::DEFAULT);
    // A partial section keeps the other defaults.
    let text = base().replacen("[[robot]]", "[teacher]\nreaction_ms = 250\n\n[[robot]]", 1);
    let t = sections(&text).unwrap().teacher;
    assert_eq!((t.reaction_ms, t.error_rate), (250, 0.10));
    let text = ft.replace("error_rate = 0.10 ", "error_rate = 1.5 ");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "error_rate = 1.5");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
    assert!(msg.contains("teacher.error_rate"), "{msg}");
    let text = ft.replace("relocate_bands = [1, 1, 2]", "relocate_bands = [0, 0, 0]");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "relocate_bands = [0, 0, 0]");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
    assert!(msg.contains("training.relocate_bands"), "{msg}");
    let text = ft.replace("turn_pct = 40 ", "turn_pct = 120 ");
    let (_, msg) = refuse(&text);
    assert!(msg.contains("training.turn_pct"), "{msg}");
}

/// Bad spans in `[training]` are refused, named by field and line.
#[test]
fn training_spans_are_checked() {
    let ft = Scenario::builtin_text("follow-training").unwrap();
    for (from, to, field) in [
        (
            "drive_ms = [1000, 3000]",
            "drive_ms = [3000, 1000]",
            "training.drive_ms",
        ),
        (
            "stop_ms = [500, 2000]",
            "stop_ms = [500, 700000]",
            "training.stop_ms",
        ),
        (
            "relocate_ms = [1500, 3000]",
            "relocate_ms = [5000, 0]",
            "training.relocate_ms",
        ),
        (
            "relocate_ms = [1500, 3000]",
            "relocate_ms = [0, 32]",
            "training.relocate_ms",
        ),
        (
            "relocate_cm = [8, 55]",
            "relocate_cm = [55, 8]",
            "training.relocate_cm",
        ),
    ] {
        let text = ft.replace(from, to);
        assert_ne!(text, ft, "{from}");
        let (_, msg) = refuse(&text);
        let want = line_of(&text, to);
        assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
        assert!(msg.contains(field), "{msg}");
    }
    let never = ft.replace("relocate_ms = [1500, 3000]", "relocate_ms = [0, 0]");
    assert_eq!(sections(&never).unwrap().training.relocate_ms, [0, 0]);
}

/// A field of the wrong type or an unknown field is a syntax error with its line.
#[test]
fn a_wrong_field_in_a_lab_section_names_its_line() {
    let ft = Scenario::builtin_text("follow-training").unwrap();
    let text = ft.replace("lapse_ms = 2000 ", "lapse_ms = \"long\" ");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "lapse_ms = \"long\"");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
    let text = ft.replace("lapse_ms = 2000 ", "lapse_msec = 2000 ");
    let (_, msg) = refuse(&text);
    assert!(msg.contains("lapse_msec"), "{msg}");
}
