//! `teachbots emulate`: the robot's firmware (the brain, the same code) on an emulated body,
//! answering the serial protocol on a pseudo-terminal whose path it prints.
//!
//! The body is the first chaser of a simulated world (`teachbots-sim`, a built-in scenario or
//! a scenario file): each control step the emulated brain reads that robot's sensors and its
//! command drives that robot's wheels (the world's `set_manual`). `--stand-in` swaps in the
//! link crate's stand-in body instead (a kinematic chaser and one circling target, no
//! simulator). The first lines printed say which body runs.
//!
//! Caveat of the simulated body: the world keeps its own copy of the chaser's brain running
//! (the simulator has no hook to take a brain out); its wheels are overridden, but the IR
//! payload the others hear (the capture announcement) is that copy's.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context as _, bail};
use teachbots_brain::{ChaserBrain, DEFAULT_CONFIG, MotorCommand, QTable, Raw, XorShift32};
use teachbots_link::emu::{Body, Emulator, STEP_MS, StandIn};
use teachbots_link::serial::Pty;
use teachbots_sim::{Kind, Scenario, World};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The world the robot lives in: a built-in scenario name or a scenario file. The
    /// emulated robot is its first chaser.
    #[arg(long, default_value = "follow-training")]
    scenario: String,
    /// Use the stand-in body (kinematic chaser, one circling target) instead of a world.
    #[arg(long, conflicts_with = "scenario")]
    stand_in: bool,
    /// Pace: real time × S (0.1..=100).
    #[arg(long, default_value_t = 1.0, value_parser = crate::num::float(0.1, 100.0))]
    speed: f64,
    /// Seed of the brain's random generator (and, with --stand-in, of its starting tables,
    /// values 0..9; a world's chaser starts with the world's tables).
    #[arg(long, default_value_t = 1, value_parser = crate::num::int(0, u32::MAX))]
    seed: u32,
    /// Start from the tables of this Q-table file (a table it lacks stays as it was).
    #[arg(long)]
    tables: Option<PathBuf>,
    /// The robot's ID (= IR carrier), 0..=3 (stand-in body only: a world's chaser keeps its ID).
    #[arg(long, default_value_t = 0, value_parser = crate::num::int(0_u8, 3))]
    id: u8,
    /// Stop after this many control steps (default: run until interrupted).
    #[arg(long, value_parser = crate::num::int(0, u32::MAX))]
    steps: Option<u32>,
}

/// The first chaser of a simulated world as the emulator's body.
struct SimBody {
    world: World,
    index: usize,
}

impl Body for SimBody {
    fn sense(&mut self) -> Raw {
        self.world
            .robot(self.index)
            .map(|r| *r.raw())
            .unwrap_or_default()
    }
    fn act(&mut self, motor: MotorCommand) {
        // The index was checked when the body was made.
        let _ = self.world.set_manual(self.index, Some(motor));
    }
    fn advance(&mut self) {
        self.world.step();
    }
    fn describe(&self) -> String {
        format!(
            "simulated world `{}` (teachbots-sim), robot #{} of {}",
            self.world.scenario().name,
            self.index,
            self.world.robots().len()
        )
    }
}

fn serve<B: Body>(mut emu: Emulator<B>, a: &Args, scenario: &str) -> anyhow::Result<()> {
    let mut pty = Pty::open().context("cannot open a pseudo-terminal")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "teachbots emulate: robot on {}", pty.path)?;
    writeln!(
        out,
        "  chaser {} in `{scenario}`: {}; control step {STEP_MS} ms, speed x{}",
        emu.brain().id(),
        emu.body().describe(),
        a.speed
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
        .with_context(|| format!("emulated robot on {}", pty.path))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut rng = XorShift32::new(a.seed);
    let mut avoid = QTable::randomized(&mut rng, 9);
    let mut follow = QTable::randomized(&mut rng, 9);
    let from_file = match &a.tables {
        Some(p) => Some(teachbots_tables::load(p)?),
        None => None,
    };
    if a.stand_in {
        if let Some(t) = from_file {
            avoid = t.avoid.unwrap_or(avoid);
            follow = t.follow.unwrap_or(follow);
        }
        let brain = ChaserBrain::new(a.id, avoid, follow);
        let emu = Emulator::new(brain, DEFAULT_CONFIG, a.seed, StandIn::new());
        return serve(emu, &a, "stand-in");
    }
    let scenario = Scenario::resolve(&a.scenario)?;
    let world = World::new(&scenario)?;
    if world.step_ms() != STEP_MS {
        bail!(
            "scenario `{}`: control_step_ms is {}, the robot's firmware steps every {STEP_MS} ms",
            a.scenario,
            world.step_ms()
        );
    }
    let index = world
        .robots()
        .iter()
        .position(|r| r.kind() == Kind::Chaser)
        .with_context(|| format!("scenario `{}` has no chaser", a.scenario))?;
    let robot = world.robot(index)?;
    // The world's starting tables for that chaser, unless a file says otherwise.
    if let Some(b) = robot.chaser() {
        avoid = *b.avoid_table();
        follow = *b.follow_table();
    }
    if let Some(t) = from_file {
        avoid = t.avoid.unwrap_or(avoid);
        follow = t.follow.unwrap_or(follow);
    }
    let brain = ChaserBrain::new(robot.id(), avoid, follow);
    let cfg = *world.config();
    let emu = Emulator::new(brain, cfg, a.seed, SimBody { world, index });
    serve(emu, &a, &a.scenario)
}
