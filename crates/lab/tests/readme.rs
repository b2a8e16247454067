//! The README's headline table quotes `teachbots reproduce --seed 1`; `scripts/docs` writes
//! that run's `summary.json` to `docs/summary.json`. This test reads both (it runs nothing)
//! and fails when a number in the table is not the summary's, so a README left behind by a
//! change that moved the numbers fails here. Renew both with `scripts/docs`, then write the
//! new numbers into the README's table.
//!
//! Numbers of other commands in the same rows (`bench learning`, `bench lab` over 20 seeds)
//! are not in the summary and are not checked.

use std::path::Path;

use teachbots_lab::reproduce::Summary;
use teachbots_lab::reproduce::summary::MeanCi;

fn repo_file(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The README's headline table row whose first cell starts with `first_cell`.
fn row<'a>(readme: &'a str, first_cell: &str) -> &'a str {
    let start = format!("| {first_cell}");
    let rows: Vec<&str> = readme.lines().filter(|l| l.starts_with(&start)).collect();
    assert_eq!(
        rows.len(),
        1,
        "README.md: expected one table row starting with {start:?}"
    );
    rows[0]
}

/// 2592.07 as "2,592" (the README's thousands).
fn thousands(x: f64) -> String {
    let s = format!("{x:.0}");
    let (sign, digits) = s.split_at(usize::from(s.starts_with('-')));
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    format!("{sign}{out}")
}

fn join(v: &[f64], f: impl Fn(f64) -> String) -> String {
    v.iter().map(|&x| f(x)).collect::<Vec<_>>().join(", ")
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The E5 arm `fix` whose measure starts with `measure`.
fn e5<'a>(s: &'a Summary, fix: &str, measure: &str) -> (&'a MeanCi, &'a MeanCi) {
    let a =
        s.e5.iter()
            .find(|a| a.fix == fix && a.measure.starts_with(measure))
            .unwrap_or_else(|| panic!("docs/summary.json: no E5 arm {fix} / {measure}"));
    (a.with_fix.as_ref().unwrap(), a.without.as_ref().unwrap())
}

