//! `report.md` and `report.html`: the run for a newcomer, experiment by experiment: what the
//! paper reported, what we measured, the figure, and the command to rerun it.
//!
//! The numbers the report states are the [`Summary`]'s, the same values `summary.json`
//! holds; what the summary does not carry (E3's "like expert" column, E4's rows of the
//! expert and the hand-written tables and its causes, the yardstick's tables) comes from the
//! results.

use std::fmt::Write as _;

use crate::ablations::CARELESS_ERROR_RATE;
use crate::follow::{FollowTest, TeachResult};
use crate::multi_target::{E4Summary, PAPER_TABLE_I};

use super::Shard;
use super::summary::{MeanCi, Summary};

/// The report as one HTML page (the figures are the same relative paths).
pub(super) fn html(md: &str) -> String {
    use pulldown_cmark::{Options, Parser, html::push_html};
    let mut body = String::new();
    push_html(&mut body, Parser::new_ext(md, Options::ENABLE_TABLES));
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>teachbots report</title>\n<style>\nbody {{ font: 16px/1.5 system-ui, sans-serif; max-width: 980px; margin: 2em auto; padding: 0 1em; color: #222; }}\ntable {{ border-collapse: collapse; margin: 1em 0; }}\nth, td {{ border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; }}\nth {{ background: #f3f3f3; }}\nimg {{ max-width: 100%; }}\ncode {{ background: #f5f5f5; padding: 0 0.2em; }}\n</style></head><body>\n{body}</body></html>\n"
    )
}

/// A teaching run's test figures as report cells: goal state, target in view, mean gap.
pub(crate) fn test_cells(r: &TeachResult) -> [String; 3] {
    cells(r.test.as_ref())
}

/// A 2-minute test's figures as report cells.
fn cells(t: Option<&FollowTest>) -> [String; 3] {
    [
        t.map(|t| format!("{:.0} %", t.goal_pct))
            .unwrap_or_default(),
        t.map(|t| format!("{:.0} %", t.in_view_pct))
            .unwrap_or_default(),
        t.map(|t| format!("{:.1} cm", t.mean_gap_cm))
            .unwrap_or_default(),
    ]
}

pub(crate) fn opt_s(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.1} s"))
        .unwrap_or_else(|| "not reached".into())
}

