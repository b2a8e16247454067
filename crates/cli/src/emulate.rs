//! `teachbots emulate`: the robot's firmware (the brain, the same code) on an emulated body,
//! answering the serial protocol on a pseudo-terminal whose path it prints.
//!
//! The body is the link crate's stand-in (`teachbots_link::emu::StandIn`: a kinematic chaser
//! and one circling target) until the simulator's `follow-training` world is wired in; the
//! first lines printed say which body runs.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context as _, bail};
use teachbots_brain::{ChaserBrain, DEFAULT_CONFIG, QTable, XorShift32};
use teachbots_link::emu::{Emulator, STEP_MS, StandIn};
use teachbots_link::serial::Pty;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The world the robot lives in (built-in: `follow-training`).
    #[arg(long, default_value = "follow-training")]
    scenario: String,
    /// Pace: real time × S (0.1..=100).
    #[arg(long, default_value_t = 1.0, value_parser = parse_speed)]
    speed: f64,
    /// Seed of the brain's random generator and of the initial tables (values 0..9).
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Start from the tables of this Q-table file instead (a missing table stays random).
    #[arg(long)]
    tables: Option<PathBuf>,
    /// The robot's ID (= IR carrier), 0..=3 for chasers.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    id: u8,
    /// Stop after this many control steps (default: run until interrupted).
    #[arg(long)]
    steps: Option<u32>,
}

fn parse_speed(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if (0.1..=100.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside 0.1..=100"))
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if a.scenario != "follow-training" {
        bail!(
            "unknown scenario `{}` (the emulator has: follow-training)",
            a.scenario
        );
    }
    let mut rng = XorShift32::new(a.seed);
    let mut avoid = QTable::randomized(&mut rng, 9);
    let mut follow = QTable::randomized(&mut rng, 9);
    if let Some(p) = &a.tables {
        let t = teachbots_tables::load(p)?;
        avoid = t.avoid.unwrap_or(avoid);
        follow = t.follow.unwrap_or(follow);
    }
    let body = StandIn::new();
    let describe = teachbots_link::emu::Body::describe(&body);
    let mut emu = Emulator::new(
        ChaserBrain::new(a.id, avoid, follow),
        DEFAULT_CONFIG,
        a.seed,
        body,
    );
    let mut pty = Pty::open().context("cannot open a pseudo-terminal")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "teachbots emulate: robot on {}", pty.path)?;
    writeln!(
        out,
        "  chaser {} in `{}`: {describe}; control step {STEP_MS} ms, speed x{}",
        a.id, a.scenario, a.speed
    )?;
    writeln!(
        out,
        "  try: teachbots robot --port {} hello   (Ctrl-C stops)",
        pty.path
    )?;
    out.flush()?;
    drop(out);
    let stop = AtomicBool::new(false);
    emu.serve(&mut pty.master, a.speed, &stop, a.steps)
        .with_context(|| format!("emulated robot on {}", pty.path))?;
    Ok(())
}
