//! E4's lines of the report beside the learned chasers: the hand-written tables, the causes
//! of the unfinished trials, and the verdict against the paper's Table I.

use std::fmt::Write as _;

use super::{CauseCounts, E4Summary};

/// The paper's Table I: times to capture all four targets, s.
pub const PAPER_TABLE_I: [f64; 6] = [62.0, 10.0, 43.0, 31.0, 51.0, 65.0];

/// At most this share of trials may be unfinished for E4 to finish "like the paper" (all six
/// of the paper's trials finished).
pub const UNFINISHED_SHARE: f64 = 0.01;

fn causes(c: &CauseCounts) -> String {
    format!(
        "{} pile-up, {} stuck, {} never heard, {} other",
        c.pile_up, c.stuck, c.never_heard, c.other
    )
}

/// The verdict against Table I, one sentence.
pub fn verdict(s: &E4Summary) -> String {
    let share = s.unfinished as f64 / s.trials.max(1) as f64;
    let paper_mean = PAPER_TABLE_I.iter().sum::<f64>() / PAPER_TABLE_I.len() as f64;
    let (lo, hi) = (10.0, 65.0);
    let finishes = share <= UNFINISHED_SHARE;
    let in_range = (lo..=hi).contains(&s.learned.median);
    let mean_in_ci = (s.learned.ci95[0]..=s.learned.ci95[1]).contains(&paper_mean);
    format!(
        "**Against Table I: {}.** {} of {} trials unfinished ({:.1} %; the paper's six all finished, our bar is at most {:.0} %); our median {:.1} s is {} the paper's range of {lo:.0}–{hi:.0} s; the paper's mean {paper_mean:.1} s is {} our 95 % CI [{:.1}, {:.1}] s.",
        if finishes && in_range {
            "like the paper"
        } else {
            "not like the paper"
        },
        s.unfinished,
        s.trials,
        share * 100.0,
        UNFINISHED_SHARE * 100.0,
        s.learned.median,
        if in_range { "inside" } else { "outside" },
        if mean_in_ci { "inside" } else { "outside" },
        s.learned.ci95[0],
        s.learned.ci95[1],
    )
}

/// The report's lines after the table of E4's summaries.
pub fn markdown(s: &E4Summary) -> String {
    let mut m = String::new();
    if let Some(h) = &s.hand {
        let _ = writeln!(
            m,
            "\nWhich table costs what: the hand-written tables (`builtin:hand` avoidance for every robot, `builtin:expert` follow) on the same placements take {:.1} s on average (median {:.1} s, {} unfinished); the run's own tables take {:.2} × that (learned ÷ hand-written mean). The self-taught avoidance is the only learned part that the targets run too.",
            h.mean,
            h.median,
            s.hand_unfinished,
            s.learned.mean / h.mean
        );
    }
    let _ = writeln!(
        m,
        "\nUnfinished trials by cause (in this order: two or more chasers locked on one target within 40 cm of it for 30 s or more; a robot that moved less than 5 cm in the last 60 s; a target no chaser locked on to in the last 60 s; other): learned tables {} ({}); hand-written tables {} ({}).\n",
        s.unfinished,
        causes(&s.learned_causes),
        s.hand_unfinished,
        causes(&s.hand_causes)
    );
    let _ = writeln!(m, "{}\n", verdict(s));
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::summarize;

    fn summary(times: &[f64], unfinished: usize) -> E4Summary {
        let x = summarize(times).unwrap();
        E4Summary {
            trials: times.len(),
            unfinished,
            learned: x.clone(),
            expert: x.clone(),
            expert_unfinished: 0,
            expert_ratio: 1.0,
            hand: Some(x),
            hand_unfinished: 0,
            learned_causes: CauseCounts::default(),
            hand_causes: CauseCounts::default(),
        }
    }

    #[test]
    fn the_verdict_needs_few_unfinished_and_a_median_in_the_papers_range() {
        let t: Vec<f64> = (0..200).map(|i| 20.0 + f64::from(i % 50)).collect();
        assert!(verdict(&summary(&t, 2)).starts_with("**Against Table I: like the paper.**"));
        assert!(verdict(&summary(&t, 3)).contains("not like the paper"));
        let slow: Vec<f64> = t.iter().map(|x| x + 60.0).collect();
        assert!(verdict(&summary(&slow, 0)).contains("not like the paper"));
    }
}
