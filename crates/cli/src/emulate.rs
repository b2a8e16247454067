//! `teachbots emulate`: the robot's firmware (the brain, the same code) on an emulated body,
//! answering the serial protocol on a pseudo-terminal whose path it prints.
//!
//! The body is the first chaser of a simulated world (`teachbots-sim`, a built-in scenario or
//! a scenario file): the emulated firmware sits in that robot's controller slot (an external
//! controller), so each control step it gets that robot's readings and what it returns —
//! wheels, lights, IR payload — is what the robot does and what the others hear; the robot
//! runs no brain of its own beside it. The world is stepped as a teaching session (the lab's
//! `Lesson`): the target moves as the training target does for a person teaching (set down in
//! front of the chaser every 5 to 10 s), and the teacher is whoever sends advice over the
//! serial line. `--stand-in` swaps in the link crate's stand-in body instead (a kinematic
//! chaser and one circling target, no simulator). The first lines printed say which body runs.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context as _, bail};
use teachbots_brain::{AvoidTable, ChaserBrain, DEFAULT_CONFIG, FollowTable, Output};
use teachbots_lab::avoidance::initial_avoid;
use teachbots_lab::lesson::{Lesson, Pupil, SimPupil, initial_follow};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::Nobody;
use teachbots_lab::trainer::Trainer;
use teachbots_link::emu::{
    Body, Emulator, OrbitArena, STEP_MS, SerialRobot, WorldSlot, serve as link_serve,
};
use teachbots_link::serial::Pty;
use teachbots_link::wire::Receiver;
use teachbots_sim::rng::{Stream, at, seed32_for};
use teachbots_sim::{ControlInput, Controller, ExternalController, Kind, Scenario, World};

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
    /// The session's root seed [default: the scenario's; 1 with --stand-in]: the world's
    /// placement and noise, the brain's random generator (the one the world's own brain would
    /// get), the training target and, with --stand-in, the starting tables (values 0..9; a
    /// world's chaser starts with the world's tables), by the one seed scheme.
    #[arg(long, value_parser = crate::num::int(0, u64::MAX))]
    seed: Option<u64>,
    /// Start from the tables of this Q-table file (a table it lacks stays as it was).
    #[arg(long)]
    tables: Option<PathBuf>,
    /// The robot's ID (= IR carrier), 0..=3 (stand-in body only: a world's chaser keeps its ID).
    #[arg(long, default_value_t = 0, value_parser = crate::num::int(0_u8, 3))]
    id: u8,
    /// Stop after this many control steps (default: run until interrupted).
    #[arg(long, value_parser = crate::num::int(0, u32::MAX))]
    steps: Option<u32>,
    /// Run this robot program's ELF (built by `scripts/firmware build`) on a simulated AVR
    /// (simavr) in the world's chaser instead of the emulated firmware: processor in the loop,
    /// its UART on the pty. The image must run with the scenario's sensor model, control step
    /// and brain settings, else it is refused, naming what differs: firmware/target/<board>-
    /// teach.elf fits follow-training, <board>.elf a scenario with the default settings
    /// (multi-target). Needs a teachbots built with `--features avr`.
    #[arg(long, conflicts_with = "stand_in")]
    firmware: Option<PathBuf>,
    /// With --firmware: keep the simulated chip's EEPROM in this file (read at start if it
    /// exists, written whenever the program saves), so taught tables survive a restart as on
    /// a robot switched off and on. A new file starts with the world's (or --tables') tables.
    #[arg(long, requires = "firmware")]
    eeprom: Option<PathBuf>,
}

/// What `--firmware` says on a teachbots built without the simavr harness.
#[cfg(not(feature = "avr"))]
pub const NO_AVR: &str = "this teachbots was built without the AVR simulator. Install Debian's simavr, libsimavr-dev, gcc-avr and avr-libc (`sudo apt-get install simavr libsimavr-dev gcc-avr avr-libc`; scripts/test does it) and build with `cargo build --release --features avr`; the images come from `scripts/firmware build`";

/// The emulated firmware in a world robot's controller slot.
#[derive(Clone, Debug)]
struct Firmware(Emulator<WorldSlot>);

