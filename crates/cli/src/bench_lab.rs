//! `teachbots bench lab`: the lab's numbers to reach, measured on this machine.
//!
//! * simulated minutes until the follow criterion with the scripted teacher and with the
//!   simulated human (median over 20 seeds: the E3 sessions of `reproduce --seed 1..=20`, the
//!   same roots by the one seed scheme; criterion: greedy policy = expert's in all 9 states);
//! * wall time of E4 with 1000 trials (parallel over trials) with the learned tables;
//! * wall time of `reproduce --quick`.

use std::time::Instant;

use teachbots_lab::avoidance::avoidance;
use teachbots_lab::follow::{Arm, TeacherKind, teach};
use teachbots_lab::multi_target::multi_target;
use teachbots_lab::progress::Progress;
use teachbots_lab::reproduce;
use teachbots_lab::settings::{Part, Settings};
use teachbots_sim::Scenario;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
}

/// Teaching runs per teacher for the criterion figures (the seed-to-seed spread is wide).
const SEEDS: u32 = 20;

fn median(v: Vec<f64>) -> f64 {
    teachbots_lab::stats::median(&v)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ft = Scenario::builtin("follow-training")?;
    let set = Settings::full(1).taught_in(&ft)?;
    let mut crit = Vec::new();
    for (k, teacher) in [TeacherKind::Scripted, TeacherKind::SimulatedHuman]
        .into_iter()
        .enumerate()
    {
        let mut v = Vec::new();
        for run in 1..=SEEDS {
            // The root of the E3 session of `reproduce --seed run` with this teacher.
            let seed = Part::E3(k as u32).seed(u64::from(run));
            let arm = Arm {
                scenario: &ft,
                teacher,
                teach_s: 600.0,
                stop_at_criterion: true,
                training: Some(set.training),
                config: None,
            };
            let (r, _) = teach(&arm, set.human, seed, None)?;
            v.push(r.criterion_s.map(|s| s / 60.0).unwrap_or(f64::INFINITY));
        }
        crit.push((teacher.name(), median(v)));
    }
    let open = Scenario::builtin("open")?;
    // E4's wall time, on the tables of shortened E1 and E3 of `reproduce --seed 1`'s parts.
    let (e1, _) = avoidance(&open, 1, 300.0, 1.0, Part::E1.seed(1))?;
    let avoid = e1.tables[0];
    let arm = Arm {
        scenario: &ft,
        teacher: TeacherKind::Scripted,
        teach_s: 300.0,
        stop_at_criterion: false,
        training: Some(set.training),
        config: None,
    };
    let (taught, _) = teach(&arm, set.human, Part::E3(0).seed(1), None)?;
    let follow = taught.table;
    let mut mt = Scenario::builtin("multi-target")?;
    mt.seed = Part::E4.seed(1);
    let idx: Vec<u32> = (0..1000).collect();
    let t0 = Instant::now();
    let trials = multi_target(
        &mt,
        &avoid,
        &follow,
        &idx,
        300.0,
        &Progress::new("E4", 1000, true),
    )?;
    let e4_wall = t0.elapsed().as_secs_f64();
    let dir = std::env::temp_dir().join(format!("teachbots-bench-lab-{}", std::process::id()));
    let t1 = Instant::now();
    reproduce::run(&reproduce::Options {
        settings: Settings::quick(1),
        out: dir.clone(),
        shard: None,
        quiet: true,
        quick: true,
    })?;
    let quick_wall = t1.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let threads = rayon::current_num_threads();
    if a.json {
        println!(
            "[{{\"bench\":\"lab\",\"criterion_min_scripted\":{},\"criterion_min_simulated_human\":{},\"e4_1000_trials_wall_s\":{e4_wall:.2},\"e4_unfinished\":{},\"reproduce_quick_wall_s\":{quick_wall:.2},\"threads\":{threads}}}]",
            json_num(crit[0].1),
            json_num(crit[1].1),
            trials.iter().filter(|t| t.learned_s.is_none()).count()
        );
    } else {
        println!(
            "teachbots bench lab ({threads} threads; {})",
            crate::bench::cpu_model()
        );
        println!("{:<58} {:>10} {:>10}", "figure", "measured", "target");
        println!(
            "{:<58} {:>10} {:>10}",
            "follow criterion, scripted teacher (sim min, median of 20)",
            fmt(crit[0].1),
            "<= 2"
        );
        println!(
            "{:<58} {:>10} {:>10}",
            "follow criterion, simulated human (sim min, median of 20)",
            fmt(crit[1].1),
            "<= 5"
        );
        println!(
            "{:<58} {:>10.1} {:>10}",
            "E4, 1000 trials, wall s", e4_wall, "<= 60"
        );
        println!(
            "{:<58} {:>10.1} {:>10}",
            "reproduce --quick, wall s", quick_wall, "<= 60"
        );
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "not reached".into()
    }
}

fn json_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "null".into()
    }
}