/// Every number of the table that the summary holds, as the README writes it, per row.
fn expected(s: &Summary) -> Vec<(&'static str, Vec<String>)> {
    let y = s.avoid_yardstick.as_ref().expect("avoid_yardstick");
    let e4 = s.e4.as_ref().expect("e4");
    let hand = e4.hand_tables.as_ref().expect("e4.hand_tables");
    let crit = &s.e3.criterion_seconds;
    let scripted = s.e3.test.scripted.as_ref().expect("e3.test.scripted");
    let tones = s.e3_tones.as_ref().expect("e3_tones");
    let tones_test = tones.test.as_ref().expect("e3_tones.test");
    let e5_scripted = e5(s, "teacher-scripted", "seconds to the criterion");
    let e5_human = e5(s, "teacher-simulated-human", "seconds to the criterion");
    let flips = e5(s, "schmitt-trigger", "follow-state changes per minute");
    let punished = e5(s, "schmitt-trigger", "punishments of the expert's action");
    let weight = e5(s, "state-weight-reward", "double-error states");
    let met = e5(s, "training-environment", "follow states met");
    let all_met = e5(s, "training-environment", "seconds to meet all 9");
    let ties = e5(s, "excess-training-rule", "tied states");
    let f0 = |x: f64| format!("{x:.0}");
    let f1 = |x: f64| format!("{x:.1}");
    let f2 = |x: f64| format!("{x:.2}");
    let ci0 = |m: &MeanCi| format!("CI [{:.0}, {:.0}]", m.ci95[0], m.ci95[1]);
    vec![
        (
            "E1 avoidance",
            vec![
                format!("{:.2} collisions/min", s.e1.collisions_per_min),
                format!("({:.1} while learning)", s.e1.learning_collisions_per_min),
                format!("in the same test {:.2}", y.e1.hand_test_contacts_per_min[0]),
                format!(
                    "over {} trials {:.2} learned against {:.2} hand-written",
                    y.e1.trials, y.e1.learned_contacts_per_min[0], y.e1.hand_contacts_per_min[0]
                ),
            ],
        ),
        (
            "E2 avoidance",
            vec![
                format!("| {} collisions/min", join(&s.e2.collisions_per_min, f0)),
                format!(
                    "in the same test {};",
                    join(&y.e2.hand_test_contacts_per_min, f0)
                ),
                format!(
                    "over {} trials {:.2} against {:.2} per robot",
                    y.e2.trials,
                    mean(&y.e2.learned_contacts_per_min),
                    mean(&y.e2.hand_contacts_per_min)
                ),
            ],
        ),
        (
            "E2 reward",
            vec![
                format!(
                    "{} after 16 min",
                    s.e2.final_reward
                        .iter()
                        .map(|r| format!("{r:+}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "({} rewards, {} of them positive)",
                    thousands(f64::from(y.e2.punishments.rewarded)),
                    thousands(f64::from(y.e2.punishments.positive))
                ),
                format!(
                    "the greedy tests earn {} per minute",
                    join(&s.e2.test_reward_per_min, |x| format!("{x:+.0}"))
                ),
                {
                    let h = &y.e2.hand_test_reward_per_min;
                    let lo = h.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = h.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    format!(
                        "the hand-written table {lo:+.1} to {hi:+.1} over {} trials",
                        y.e2.trials
                    )
                },
            ],
        ),
        (
            "E3 follow criterion",
            vec![
                format!("after **{} s**", f1(crit.scripted.expect("scripted"))),
                format!(
                    "E5's {} seeds: mean {} s, 95 % {}",
                    s.settings.e5_seeds,
                    f0(e5_scripted.0.mean),
                    ci0(e5_scripted.0)
                ),
            ],
        ),
        (
            "E3 simulated human",
            vec![
                format!(
                    "after **{} s**",
                    f0(crit.simulated_human.expect("simulated_human"))
                ),
                format!("E5: mean {} s, {}", f0(e5_human.0.mean), ci0(e5_human.0)),
            ],
        ),
        (
            "E3 2-min test",
            vec![
                format!("mean gap between the paths {:.1} cm", scripted.mean_gap_cm),
                format!("goal state {:.0} % of the time", scripted.goal_pct),
                format!("target in view {:.0} %", scripted.in_view_pct),
            ],
        ),
        (
            "E3b",
            vec![
                format!(
                    "criterion after {} s",
                    f0(tones.criterion_seconds.expect("e3_tones.criterion_seconds"))
                ),
                format!(
                    "mean gap between the paths {:.1} cm",
                    tones_test.mean_gap_cm
                ),
                format!("goal state {:.0} %", tones_test.goal_pct),
            ],
        ),
        (
            "E4 4 v 4",
            vec![
                format!(
                    "first six: {} s",
                    e4.first_six_s
                        .iter()
                        .map(|t| f1(t.expect("a first-six trial unfinished")))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "{} trials: mean **{} s**, median {}, min {}, max {}, 95 % CI [{}, {}], **{} unfinished** at {} s",
                    e4.trials,
                    f1(e4.mean_s),
                    f1(e4.median_s),
                    f1(e4.min_s),
                    f1(e4.max_s),
                    f1(e4.ci95_s[0]),
                    f1(e4.ci95_s[1]),
                    e4.unfinished,
                    f0(e4.limit_s)
                ),
            ],
        ),
        (
            "E4 against the hand-written tables",
            vec![
                format!(
                    "{} s, {} unfinished: learned ÷ hand-written **{}**",
                    f1(hand.mean_s),
                    hand.unfinished,
                    f2(e4.hand_ratio.expect("hand_ratio"))
                ),
                format!(
                    "the expert controller {} s: learned ÷ expert {}",
                    f1(e4.expert.mean_s),
                    f2(e4.expert_ratio)
                ),
            ],
        ),
        (
            "E5 Schmitt trigger",
            vec![
                format!("{} with, {} without", f0(flips.0.mean), f0(flips.1.mean)),
                format!(
                    "punishments of the expert's action {} vs {} per minute",
                    f1(punished.0.mean),
                    f1(punished.1.mean)
                ),
            ],
        ),
        (
            "E5 state-weight reward",
            vec![format!(
                "{} with, {} with the plain reward",
                f1(weight.0.mean),
                f1(weight.1.mean)
            )],
        ),
        (
            "E5 special training environment",
            vec![
                format!("{} with the training target", f0(met.0.mean)),
                format!(
                    "all 9 met after {} s on average, 95 % {} over the {} seeds",
                    f0(all_met.0.mean),
                    ci0(all_met.0),
                    s.settings.e5_seeds
                ),
                format!("{} with a target that only wanders", f1(met.1.mean)),
            ],
        ),
        (
            "E5 excess-training rule",
            vec![format!(
                "{} with, {} with the plain cap",
                f1(ties.0.mean),
                f1(ties.1.mean)
            )],
        ),
        (
            "E5 teacher vs none",
            vec![format!(
                "scripted {} s; simulated human {} s; none {} s",
                f0(e5_scripted.0.mean),
                f0(e5_human.0.mean),
                thousands(e5_scripted.1.mean)
            )],
        ),
    ]
}

/// Every headline number the README quotes from `reproduce --seed 1` is `docs/summary.json`'s.
#[test]
fn headline_numbers_are_those_of_docs_summary() {
    let readme = repo_file("README.md");
    let s: Summary = serde_json::from_str(&repo_file("docs/summary.json"))
        .expect("docs/summary.json is a reproduce summary");
    assert!(
        s.seed == 1 && !s.quick,
        "docs/summary.json must be of reproduce --seed 1, the full run (scripts/docs)"
    );
    let mut stale = Vec::new();
    for (first_cell, numbers) in expected(&s) {
        let r = row(&readme, first_cell);
        for n in numbers {
            if !r.contains(&n) {
                stale.push(format!("row \"{first_cell}\" lacks {n:?}"));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "README.md's headline table does not match docs/summary.json (scripts/docs renews it):\n{}",
        stale.join("\n")
    );
}

#[test]
fn thousands_are_written_as_the_readme_does() {
    assert_eq!(thousands(2592.07), "2,592");
    assert_eq!(thousands(612.0), "612");
    assert_eq!(thousands(1_234_567.0), "1,234,567");
    assert_eq!(thousands(-6128.0), "-6,128");
}
