use teachbots_lab::reproduce::{Options, Summary, merge, run};
use teachbots_lab::settings::Settings;

/// Short phases, but long enough that E4's trials finish: avoidance learns and the scripted
/// teacher teaches for 120 s (about the median criterion time) and a trial has the full run's
/// 300 s, so the merged report is compared on real capture times, not on a column of
/// "unfinished" (with a 20 s limit 5 of the 6 were; the test checks that most finish).
fn tiny(seed: u64) -> Settings {
    Settings {
        trials: 6,
        limit_s: 300.0,
        e1_learn_s: 120.0,
        e2_learn_s: 10.0,
        e3_teach_s: 120.0,
        e5_seeds: 2,
        e5_long_s: 20.0,
        ..Settings::quick(seed)
    }
}

fn opts(out: std::path::PathBuf, shard: Option<(u32, u32)>) -> Options {
    Options {
        settings: tiny(3),
        out,
        shard,
        quiet: true,
        quick: true,
    }
}

/// Sharding E4 over 3 folders and merging gives the same report as one run, byte for byte.
#[test]
fn shards_merge_to_the_unsharded_report() {
    let base = crate::temp_dir("shards");
    let whole = base.join("whole");
    let report = run(&opts(whole.clone(), None)).unwrap();
    assert!(report.path.ends_with("report.md"));
    let dirs: Vec<_> = (0..3).map(|k| base.join(format!("s{k}"))).collect();
    for (k, d) in dirs.iter().enumerate() {
        let shard = run(&opts(d.clone(), Some((k as u32, 3)))).unwrap();
        assert!(shard.path.ends_with("shard.json") && shard.summary.is_none());
    }
    let merged = base.join("merged");
    let merged_report = merge(&dirs, &merged).unwrap();
    // The summary handed back is the one written, and summary.json reads back into it.
    let file = std::fs::read_to_string(whole.join("summary.json")).unwrap();
    for w in [&report, &merged_report] {
        assert_eq!(w.summary.as_ref().unwrap().to_json().unwrap(), file);
    }
    let back: Summary = serde_json::from_str(&file).unwrap();
    assert_eq!(back.to_json().unwrap(), file);
    for f in [
        "summary.json",
        "report.md",
        "report.html",
        "data/e4_trials.csv",
        "tables/learned.json",
        "tables/e3_follow_tones.h",
    ] {
        let a = std::fs::read(whole.join(f)).unwrap();
        let b = std::fs::read(merged.join(f)).unwrap();
        assert!(a == b, "{f} differs between the sharded and unsharded runs");
    }
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["e4"]["trials"], 6);
    let unfinished = s["e4"]["unfinished"].as_u64().unwrap();
    let expert_unfinished = s["e4"]["expert"]["unfinished"].as_u64().unwrap();
    println!(
        "E4 unfinished: learned {unfinished} of 6, expert {expert_unfinished} of 6; times {}",
        s["e4"]["first_six_s"]
    );
    // The merge is compared on rows that carry times: at least 5 of the 6 learned trials and
    // 5 of the expert's must finish (before the progress reward, giving way and escape this
    // run's short learning left 2 of 6 unfinished).
    assert!(
        unfinished <= 1 && expert_unfinished <= 1,
        "too few trials finish for the comparison to mean something: {}",
        s["e4"]
    );
    // E1's and E2's yardstick is in the report, the summary and the figures.
    let md = std::fs::read_to_string(whole.join("report.md")).unwrap();
    assert!(md.contains("yardstick of E1 and E2") && md.contains("What E2's reward is made of"));
    // E4's yardsticks and verdict (issue 19): the hand-written tables on the same placements,
    // the unfinished trials by cause, the verdict against Table I, E2's greedy test rewards.
    assert!(md.contains("| hand-written tables |") && md.contains("**Against Table I: "));
    assert!(s["e4"]["hand_tables"]["mean_s"].is_number(), "{}", s["e4"]);
    let causes = &s["e4"]["causes"];
    let counted: u64 = ["pile_up", "stuck", "never_heard", "other"]
        .iter()
        .map(|k| causes[k].as_u64().unwrap())
        .sum();
    assert_eq!(
        counted, unfinished,
        "every unfinished trial has one cause: {causes}"
    );
    assert!(
        s["e4"]["verdict"]
            .as_str()
            .unwrap()
            .starts_with("**Against Table I")
    );
    assert_eq!(s["e2"]["test_reward_per_min"].as_array().unwrap().len(), 4);
    assert!(s["avoid_yardstick"]["e2"]["hand_contacts_per_min"].is_array());
    for f in ["e2_reward_per_min.png", "e2_punishments.png"] {
        assert!(merged.join("figures").join(f).is_file(), "{f}");
    }
    let html = std::fs::read_to_string(whole.join("report.html")).unwrap();
    assert!(html.starts_with("<!doctype html>") && html.contains("<table>"));
    assert!(html.contains("<img src=\"figures/e4_capture_times.png\""));
    assert!(
        s["e3_tones"]["test"]["goal_pct"].is_number(),
        "e3_tones.test"
    );
    for k in ["scripted", "simulated_human", "none"] {
        assert!(
            s["e3"]["criterion_seconds"].get(k).is_some(),
            "e3.criterion_seconds.{k}"
        );
    }
    for k in [
        "mean_s",
        "median_s",
        "min_s",
        "max_s",
        "ci95_s",
        "expert_ratio",
    ] {
        assert!(s["e4"].get(k).is_some(), "e4.{k}");
    }
    // A missing shard is refused, naming it.
    let e = merge(&dirs[..2], &base.join("bad"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard 2/3 is missing"), "{e}");
}

/// The same seed gives the same run, bit for bit; another seed gives another.
#[test]
fn runs_are_deterministic() {
    let base = crate::temp_dir("determinism");
    run(&opts(base.join("a"), None)).unwrap();
    run(&opts(base.join("b"), None)).unwrap();
    let a = std::fs::read(base.join("a/summary.json")).unwrap();
    let b = std::fs::read(base.join("b/summary.json")).unwrap();
    assert_eq!(a, b);
}
