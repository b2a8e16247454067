use crate::{teachbots, temp_dir};

#[test]
fn exports_the_expert_table_in_every_format() {
    let dir = temp_dir("export");
    let json = dir.join("expert.json");
    let o = teachbots(&[
        "export",
        "--format",
        "json",
        "builtin:expert",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (fmt, needle) in [
        ("c", "teachbots_follow_q[9][4]"),
        ("rust", "FOLLOW_ROWS"),
        ("json", "\"checksum\""),
    ] {
        let o = teachbots(&["export", "--format", fmt, json.to_str().unwrap()]);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains(needle), "{fmt}");
    }
}

#[test]
fn a_corrupted_file_is_refused_with_exit_1() {
    let dir = temp_dir("corrupt");
    let json = dir.join("q.json");
    let o = teachbots(&[
        "export",
        "--format",
        "json",
        "builtin:expert",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&json)
        .unwrap()
        .replacen("200", "201", 1);
    std::fs::write(&json, text).unwrap();
    let o = teachbots(&["export", "--format", "c", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("q.json: field `checksum`"), "{err}");
    assert!(o.stdout.is_empty(), "nothing is written for a bad file");
}

#[test]
fn usage_errors_exit_2_and_help_lists_commands() {
    let o = teachbots(&["export", "--format", "pdf", "x.json"]);
    assert_eq!(o.status.code(), Some(2));
    let o = teachbots(&["--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("export") && help.contains("bench"), "{help}");
}
