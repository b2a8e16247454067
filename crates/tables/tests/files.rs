use std::path::Path;

use proptest::prelude::*;
use teachbots_brain::{AvoidTable, FollowTable};
use teachbots_tables::{TableError, Tables, expert_follow_table, load, save, to_c_header, to_rust};

fn sample() -> Tables {
    let mut avoid = AvoidTable::zeroed();
    for s in 0..16 {
        for a in 0..3 {
            avoid.set(s, a, (s * 13 + a * 7) as u8).unwrap();
        }
    }
    Tables::both(avoid, expert_follow_table(), "test tables")
}

fn err(text: &str) -> String {
    Tables::from_json(text, Path::new("t.json"))
        .unwrap_err()
        .to_string()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    /// Any pair of tables survives JSON text exactly.
    #[test]
    fn json_round_trip(a in any::<[[u8; 3]; 16]>(), f in any::<[[u8; 4]; 9]>(), note in "[ -~]{0,40}") {
        let t = Tables::both(AvoidTable::from_rows(a), FollowTable::from_rows(f), note);
        let back = Tables::from_json(&t.to_json(), Path::new("x.json")).unwrap();
        prop_assert_eq!(back, t);
    }

    /// Changing any single value in the file is caught by the checksum.
    #[test]
    fn any_edited_value_is_caught(state in 0_usize..9, action in 0_usize..4, delta in 1_u8..=200) {
        let t = sample();
        let mut edited = t.clone();
        let mut f = edited.follow.unwrap();
        let v = f.get(state, action).unwrap();
        f.set(state, action, ((u16::from(v) + u16::from(delta)) % 241) as u8).unwrap();
        prop_assume!(f != t.follow.unwrap());
        edited.follow = Some(f);
        // The edited values with the *old* checksum, as a hand edit would leave them.
        let text = edited.to_json().replace(&edited.checksum_text(), &t.checksum_text());
        let e = Tables::from_json(&text, Path::new("x.json")).unwrap_err().to_string();
        prop_assert!(e.contains("field `checksum`"), "{}", e);
    }
}

#[test]
fn refusals_name_the_field() {
    let good = sample().to_json();
    let e = err(&good.replace("\"version\": 1", "\"version\": 7"));
    assert!(e.contains("t.json: field `version`: is 7"), "{e}");
    let e = err(&good.replace("teachbots-qtables", "something-else"));
    assert!(e.contains("field `format`"), "{e}");
    // A value above Q_MAX: the exact cell is named.
    let t = sample();
    let row0 = t.to_json();
    let bad = row0.replacen("[200,   0,   0,   0]", "[250,   0,   0,   0]", 1);
    assert_ne!(bad, row0);
    let e = err(&bad);
    assert!(
        e.contains("field `follow.rows[0][0]`: is 250, above the largest Q-value 240"),
        "{e}"
    );
    // A row too short.
    let e = err(&row0.replacen("[200,   0,   0,   0]", "[200,   0,   0]", 1));
    assert!(
        e.contains("follow.rows[0]`: has 3 values, expected 4"),
        "{e}"
    );
    // An unknown field.
    let e = err(&row0.replacen("\"version\": 1,", "\"version\": 1,\n  \"colour\": 3,", 1));
    assert!(e.contains("t.json:4:") && e.contains("colour"), "{e}");
}

#[test]
fn truncated_file_gives_line_and_column() {
    let good = sample().to_json();
    let cut = &good[..good.len() / 2];
    let e = Tables::from_json(cut, Path::new("cut.json")).unwrap_err();
    match e {
        TableError::Syntax { line, column, .. } => assert!(line > 5 && column > 0),
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn save_is_atomic_and_loads_back() {
    let dir = std::env::temp_dir().join(format!("teachbots-tables-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("q.json");
    save(&path, &sample()).unwrap();
    assert_eq!(load(&path).unwrap(), sample());
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // Saving into a folder that does not exist fails cleanly and names the path.
    let e = save(&dir.join("nope/q.json"), &sample())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope/q.json"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exports_carry_every_value_and_the_checksum() {
    let t = sample();
    let c = to_c_header(&t);
    assert!(c.contains(&format!("0x{:08x}u", t.checksum())));
    assert!(c.contains("static const uint8_t teachbots_follow_q[9][4] TEACHBOTS_FLASH"));
    assert!(c.contains("{  0,   0, 200,   0}, /* state  4 */"));
    let r = to_rust(&t);
    assert!(r.contains("pub const FOLLOW_ROWS: [[u8; 4]; 9]"));
    assert!(r.contains("[  0,   0, 200,   0], // state 4"));
    assert!(r.contains("pub const AVOID_ROWS: [[u8; 3]; 16]"));
}

/// The C header compiles with a C compiler and holds the same bytes.
#[test]
fn c_header_compiles() {
    let Ok(cc) = which_cc() else {
        panic!("no C compiler (cc) on this machine: the C export cannot be checked");
    };
    let dir = std::env::temp_dir().join(format!("teachbots-cc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("q.h"), to_c_header(&sample())).unwrap();
    std::fs::write(
        dir.join("main.c"),
        "#include <stdio.h>\n#include \"q.h\"\nint main(void){unsigned s=0;for(int i=0;i<9;i++)for(int j=0;j<4;j++)s+=teachbots_follow_q[i][j];\
         for(int i=0;i<16;i++)for(int j=0;j<3;j++)s+=teachbots_avoid_q[i][j];printf(\"%u\\n\",s);return 0;}\n",
    )
    .unwrap();
    let st = std::process::Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Werror", "-o"])
        .arg(dir.join("a.out"))
        .arg(dir.join("main.c"))
        .status()
        .unwrap();
    assert!(st.success());
    let out = std::process::Command::new(dir.join("a.out"))
        .output()
        .unwrap();
    let t = sample();
    let want: u32 = t
        .follow
        .unwrap()
        .rows()
        .iter()
        .flatten()
        .map(|&v| u32::from(v))
        .sum::<u32>()
        + t.avoid
            .unwrap()
            .rows()
            .iter()
            .flatten()
            .map(|&v| u32::from(v))
            .sum::<u32>();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        want.to_string()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn which_cc() -> Result<String, ()> {
    for cc in ["cc", "gcc", "clang"] {
        if std::process::Command::new(cc)
            .arg("--version")
            .output()
            .is_ok()
        {
            return Ok(cc.to_string());
        }
    }
    Err(())
}
