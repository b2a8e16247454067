//! `teachbots bench sim`: simulator speed, as a table or JSON rows.
//!
//! Each row runs one world for a fixed number of control steps, several times; the median of
//! the repeats is reported (the machine is shared, so medians, not means). Every row has a
//! **one-core** figure: the world stepped serially on the main thread, never inside a pool,
//! so it is the same measurement whatever `--threads` says (it used to be the row run inside
//! a pool of `--threads` threads, so the one-core figure of a small world came from a
//! different set-up with `--threads 1` than without). Worlds with at least
//! `teachbots_sim::world::PARALLEL_MIN_ROBOTS` robots also get a **pool** figure, on a rayon
//! pool of `--threads` threads (default: one per core), its repeats alternating with the
//! one-core ones so that both see the same machine.

use std::time::Instant;

use serde_json::json;
use teachbots_sim::{Scenario, Until, World, bench};

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// The simulator: multi-target 4 v 4, then N = 8, 64, 512, 1024, 10000 robots at constant
    /// density (a repeat builds its world afresh, outside the timed steps: about 50 ms for
    /// 10,000 robots).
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
        /// Threads of the pool that large worlds also run on (0 = one per core; 1 = no pool:
        /// only the one-core figure, which every row has whatever this says).
        #[arg(long, default_value_t = 0, value_parser = crate::num::int(0_usize, 1024))]
        threads: usize,
    },
}

/// The processor's model name (Linux's `/proc/cpuinfo`; elsewhere the architecture): speed
/// figures from different machines do not compare, so the benchmarks print it.
pub(crate) fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// One way of running a row: its thread count and its median seconds per repeat.
struct Figure {
    threads: usize,
    secs: f64,
}

struct Row {
    scenario: String,
    robots: usize,
    steps: u64,
    repeats: u32,
    step_ms: u32,
    /// Serial (`set_parallel(false)`) on the calling thread, never inside a pool, so this
    /// figure is the same code on the same kind of thread whatever `--threads` says.
    one_core: Figure,
    /// On the pool, for worlds large enough to use it when the pool has 2+ threads.
    pool: Option<Figure>,
}

/// One repeat: a fresh world, a short warm-up, then `steps` timed steps.
fn once(s: &Scenario, steps: u64, rep: u32, parallel: bool) -> anyhow::Result<Figure> {
    let mut w = World::new(s)?;
    w.set_parallel(parallel);
    w.reset_trial(rep)?;
    w.run(Until::Steps(steps / 20), ())?; // warm-up
    let t = Instant::now();
    w.run(Until::Steps(steps), ())?;
    let secs = t.elapsed().as_secs_f64();
    std::hint::black_box(w.pose_hash());
    Ok(Figure {
        threads: w.threads(),
        secs,
    })
}

/// The repeats of one row, the one-core and pool runs alternating so that a change in the
/// machine's load falls on both alike.
fn measure(
    s: &Scenario,
    steps: u64,
    repeats: u32,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<Row> {
    let pooled = s.robots.len() >= teachbots_sim::world::PARALLEL_MIN_ROBOTS
        && pool.current_num_threads() > 1;
    let (mut one, mut par, mut threads) = (Vec::new(), Vec::new(), 1);
    for rep in 0..repeats {
        one.push(once(s, steps, rep, false)?.secs);
        if pooled {
            let f = pool.install(|| once(s, steps, rep, true))?;
            threads = f.threads;
            par.push(f.secs);
        }
    }
    Ok(Row {
        scenario: s.name.clone(),
        robots: s.robots.len(),
        steps,
        repeats,
        step_ms: s.physics.control_step_ms,
        one_core: Figure {
            threads: 1,
            secs: teachbots_lab::stats::median(&one),
        },
        pool: pooled.then(|| Figure {
            threads,
            secs: teachbots_lab::stats::median(&par),
        }),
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
    for (n, base) in [
        (8, 40_000.0),
        (64, 5_000.0),
        (512, 600.0),
        (1024, 300.0),
        (10_000, 30.0),
    ] {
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
            rows.push(measure(s, steps(*base), repeats, &pool)?);
        }
    }
    let figure = |r: &Row, f: &Figure| {
        let sps = r.steps as f64 / f.secs;
        json!({
            "threads": f.threads,
            "steps_per_s": sps,
            "realtime_factor": sps * f64::from(r.step_ms) / 1000.0,
            "ns_per_robot_step": f.secs * 1e9 / (r.steps as f64 * r.robots as f64),
        })
    };
    let cpu = cpu_model();
    let out: Vec<_> = rows
        .iter()
        .map(|r| {
            json!({
                "cpu": cpu,
                "scenario": r.scenario,
                "robots": r.robots,
                "steps": r.steps,
                "repeats": r.repeats,
                "one_core": figure(r, &r.one_core),
                "pool": r.pool.as_ref().map(|f| figure(r, f)),
            })
        })
        .collect();
    if as_json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "machine: {cpu}, {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:<14} {:>6} {:>8} {:>14} {:>14} {:>8} {:>14} {:>14}",
        "", "", "", "one core", "", "pool", "", ""
    );
    println!(
        "{:<14} {:>6} {:>8} {:>14} {:>14} {:>8} {:>14} {:>14}",
        "scenario",
        "robots",
        "steps",
        "× real time",
        "ns/robot-step",
        "threads",
        "× real time",
        "ns/robot-step"
    );
    let num = |v: &serde_json::Value| v.as_f64().map_or("—".into(), |x| format!("{x:.0}"));
    for r in &out {
        let (one, pool) = (&r["one_core"], &r["pool"]);
        println!(
            "{:<14} {:>6} {:>8} {:>14} {:>14} {:>8} {:>14} {:>14}",
            r["scenario"].as_str().unwrap_or(""),
            r["robots"].as_u64().unwrap_or(0),
            r["steps"].as_u64().unwrap_or(0),
            num(&one["realtime_factor"]),
            num(&one["ns_per_robot_step"]),
            pool["threads"]
                .as_u64()
                .map_or("—".into(), |t| t.to_string()),
            num(&pool["realtime_factor"]),
            num(&pool["ns_per_robot_step"]),
        );
    }
    println!(
        "(median of {repeats} repeats, 32 ms control steps; one core: serial on the main thread, \
         the same whatever --threads says; pool: worlds of {}+ robots on a pool of {} threads, \
         alternating with the one-core repeats)",
        teachbots_sim::world::PARALLEL_MIN_ROBOTS,
        pool.current_num_threads()
    );
    Ok(())
}