/// `report.md`: the numbers of `sum`, the detail tables of `first` (the first shard) and `e4`
/// (the statistics of all shards' trials).
pub(super) fn markdown(sum: &Summary, first: &Shard, e4: Option<&E4Summary>) -> String {
    let set = &sum.settings;
    let rerun = match crate::rerun::command(set, sum.quick) {
        Some(cmd) => format!("Rerun exactly: `{cmd}`."),
        None => "These settings are not those of a `teachbots reproduce` command line; they are in `summary.json` (`settings`).".into(),
    };
    let mut m = String::new();
    let _ = writeln!(m, "# teachbots: the paper's experiments, re-run\n");
    let _ = writeln!(
        m,
        "Seed {}, {} run. {rerun} Scenarios used are in `scenarios/`, every number in `summary.json` and `data/`, the learned tables in `tables/` (JSON and C header).\n",
        set.seed,
        if sum.quick { "quick" } else { "full" }
    );

    let _ = writeln!(m, "## E1 — avoidance, one robot (paper Fig. 10)\n");
    let _ = writeln!(
        m,
        "The paper: a robot learned avoidance by itself and wandered safely in a 3-minute test. We: learned for {:.0} s from small random values (roulette wheel + Algorithm 1), then a 3-minute test.\n",
        sum.e1.learn_s
    );
    let _ = writeln!(
        m,
        "| | collisions per minute |\n|---|---|\n| while learning | {:.2} |\n| test (3 min) | {:.2} |\n",
        sum.e1.learning_collisions_per_min, sum.e1.collisions_per_min
    );
    let _ = writeln!(
        m,
        "![E1 track](figures/e1_track.png)\n\n![E1 table](figures/e1_avoid_table.png)\n"
    );

    let _ = writeln!(m, "## E2 — avoidance, four robots (paper Figs. 11–12)\n");
    let _ = writeln!(
        m,
        "Four robots learn together for {:.0} s; then a 1-minute test with the learned tables. Collisions per minute in the test: {}.\n",
        first.e2.learn_s,
        sum.e2
            .collisions_per_min
            .iter()
            .map(|c| format!("{c:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        m,
        "![E2 rewards](figures/e2_rewards.png)\n\n![E2 tracks](figures/e2_tracks.png)\n"
    );
    if let Some(y) = &first.yardstick {
        m.push_str(&crate::yardstick::markdown(y));
    }

    let _ = writeln!(m, "## E3 — following, taught (paper Fig. 13)\n");
    let _ = writeln!(
        m,
        "The paper: a person taught the chaser for 10 minutes; in a 2-minute test the two paths nearly coincide. We: each teacher teaches for {:.0} s in `follow-training` (Algorithm 2 with the excess rule), then a 2-minute test. The criterion: the greedy follow policy equals the expert's in all 9 states.\n",
        set.e3_teach_s
    );
    let _ = writeln!(
        m,
        "| teacher | criterion reached | states met | like expert (of 9) | goal state in test | target in view | mean gap between paths |\n|---|---|---|---|---|---|---|"
    );
    let e3 = &sum.e3;
    for r in &first.e3 {
        let k = r.teacher;
        let [goal, view, gap] = cells(e3.test.get(k).and_then(Option::as_ref));
        let _ = writeln!(
            m,
            "| {} | {} | {}/9 | {} | {goal} | {view} | {gap} |",
            k.name(),
            opt_s(e3.criterion_seconds.get(k).copied().flatten()),
            e3.states_met
                .get(k)
                .copied()
                .flatten()
                .unwrap_or(r.states_met),
            r.like_expert,
        );
    }
    let _ = writeln!(
        m,
        "\n![E3 learning](figures/e3_learning.png)\n\n![E3 track, scripted](figures/e3_track_scripted.png)\n\n![E3 follow table, scripted](figures/e3_follow_scripted.png)\n"
    );

    if let Some(r) = &sum.e3_tones {
        let _ = writeln!(m, "## E3b — the real robot's locator (paper Fig. 15)\n");
        let [goal, view, gap] = cells(r.test.as_ref());
        let _ = writeln!(
            m,
            "The paper: on the real robots (three tone detectors and an averaged magnitude instead of the two-receiver locator), a person taught the chaser for 15 minutes, and in the test the two paths were similar. We: the same `follow-training` with `model = \"tones\"` (`scenarios/follow-training-tones.toml`), the simulated human teaching for {:.0} s, then a 2-minute test. Criterion reached: {}; like the expert in {} of 9 states; in the test the goal state {goal} of the time, the target in view {view}, mean gap between the paths {gap}.\n\n![E3b track, tone detectors](figures/e3_track_tones.png)\n\n![E3b follow table](figures/e3_follow_tones.png)\n",
            r.teach_s,
            opt_s(r.criterion_seconds),
            r.like_expert,
        );
    }

    let _ = writeln!(m, "## E4 — multi-target tracking, 4 v 4 (paper Table I)\n");
    match sum.e4.as_ref().zip(e4) {
        Some((h, s)) => {
            let _ = writeln!(
                m,
                "{} random placements; a trial ends when all four targets are captured, or unfinished at {:.0} s (counted at the limit, never dropped). Chasers use the E1 avoidance table and the E3 scripted teacher's follow table. The yardstick: a hand-written expert controller (steering proportional to cos φ, speed by distance, same sensors) on the same placements.\n",
                h.trials, h.limit_s
            );
            let _ = writeln!(m, "| iteration | paper (s) | ours (s) |\n|---|---|---|");
            for (i, p) in PAPER_TABLE_I.iter().enumerate() {
                let ours = h.first_six_s.get(i).map(|&t| opt_s(t)).unwrap_or_default();
                let _ = writeln!(m, "| {} | {p:.0} | {ours} |", i + 1);
            }
            let _ = writeln!(
                m,
                "\n| | mean | median | min | max | 95 % CI of mean | unfinished |\n|---|---|---|---|---|---|---|"
            );
            let _ = writeln!(m, "| paper (6 trials) | 43.7 | 47.0 | 10 | 65 | — | — |");
            let row = |n: &str, x: &crate::stats::Summary, u: usize| {
                format!(
                    "| {n} | {:.1} | {:.1} | {:.1} | {:.1} | [{:.1}, {:.1}] | {u} |",
                    x.mean, x.median, x.min, x.max, x.ci95[0], x.ci95[1]
                )
            };
            let learned = crate::stats::Summary {
                n: h.trials,
                mean: h.mean_s,
                median: h.median_s,
                min: h.min_s,
                max: h.max_s,
                ci95: h.ci95_s,
            };
            let _ = writeln!(m, "{}", row("learned chasers", &learned, h.unfinished));
            let _ = writeln!(
                m,
                "{}",
                row("expert controller", &s.expert, s.expert_unfinished)
            );
            if let Some(h) = &s.hand {
                let _ = writeln!(m, "{}", row("hand-written tables", h, s.hand_unfinished));
            }
            let _ = writeln!(
                m,
                "\nLearned ÷ expert mean capture time: **{:.2}**.",
                h.expert_ratio
            );
            let _ = writeln!(
                m,
                "{}![E4 histogram](figures/e4_capture_times.png)\n",
                crate::multi_target::e4_markdown(s)
            );
        }
        None => {
            let _ = writeln!(m, "No trials were run.\n");
        }
    }

    let _ = writeln!(m, "## E5 — each fix of the paper switched off\n");
    let _ = writeln!(
        m,
        "{} seeds per arm, the same seeds with and without the fix; mean and 95 % bootstrap CI. The arms: the scripted teacher in `follow-training` for {:.0} s, unless said otherwise; \"training-environment\" without the fix is the same arena with a target that only wanders (no training pattern, no relocation); the excess-training rule is compared after {:.0} s of teaching by a novice, the simulated human with {:.0} % wrong buttons, whose slips teach other actions too (a script teaches one action per state, which can never tie); the sudden-stop measures come from 20 controlled stops at close range per seed (with the scenarios' wide centre band a stop straight ahead no longer flips the state with either kind of threshold; the changes and punishments while taught show what the triggers do).\n",
        set.e5_seeds,
        set.e3_teach_s,
        set.e5_long_s,
        CARELESS_ERROR_RATE * 100.0
    );
    let _ = writeln!(
        m,
        "| fix | measure | with the fix | without |\n|---|---|---|---|"
    );
    for a in &sum.e5 {
        let f = |s: &Option<MeanCi>| {
            s.as_ref()
                .map(|s| format!("{:.2} [{:.2}, {:.2}]", s.mean, s.ci95[0], s.ci95[1]))
                .unwrap_or_default()
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} |",
            a.fix,
            a.measure,
            f(&a.with_fix),
            f(&a.without)
        );
    }
    m
}
