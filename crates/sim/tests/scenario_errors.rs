use teachbots_sim::{Scenario, ScenarioError};

const FILE: &str = "my-arena.toml";

fn base() -> String {
    Scenario::builtin_text("multi-target").unwrap().to_owned()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn refuse(text: &str) -> (ScenarioError, String) {
    let e = Scenario::from_toml(text, FILE, None).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    (e, msg)
}

#[test]
fn every_builtin_parses() {
    for (name, _) in teachbots_sim::scenario::BUILTINS {
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(s.name, name);
    }
}

#[test]
fn syntax_error_names_file_and_line() {
    let text = base().replace("seed = 1", "seed = = 1");
    let (e, msg) = refuse(&text);
    let want = line_of(&text, "seed = = 1");
    assert!(
        matches!(e, ScenarioError::Syntax { line, .. } if line == want),
        "{msg}"
    );
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
}

#[test]
fn unknown_field_is_refused_with_line_and_field() {
    let text = base().replace("damping = 0.15", "damping = 0.15\ncolour = \"red\"");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "colour = ");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
    assert!(
        msg.contains("dynamics.colour") && msg.contains("unknown field"),
        "{msg}"
    );
}

#[test]
fn wrong_type_names_the_field() {
    let text = base().replace("damping = 0.15", "damping = \"high\"");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "damping = \"high\"");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
    assert!(msg.contains("dynamics.damping"), "{msg}");
}

#[test]
fn missing_field_is_refused() {
    let text = base().replace("wheel_base = 5.3", "");
    let (_, msg) = refuse(&text);
    assert!(msg.contains("wheel_base"), "{msg}");
}

#[test]
fn out_of_range_value_names_line_and_field() {
    let text = base().replace("damping = 0.15", "damping = 5.0");
    let (e, msg) = refuse(&text);
    let want = line_of(&text, "damping = 5.0");
    assert!(
        matches!(&e, ScenarioError::Invalid { line, field, .. } if *line == want && field == "dynamics.damping"),
        "{msg}"
    );
}

/// A huge value is shown short (`1e300`), not as its 301 digits.
#[test]
fn a_huge_value_is_not_echoed_digit_by_digit() {
    let text = base().replace("damping = 0.15", "damping = 1e300");
    let (_, msg) = refuse(&text);
    assert!(
        msg.contains("dynamics.damping") && msg.contains("1e300"),
        "{msg}"
    );
    assert!(!msg.contains(&"0".repeat(40)), "{msg}");
}

#[test]
fn robot_and_nested_fields_are_located() {
    // The fourth robot (index 3) reuses ID 2.
    let mut text = base();
    let at = text.match_indices("id = 3").next().unwrap().0;
    text.replace_range(at..at + 6, "id = 2");
    let (_, msg) = refuse(&text);
    let want = text[..at].matches('\n').count() + 1;
    assert!(
        msg.contains("robot[3].id") && msg.contains("used twice"),
        "{msg}"
    );
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");

    let text = base().replace(
        "too_close = { enter = 15, leave = 18 }",
        "too_close = { enter = 15, leave = 10 }",
    );
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "too_close = {");
    assert!(msg.contains("brain.sense.too_close.leave"), "{msg}");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");

    let text = base().replace("radius = 10.0", "radius = -1.0");
    let (_, msg) = refuse(&text);
    let want = line_of(&text, "radius = -1.0");
    assert!(msg.contains("world.cylinder[1].radius"), "{msg}");
    assert!(msg.starts_with(&format!("{FILE}:{want}:")), "{msg}");
}

#[test]
fn too_few_substeps_are_refused() {
    // 60 cm/s with 8 ms sub-steps: up to 0.96 cm per sub-step (with overshoot), > r/4.
    let text = base().replace("max_speed = 13.0", "max_speed = 60.0");
    let (_, msg) = refuse(&text);
    assert!(
        msg.contains("physics.substeps") && msg.contains("too few"),
        "{msg}"
    );
}

#[test]
fn a_missing_table_file_names_the_robot_field() {
    let text = base().replacen(
        "follow = \"builtin:expert\"",
        "follow = \"no/such/table.json\"",
        1,
    );
    let (e, msg) = refuse(&text);
    assert!(matches!(e, ScenarioError::Tables { .. }), "{msg}");
    assert!(
        msg.contains("robot[0].follow") && msg.contains("no/such/table.json"),
        "{msg}"
    );
    let text = base().replacen("avoid = \"builtin:hand\"", "avoid = \"builtin:clever\"", 1);
    let (_, msg) = refuse(&text);
    assert!(
        msg.contains("robot[0].avoid") && msg.contains("builtin:clever"),
        "{msg}"
    );
}

#[test]
fn a_table_file_is_loaded_relative_to_the_scenario() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenario-tables");
    std::fs::create_dir_all(&dir).unwrap();
    let t = teachbots_tables::Tables::both(
        teachbots_sim::tables::hand_avoid_table(),
        teachbots_sim::tables::expert_follow_table(),
        "test",
    );
    teachbots_tables::save(&dir.join("t.json"), &t).unwrap();
    let text = base().replacen("follow = \"builtin:expert\"", "follow = \"t.json\"", 1);
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let s = Scenario::load(&dir.join("s.toml")).unwrap();
    assert_eq!(
        s.robots[0].follow,
        teachbots_sim::tables::expert_follow_table()
    );
}

/// `[teacher]` and `[training]` belong to teachbots-lab: the simulator accepts them as tables
/// (their fields are the lab's to check), keeps the text for the lab, and refuses any other
/// unknown section.
#[test]
fn the_lab_sections_are_passed_through() {
    let ft = Scenario::builtin_text("follow-training").unwrap();
    let s = Scenario::from_toml(ft, FILE, None).unwrap();
    assert_eq!(&*s.text, ft);
    let odd = ft.replace("error_rate = 0.10 ", "error_rate = 1.5 ");
    assert!(
        Scenario::from_toml(&odd, FILE, None).is_ok(),
        "the lab checks it"
    );
    let (_, msg) = refuse(&base().replacen(
        "[[robot]]",
        "teacher = 3

[[robot]]",
        1,
    ));
    assert!(msg.contains("teacher"), "{msg}");
    let (_, msg) = refuse(&base().replacen(
        "[[robot]]",
        "[teachr]
reaction_ms = 1

[[robot]]",
        1,
    ));
    assert!(msg.contains("teachr"), "{msg}");
}
