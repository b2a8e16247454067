//! `teachbots bench learning`: how reliably the robots teach themselves avoidance, seed by
//! seed. For each run seed: E1's test contacts (learned against hand-written), E2's greedy
//! rewards per minute, E4 unfinished and mean with the run's own tables against the
//! hand-written ones on the same placements; then the distribution over the seeds.

use rayon::prelude::*;
use teachbots_lab::learning::{Arenas, LearningRow, learning_row};
use teachbots_lab::settings::{MAX_TRIALS, Settings};
use teachbots_sim::Scenario;

use crate::num;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run seeds, `A..=B` (or one seed).
    #[arg(long, default_value = "1..=20", value_parser = num::with(parse_seeds))]
    seeds: (u64, u64),
    /// The quick settings of `reproduce --quick` instead of the full ones.
    #[arg(long)]
    quick: bool,
    /// E4 trials per seed (default: 1000; 100 with --quick).
    #[arg(long, value_parser = num::int(1, MAX_TRIALS))]
    trials: Option<u32>,
    /// The arena where E1 and E2 learn avoidance (a built-in name or a scenario file).
    #[arg(long, default_value = "open")]
    open: String,
    /// The arena of E4 (a built-in name or a scenario file).
    #[arg(long, default_value = "multi-target")]
    multi_target: String,
    /// Print the rows and the distribution as JSON.
    #[arg(long)]
    json: bool,
}

fn parse_seeds(s: &str) -> Result<(u64, u64), String> {
    let shown = num::shown(s);
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| format!("{shown}: expected A..=B with whole numbers, e.g. 1..=20"))
    };
    let (a, b) = match s.split_once("..=") {
        Some((a, b)) => (num(a)?, num(b)?),
        None => {
            let a = num(s)?;
            (a, a)
        }
    };
    if a > b {
        return Err(format!("{shown}: the first seed is above the last"));
    }
    if b - a >= 10_000 {
        return Err(format!("{shown}: at most 10,000 seeds"));
    }
    Ok((a, b))
}

/// The median and the worst of `v` (worst = the largest when `high_is_bad`).
fn spread(v: &[f64], high_is_bad: bool) -> (f64, f64) {
    let worst = if high_is_bad {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    } else {
        v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    (teachbots_lab::stats::median(v), worst)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let arenas = Arenas {
        open: Scenario::resolve(&a.open)?,
        multi_target: Scenario::resolve(&a.multi_target)?,
        ..Arenas::builtin()?
    };
    let mut set = if a.quick {
        Settings::quick(1)
    } else {
        Settings::full(1)
    };
    if let Some(t) = a.trials {
        set.trials = t;
    }
    let seeds: Vec<u64> = (a.seeds.0..=a.seeds.1).collect();
    let rows: Vec<LearningRow> = seeds
        .par_iter()
        .map(|&s| learning_row(&arenas, &set, s))
        .collect::<Result<_, _>>()?;
    let unf: Vec<f64> = rows
        .iter()
        .map(|r| r.e4_learned_unfinished as f64)
        .collect();
    let ratio: Vec<f64> = rows.iter().map(LearningRow::e4_ratio).collect();
    let e2: Vec<f64> = rows.iter().map(LearningRow::e2_worst).collect();
    let e2_trials: Vec<f64> = rows.iter().map(LearningRow::e2_trials_worst).collect();
    let (e2t_med, e2t_worst) = spread(&e2_trials, false);
    let e1_ok = rows.iter().filter(|r| r.e1_ok()).count();
    let (unf_med, unf_worst) = spread(&unf, true);
    let (ratio_med, ratio_worst) = spread(&ratio, true);
    let (e2_med, e2_worst) = spread(&e2, false);
    let share_worst = rows
        .iter()
        .map(LearningRow::e4_unfinished_share)
        .fold(0.0, f64::max);
    if a.json {
        let out = serde_json::json!({
            "bench": "learning",
            "settings": if a.quick { "quick" } else { "full" },
            "trials": set.trials,
            "open": a.open,
            "multi_target": a.multi_target,
            "rows": rows,
            "distribution": {
                "e4_unfinished": { "median": unf_med, "worst": unf_worst },
                "e4_unfinished_share_worst": share_worst,
                "e4_ratio_learned_to_hand": { "median": ratio_med, "worst": ratio_worst },
                "e2_worst_robot_reward_per_min": { "median": e2_med, "worst": e2_worst },
                "e2_worst_robot_reward_per_min_over_trials": { "median": e2t_med, "worst": e2t_worst },
                "e1_seeds_no_worse_than_hand": e1_ok,
                "seeds": rows.len(),
            },
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "teachbots bench learning: run seeds {}..={}, {} settings, {} E4 trials per seed, avoidance in `{}`, E4 in `{}` ({})",
        a.seeds.0,
        a.seeds.1,
        if a.quick { "quick" } else { "full" },
        set.trials,
        a.open,
        a.multi_target,
        crate::bench::cpu_model()
    );
    println!(
        "{:>5} {:>15} {:>33} {:>19} {:>19} {:>6}  unfinished by cause (pile-up/stuck/never heard/other)",
        "seed",
        "E1 contacts/min",
        "E2 test reward/min (worst of 10)",
        "E4 learned unf/mean",
        "E4 hand unf/mean",
        "ratio"
    );
    for r in &rows {
        let e2: Vec<String> = r
            .e2_test_reward_per_min
            .iter()
            .map(|v| format!("{v:.0}"))
            .collect();
        let e2: String = format!("{} ({:.0})", e2.join(" "), r.e2_trials_worst());
        let c = &r.e4_learned_causes;
        println!(
            "{:>5} {:>7.2} / {:<5.2} {:>33} {:>8} / {:>6.1} s {:>8} / {:>6.1} s {:>6.2}  {}/{}/{}/{}",
            r.seed,
            r.e1_learned_per_min,
            r.e1_hand_per_min,
            e2,
            r.e4_learned_unfinished,
            r.e4_learned_mean_s,
            r.e4_hand_unfinished,
            r.e4_hand_mean_s,
            r.e4_ratio(),
            c.pile_up,
            c.stuck,
            c.never_heard,
            c.other
        );
    }
    println!(
        "E4 unfinished per seed: median {unf_med}, worst {unf_worst} of {} ({:.1} %)",
        set.trials,
        share_worst * 100.0
    );
    println!(
        "E4 mean, learned / hand-written tables: median {ratio_med:.3}, worst {ratio_worst:.3}"
    );
    println!("E2 worst robot's test reward per minute: median {e2_med:.1}, worst {e2_worst:.1}");
    println!(
        "E2 worst robot's reward per minute over the yardstick's {} tests: median {e2t_med:.1}, worst {e2t_worst:.1}",
        teachbots_lab::yardstick::TRIALS
    );
    println!(
        "E1 learned table no worse than the hand-written one: {e1_ok} of {} seeds",
        rows.len()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_seeds;

    #[test]
    fn seeds_parse_as_a_range_or_one_seed_and_bad_ones_say_why() {
        assert_eq!(parse_seeds("1..=20"), Ok((1, 20)));
        assert_eq!(parse_seeds(" 7 "), Ok((7, 7)));
        assert!(parse_seeds("5..=2").unwrap_err().contains("above the last"));
        assert!(parse_seeds("1..20").unwrap_err().contains("A..=B"));
        assert!(
            parse_seeds("0..=10000")
                .unwrap_err()
                .contains("at most 10,000")
        );
    }
}