impl ExternalController for Firmware {
    fn control_step(&mut self, input: ControlInput<'_>) -> Output {
        self.0.firmware_step(input.now_ms, input.raw, input.advice)
    }
    fn brain(&self) -> Option<&ChaserBrain> {
        Some(self.0.brain())
    }
    fn brain_mut(&mut self) -> Option<&mut ChaserBrain> {
        Some(self.0.brain_mut())
    }
    fn describe(&self) -> String {
        "the emulated firmware (the brain behind the serial protocol)".into()
    }
}

/// A simulated world stepped as a teaching session, the firmware in its chaser's slot.
pub(crate) struct SimHost {
    lesson: Lesson<SimPupil>,
    index: usize,
}

impl SimHost {
    fn firmware(&mut self) -> Option<&mut Emulator<WorldSlot>> {
        let i = self.index;
        let w = self.lesson.pupil_mut().world_mut();
        w.external_mut::<Firmware>(i).map(|f| &mut f.0)
    }

    fn describe(&self) -> String {
        let w = self.lesson.pupil().world();
        format!(
            "simulated world `{}` (teachbots-sim), robot #{} of {}, the firmware in its controller slot",
            w.scenario().name,
            self.index,
            w.robots().len()
        )
    }
}

impl SerialRobot for SimHost {
    fn control_step(&mut self) {
        // The teacher is at the other end of the serial line: its advice reaches the firmware
        // directly, so the session holds no button of its own.
        if let Err(e) = self.lesson.step(&mut Nobody) {
            eprintln!("teachbots emulate: {e}");
        }
    }
    fn receive(&mut self, rx: &mut Receiver, bytes: &[u8], out: &mut Vec<u8>) {
        if let Some(f) = self.firmware() {
            f.receive(rx, bytes, out);
        }
    }
}

fn serve(
    robot: &mut dyn SerialRobot,
    a: &Args,
    id: u8,
    scenario: &str,
    body: &str,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let mut pty = Pty::open().context("cannot open a pseudo-terminal")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "teachbots emulate: robot on {}", pty.path)?;
    writeln!(
        out,
        "  chaser {id} in `{scenario}`: {body}; control step {STEP_MS} ms, speed x{}",
        a.speed
    )?;
    writeln!(
        out,
        "  try: teachbots robot --port {} hello   (Ctrl-C stops)",
        pty.path
    )?;
    out.flush()?;
    drop(out);
    link_serve(robot, &mut pty.master, a.speed, stop, a.steps)
        .with_context(|| format!("emulated robot on {}", pty.path))
}

/// The brain generator's seed of robot `index` in a world of root seed `root` at its first
/// trial: what the world gives its own brain there.
pub(crate) fn brain_seed(root: u64, index: usize) -> u32 {
    seed32_for(root, Stream::Brain, at(0, index as u32))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let from_file = match &a.tables {
        Some(p) => Some(teachbots_tables::load(p)?),
        None => None,
    };
    if a.stand_in {
        let root = a.seed.unwrap_or(1);
        let (mut avoid, mut follow) = (initial_avoid(root, 0), initial_follow(root, 0));
        if let Some(t) = from_file {
            avoid = t.avoid.unwrap_or(avoid);
            follow = t.follow.unwrap_or(follow);
        }
        let brain = ChaserBrain::new(a.id, avoid, follow);
        let seed = brain_seed(root, 0);
        let mut emu = Emulator::new(brain, DEFAULT_CONFIG, seed, OrbitArena::new());
        let body = emu.body().describe();
        return serve(
            &mut emu,
            &a,
            a.id,
            "stand-in",
            &body,
            &AtomicBool::new(false),
        );
    }
    let mut scenario = Scenario::resolve(&a.scenario)?;
    if let Some(seed) = a.seed {
        scenario.seed = seed;
    }
    if let Some(elf) = &a.firmware {
        return on_chip(&a, &scenario, from_file.as_ref(), elf);
    }
    let mut host = world_host(&scenario, from_file.as_ref())?;
    let id = host.lesson.pupil().world().robots()[host.index].id();
    let body = host.describe();
    serve(
        &mut host,
        &a,
        id,
        &a.scenario,
        &body,
        &AtomicBool::new(false),
    )
}

