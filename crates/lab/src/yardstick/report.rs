//! The yardstick's figures and report text (its `summary.json` numbers are
//! [`crate::reproduce::summary::Yardstick`]).

use super::{Punishments, Yardsticks};

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.len() > 1 {
        format!("{lo:.1}–{hi:.1}")
    } else {
        format!("{lo:.2}")
    }
}

fn sum(p: &[Punishments], f: impl Fn(&Punishments) -> u32) -> u32 {
    p.iter().map(f).sum()
}

/// The figures: reward per minute of learning (E2's robots, and E1's robot alone) and E2's
/// punishments per minute by cause.
pub fn figures(y: &Yardsticks, dir: &std::path::Path) -> Result<(), crate::plot::PlotError> {
    use crate::plot::{Series, line_chart};
    let per_min = |v: &[i64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(m, &r)| (m as f64 + 0.5, r as f64))
            .collect()
    };
    let mut series: Vec<Series> =
        y.e2.reward_per_min
            .iter()
            .enumerate()
            .map(|(i, v)| Series {
                label: format!("E2 robot {}", i + 1),
                points: per_min(v),
            })
            .collect();
    let minutes = y.e2.reward_per_min.iter().map(Vec::len).max().unwrap_or(0);
    let e2_mean: Vec<(f64, f64)> = (0..minutes)
        .map(|m| {
            let v: Vec<f64> =
                y.e2.reward_per_min
                    .iter()
                    .filter_map(|r| r.get(m).map(|&x| x as f64))
                    .collect();
            (m as f64 + 0.5, mean(&v))
        })
        .collect();
    series.insert(
        0,
        Series {
            label: "E2 mean of the four".into(),
            points: e2_mean,
        },
    );
    series.extend(y.e1.reward_per_min.iter().map(|v| Series {
        label: "E1 (one robot alone)".into(),
        points: per_min(v),
    }));
    line_chart(
        &dir.join("e2_reward_per_min.png"),
        "Reward per minute while learning avoidance (E2's four robots, E1's one)",
        "minute of learning",
        "reward in that minute",
        &series,
    )?;
    let causes = [
        "turning in the open",
        "wall or obstacle in front",
        "robot in front",
    ];
    let series: Vec<Series> = causes
        .iter()
        .enumerate()
        .map(|(c, label)| Series {
            label: (*label).into(),
            points: y
                .e2
                .punishments_per_min
                .iter()
                .enumerate()
                .map(|(m, p)| (m as f64 + 0.5, f64::from(p[c])))
                .collect(),
        })
        .collect();
    crate::plot::line_chart_legend(
        &dir.join("e2_punishments.png"),
        "E2: punishments (-2) per minute by cause, all four robots",
        "minute of learning",
        "punishments in that minute",
        &series,
        plotters::chart::SeriesLabelPosition::MiddleRight,
    )
}

/// "about as often", "more often" or "less often", for a ratio of two rates.
fn as_often(ratio: f64) -> &'static str {
    if ratio > 1.5 {
        "more often than"
    } else if ratio < 1.0 / 1.5 {
        "less often than"
    } else {
        "about as often as"
    }
}

/// What the greedy tests of the learned tables earn, from their rewards per minute: the
/// report says how many are positive, never more than the data holds.
fn how_tested(learned: &[f64]) -> String {
    let positive = learned.iter().filter(|r| **r > 0.0).count();
    match (positive, learned.len()) {
        (p, n) if p == n => format!("all {n} tables earn a positive reward"),
        (0, n) => format!("none of the {n} tables earns a positive reward"),
        (p, n) => format!(
            "{p} of the {n} tables earn a positive reward, {} not",
            n - p
        ),
    }
}

fn pct(part: u32, whole: u32) -> f64 {
    f64::from(part) * 100.0 / f64::from(whole.max(1))
}

