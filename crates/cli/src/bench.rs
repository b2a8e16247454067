//! `teachbots bench sim`: simulator speed, as a table or JSON rows.
//!
//! Each row runs one world for a fixed number of control steps, several times; the median of
//! the repeats is reported (the machine is shared, so medians, not means). Worlds with at
//! least `teachbots_sim::world::PARALLEL_MIN_ROBOTS` robots run their per-robot sense and
//! control work on a rayon pool (`--threads`, default: one thread per core); smaller worlds
//! run on one core. The `threads` column says which.

use std::time::Instant;

use serde_json::json;
use teachbots_sim::{Scenario, World, bench};

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// The simulator: multi-target 4 v 4, then N = 8, 64, 512, 1024 robots at constant density.
    Sim {
        /// Print a JSON array of rows instead of a table.
        #[arg(long)]
        json: bool,
        /// Repeats per row (the median is reported).
        #[arg(long, default_value_t = 5, value_parser = crate::num::int(1_u32, 1000))]
        repeats: u32,
        /// Scale the steps per repeat (1.0 = about a quarter second per repeat; at most 1000).
        #[arg(long, default_value_t = 1.0, value_parser = crate::num::float_above(0.0, 1000.0))]
        scale: f64,
        /// Run only the rows whose scenario name is one of these (e.g. `--only scaled-1024`).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Threads for large worlds (0 = one per core; 1 = everything serial).
        #[arg(long, default_value_t = 0, value_parser = crate::num::int(0_usize, 1024))]
        threads: usize,
    },
}

struct Row {
    scenario: String,
    robots: usize,
    threads: usize,
    steps: u64,
    repeats: u32,
    secs: f64,
    step_ms: u32,
}

fn measure(s: &Scenario, steps: u64, repeats: u32) -> anyhow::Result<Row> {
    let mut times = Vec::new();
    let mut threads = 1;
    for rep in 0..repeats {
        let mut w = World::new(s)?;
        w.reset_trial(rep)?;
        threads = w.threads();
        for _ in 0..steps / 20 {
            w.step(); // warm-up
        }
        let t = Instant::now();
        for _ in 0..steps {
            w.step();
        }
        times.push(t.elapsed().as_secs_f64());
        std::hint::black_box(w.pose_hash());
    }
    times.sort_by(f64::total_cmp);
    Ok(Row {
        scenario: s.name.clone(),
        robots: s.robots.len(),
        threads,
        steps,
        repeats,
        secs: times[times.len() / 2],
        step_ms: s.physics.control_step_ms,
    })
}

pub fn run(cmd: Command) -> anyhow::Result<()> {
    let Command::Sim {
        json: as_json,
        repeats,
        scale,
        only,
        threads,
    } = cmd;
    let steps = |base: f64| ((base * scale) as u64).max(10);
    let mut worlds = vec![(Scenario::builtin("multi-target")?, 40_000.0)];
    for (n, base) in [(8, 40_000.0), (64, 5_000.0), (512, 600.0), (1024, 300.0)] {
        worlds.push((bench::scaled(n)?, base));
    }
    let names: Vec<&str> = worlds.iter().map(|(s, _)| s.name.as_str()).collect();
    if let Some(bad) = only.iter().find(|o| !names.contains(&o.as_str())) {
        anyhow::bail!("--only: no row {bad:?} (rows: {})", names.join(", "));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut rows = Vec::new();
    for (s, base) in &worlds {
        if only.is_empty() || only.contains(&s.name) {
            rows.push(pool.install(|| measure(s, steps(*base), repeats))?);
        }
    }
    let out: Vec<_> = rows
        .iter()
        .map(|r| {
            let sps = r.steps as f64 / r.secs;
            json!({
                "scenario": r.scenario,
                "robots": r.robots,
                "threads": r.threads,
                "steps": r.steps,
                "repeats": r.repeats,
                "steps_per_s": sps,
                "realtime_factor": sps * f64::from(r.step_ms) / 1000.0,
                "ns_per_robot_step": r.secs * 1e9 / (r.steps as f64 * r.robots as f64),
            })
        })
        .collect();
    if as_json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{:<14} {:>6} {:>7} {:>8} {:>12} {:>14} {:>18}",
        "scenario", "robots", "threads", "steps", "steps/s", "× real time", "ns/robot-step"
    );
    for r in &out {
        println!(
            "{:<14} {:>6} {:>7} {:>8} {:>12.0} {:>14.0} {:>18.0}",
            r["scenario"].as_str().unwrap_or(""),
            r["robots"].as_u64().unwrap_or(0),
            r["threads"].as_u64().unwrap_or(0),
            r["steps"].as_u64().unwrap_or(0),
            r["steps_per_s"].as_f64().unwrap_or(0.0),
            r["realtime_factor"].as_f64().unwrap_or(0.0),
            r["ns_per_robot_step"].as_f64().unwrap_or(0.0),
        );
    }
    println!(
        "(median of {repeats} repeats, 32 ms control steps; threads = 1: one core; worlds of {}+ robots use the pool)",
        teachbots_sim::world::PARALLEL_MIN_ROBOTS
    );
    Ok(())
}