/// `--firmware ELF`: the robot program on a simulated AVR in the first chaser's slot of a
/// world of `scenario`, its EEPROM holding the world's tables (or those of `tables`, or the
/// --eeprom file's), stepped as a teaching session with the trainer as for a person, in test
/// mode as a robot switched on.
#[cfg(feature = "avr")]
fn on_chip(
    a: &Args,
    scenario: &Scenario,
    tables: Option<&teachbots_tables::Tables>,
    elf: &std::path::Path,
) -> anyhow::Result<()> {
    use std::sync::Arc;
    let mut world = World::new(scenario)?;
    let index = world
        .robots()
        .iter()
        .position(|r| r.kind() == Kind::Chaser)
        .with_context(|| format!("scenario `{}` has no chaser", scenario.name))?;
    let robot = world.robot(index)?;
    let id = robot.id();
    if id != teachbots_simavr::pil::CHASER_ID {
        bail!(
            "scenario `{}`: its first chaser has ID {id}, the robot program's is {} (crates/onboard/src/cal.rs)",
            scenario.name,
            teachbots_simavr::pil::CHASER_ID
        );
    }
    let (avoid, follow) = start_tables(robot, tables);
    let what = crate::avr::put_chip(&mut world, index, elf, &avoid, &follow, a.eeprom.as_deref())?;
    let training = LabSections::of(scenario)?.training.for_a_person();
    let trainer = Trainer::new(training, scenario.seed);
    let mut pupil = SimPupil::new(world, None, Some(trainer))?;
    pupil.set_learning(false)?;
    let stop = Arc::new(AtomicBool::new(false));
    let mut host = crate::avr::AvrHost {
        lesson: Lesson::new(pupil),
        index,
        eeprom: a.eeprom.clone().map(|p| (p, Vec::new())),
        stop: stop.clone(),
    };
    let body = format!(
        "simulated world `{}`, robot #{index}: {what} in its controller slot (processor in the loop)",
        scenario.name
    );
    serve(&mut host, a, id, &a.scenario, &body, &stop)?;
    host.check()
}

#[cfg(not(feature = "avr"))]
fn on_chip(
    _: &Args,
    _: &Scenario,
    _: Option<&teachbots_tables::Tables>,
    elf: &std::path::Path,
) -> anyhow::Result<()> {
    bail!("--firmware {}: {NO_AVR}", elf.display())
}

/// The world's starting tables for its chaser `robot`, each unless `tables` holds one.
fn start_tables(
    robot: &teachbots_sim::Robot,
    tables: Option<&teachbots_tables::Tables>,
) -> (AvoidTable, FollowTable) {
    let avoid = *robot.avoid_table();
    let follow = robot
        .follow_table()
        .copied()
        .unwrap_or_else(FollowTable::zeroed);
    match tables {
        Some(t) => (t.avoid.unwrap_or(avoid), t.follow.unwrap_or(follow)),
        None => (avoid, follow),
    }
}

/// The firmware in the first chaser's slot of a world of `scenario` (its seed the session's
/// root), starting from the world's tables or those of `tables`, in test mode as a robot
/// switched on is, stepped once (so that there is always a report).
pub(crate) fn world_host(
    scenario: &Scenario,
    tables: Option<&teachbots_tables::Tables>,
) -> anyhow::Result<SimHost> {
    let root = scenario.seed;
    let name = &scenario.name;
    let mut world = World::new(scenario)?;
    if world.step_ms() != STEP_MS {
        bail!(
            "scenario `{name}`: control_step_ms is {}, the robot's firmware steps every {STEP_MS} ms",
            world.step_ms()
        );
    }
    let index = world
        .robots()
        .iter()
        .position(|r| r.kind() == Kind::Chaser)
        .with_context(|| format!("scenario `{name}` has no chaser"))?;
    let robot = world.robot(index)?;
    let (avoid, follow) = start_tables(robot, tables);
    let brain = ChaserBrain::new(robot.id(), avoid, follow);
    let cfg = *world.config();
    let fw = Firmware(Emulator::in_world(brain, cfg, brain_seed(root, index)));
    world.set_controller(index, Controller::External(Box::new(fw)))?;
    let training = LabSections::of(scenario)?.training.for_a_person();
    let trainer = Trainer::new(training, root);
    let mut pupil = SimPupil::new(world, None, Some(trainer))?;
    // The firmware starts in test mode, as a robot switched on does: `robot mode learn`.
    pupil.set_learning(false)?;
    let mut host = SimHost {
        lesson: Lesson::new(pupil),
        index,
    };
    SerialRobot::control_step(&mut host);
    Ok(host)
}
