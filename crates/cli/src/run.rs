//! `teachbots run`: run a scenario headless (or paced) and write trails, summary and pictures.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use serde_json::json;
use teachbots_lab::sections::LabSections;
use teachbots_sim::pace::{MAX_SPEED, MIN_SPEED};
use teachbots_sim::{Kind, Observe, Pacer, Scenario, Until, World, render};

use crate::num;

/// The longest run, simulated seconds (about 116 days).
const MAX_SECONDS: f64 = 1e7;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A built-in scenario name (`teachbots scenario list`) or a scenario TOML file.
    scenario: String,
    /// Simulated seconds to run (more than 0, at most 10,000,000).
    #[arg(long, default_value_t = 60.0, value_parser = num::float_above(0.0, MAX_SECONDS))]
    seconds: f64,
    /// Seed of every random stream (default: the scenario's).
    #[arg(long, value_parser = num::int(0, u64::MAX))]
    seed: Option<u64>,
    /// Trial number (random placement and noise streams derive from seed and trial).
    #[arg(long, default_value_t = 0, value_parser = num::int(0, u32::MAX))]
    trial: u32,
    /// Folder for trails.csv, summary.json, arena.png and arena.svg.
    #[arg(long)]
    out: PathBuf,
    /// Run paced at real time × SPEED (0.01 to 10000, for watching) instead of as fast as
    /// possible.
    #[arg(long, value_parser = num::float(MIN_SPEED, MAX_SPEED))]
    pace: Option<f64>,
    /// Longer side of the pictures, pixels (64 to 8192).
    #[arg(long, default_value_t = 900, value_parser = num::int(64_u32, 8192))]
    size: u32,
}

struct Checked {
    scenario: Scenario,
    args: Args,
}

fn validate(a: Args) -> anyhow::Result<Checked> {
    let mut scenario = Scenario::resolve(&a.scenario)?;
    if let Some(s) = a.seed {
        scenario.seed = s;
    }
    // `[teacher]` and `[training]` are the lab's (the simulator passes them through unread):
    // a run does not use them, but a mistake in them is this file's mistake, so it is refused
    // here as the lab would refuse it (file, line and field), not found later by `teach`.
    LabSections::of(&scenario)?;
    Ok(Checked { scenario, args: a })
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let c = validate(a)?;
    let mut world = World::new(&c.scenario)?;
    if c.args.trial != 0 {
        world.reset_trial(c.args.trial)?;
    }
    let start = Instant::now();
    let pacer = c.args.pace.map(|s| Pacer::new(world.time_ms(), s));
    let mut all_captured_ms = None;
    world.run(
        Until::Seconds(c.args.seconds),
        Observe(|w: &World| {
            if all_captured_ms.is_none() && w.all_captured() {
                all_captured_ms = Some(w.time_ms());
            }
            if let Some(p) = &pacer {
                p.wait(w.time_ms());
            }
        }),
    )?;
    let wall = start.elapsed().as_secs_f64();
    let out = &c.args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let write = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let p = out.join(name);
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    write("trails.csv", render::trails_csv(&world).as_bytes())?;
    write("arena.png", &render::png(&world, c.args.size)?)?;
    write("arena.svg", render::svg(&world, c.args.size).as_bytes())?;
    let robots: Vec<_> = world
        .robots()
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let p = r.pose();
            json!({
                "index": i,
                "id": r.id(),
                "kind": match r.kind() { Kind::Chaser => "chaser", Kind::Target => "target" },
                "contacts": r.contacts(),
                "contact_steps": r.contact_steps(),
                "final_pose": { "x_cm": p.x, "y_cm": p.y, "heading_deg": p.heading.to_degrees() },
                "trail_points": r.trail().points().len(),
            })
        })
        .collect();
    let captures: Vec<_> = world
        .captures()
        .iter()
        .map(|c| json!({ "time_s": c.time_ms as f64 / 1000.0, "chaser": c.chaser, "target": c.target }))
        .collect();
    let summary = json!({
        "scenario": c.scenario.name,
        "origin": c.scenario.origin,
        "seed": c.scenario.seed,
        "trial": world.trial(),
        "steps": world.steps(),
        "simulated_s": world.time_ms() as f64 / 1000.0,
        "wall_s": wall,
        "paced": c.args.pace,
        "all_captured_s": all_captured_ms.map(|t| t as f64 / 1000.0),
        "robots": robots,
        "captures": captures,
        "pose_hash": format!("{:016x}", world.pose_hash()),
    });
    write(
        "summary.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    println!(
        "{}: {} steps ({:.1} s simulated) in {:.3} s wall; {} captures; wrote {}",
        c.scenario.name,
        world.steps(),
        world.time_ms() as f64 / 1000.0,
        wall,
        world.captures().len(),
        out.display()
    );
    Ok(())
}