/// The report's words (a section after E2).
pub fn markdown(y: &Yardsticks) -> String {
    let mut m = String::new();
    m.push_str("### The yardstick of E1 and E2: a hand-written avoidance table\n\n");
    m.push_str(&format!(
        "As E4 has its expert controller, E1 and E2 have the hand-written avoidance table (`builtin:hand`: turn away from the blocked front side, else forward), driven in the same arena with the same seed, start poses and noise streams as the learned tables' test above, and then over {} trials (the same poses, other noise streams). Contacts per minute, per robot:\n\n",
        y.e2.trials
    ));
    m.push_str("| | robots | learned, the test above | hand-written, the same test | learned, all trials | hand-written, all trials |\n|---|---|---|---|---|---|\n");
    for (name, a) in [("E1", &y.e1), ("E2", &y.e2)] {
        m.push_str(&format!(
            "| {name} | {} | {} | {} | {} (mean {:.2}) | {} (mean {:.2}) |\n",
            a.robots,
            range(&a.learned_test_per_min),
            range(&a.hand_test_per_min),
            range(&a.learned_per_min),
            mean(&a.learned_per_min),
            range(&a.hand_per_min),
            mean(&a.hand_per_min),
        ));
    }
    let (l, h) = (mean(&y.e2.learned_per_min), mean(&y.e2.hand_per_min));
    let (l1, h1) = (mean(&y.e1.learned_per_min), mean(&y.e1.hand_per_min));
    m.push_str(&format!(
        "\nSo the learned tables touch something {} the hand-written one does (E2: {l:.2} against {h:.2} contacts per minute over all trials, E1: {l1:.2} against {h1:.2}): neither table is free of contacts.\n\n",
        as_often(l / h.max(1e-9))
    ));
    let p = &y.e2.punishments;
    let punished = sum(p, |x| {
        x.turn_in_open + x.front_static + x.front_robot + x.front_unseen
    });
    let (robot, after_fwd) = (
        sum(p, |x| x.front_robot),
        sum(p, |x| x.front_robot_after_forward),
    );
    let stat = sum(p, |x| x.front_static);
    let open = sum(p, |x| x.turn_in_open);
    let tied = sum(p, |x| x.tied_punished);
    let explored = sum(p, |x| x.explored_punished);
    let after_turn = sum(p, |x| x.front_after_turn);
    let fwd_blocked = sum(p, |x| x.front_after_forward_blocked);
    let e1p = &y.e1.punishments;
    let e1_punished = sum(e1p, |x| {
        x.turn_in_open + x.front_static + x.front_robot + x.front_unseen
    });
    let e1_tied = sum(e1p, |x| x.tied_punished);
    let final_sum: i64 = y.e2.reward_per_min.iter().flatten().sum();
    let e1_sum: i64 = y.e1.reward_per_min.iter().flatten().sum();
    let late = |v: &[Vec<i64>]| -> f64 {
        let rows: Vec<f64> = v
            .iter()
            .map(|r| r.iter().rev().take(5).sum::<i64>() as f64 / r.len().clamp(1, 5) as f64)
            .collect();
        mean(&rows)
    };
    let early = |v: &[Vec<i64>]| -> f64 {
        let rows: Vec<f64> = v
            .iter()
            .map(|r| r.iter().take(3).sum::<i64>() as f64 / r.len().clamp(1, 3) as f64)
            .collect();
        mean(&rows)
    };
    let learned = &y.e2.learned_reward_per_min;
    let tested = how_tested(learned);
    let per_robot = learned
        .iter()
        .map(|r| format!("{r:+.1}"))
        .collect::<Vec<_>>()
        .join(", ");
    let positive = sum(p, |x| x.positive);
    let neutral = sum(p, |x| x.neutral);
    let rewards = sum(p, |x| x.rewards);
    let (e, l) = (early(&y.e2.reward_per_min), late(&y.e2.reward_per_min));
    m.push_str(&format!(
        "**What E2's reward is made of.** An observer rode along on the learning run (the brain's rewards replayed from its reports with {} differences) and sorted every reward by its cause (`data/yardstick.json`). Of the {rewards} rewards of the four robots, {positive} were positive, {neutral} zero (a turn with the front blocked on its way to clearing it) and {punished} punishments (−2): {stat} ({:.0} %) with a wall or obstacle in front, {robot} ({:.0} %) with another robot in front — {after_fwd} of those right after driving forward into clear space: a neighbour the robot could not see came into its front, and it was punished for the right action — and {open} ({:.0} %) with the front clear (a turn in the open, or something that came beside the robot). E1's robot, alone in the arena, earned {e1_sum} over its learning, with {e1_punished} punishments. Of the punishments, {after_turn} ended a turn that had not yet cleared the front and {fwd_blocked} a forward segment from a front already blocked; {tied} ({:.0} %; E1: {e1_tied} of {e1_punished}) were the roulette wheel's picks among tied actions and {explored} more an action valued below the best. At the end of learning {} of the 12 front states per robot have their best value shared by two actions or more. Tested greedily, {tested} (reward per minute of each robot's test, over all trials: {per_robot}; the mean {:.1}, the hand-written table's {:.1}). While learning: {e:.1} per minute in the first three minutes, {l:.1} in the last five ({final_sum} in all).\n\n",
        y.e2.replica_mismatches,
        pct(stat, punished),
        pct(robot, punished),
        pct(open, punished),
        pct(tied, punished),
        y.e2
            .front_rows_tied
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        mean(&y.e2.learned_reward_per_min),
        mean(&y.e2.hand_reward_per_min),
    ));
    let trend = if l > e { "rises" } else { "does not rise" };
    m.push_str(&format!("The reward per minute shows the learning better than the cumulative sum: it {trend} from the first three minutes ({e:.1}) to the last five ({l:.1}).\n\n![E2 reward per minute](figures/e2_reward_per_min.png)\n\n![E2 punishments by cause](figures/e2_punishments.png)\n\n"));
    m
}

#[cfg(test)]
mod tests {
    use super::how_tested;

    #[test]
    fn the_tests_sentence_counts_the_positive_tables() {
        assert_eq!(
            how_tested(&[17.6, 18.8, -268.0, 18.0]),
            "3 of the 4 tables earn a positive reward, 1 not"
        );
        assert_eq!(
            how_tested(&[1.0, 2.0]),
            "all 2 tables earn a positive reward"
        );
        assert_eq!(
            how_tested(&[-1.0, 0.0]),
            "none of the 2 tables earns a positive reward"
        );
    }
}
