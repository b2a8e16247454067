//! `teachbots emulate`: the robot's program on an emulated body, answering the serial
//! protocol on a pseudo-terminal whose path it prints.
//!
//! The program is the firmware's own (`teachbots-onboard`'s `Robot`, the brain inside it):
//! compiled for the host ([`teachbots_chip::HostChip`]), or with `--firmware ELF` its AVR
//! image on simavr (processor in the loop). Either answers the protocol with the robot's own
//! code, byte for byte what the robot answers. The body is the first chaser of a simulated
//! world (`teachbots-sim`, a built-in scenario or a scenario file): the program sits in that
//! robot's controller slot ([`ChipController`]), so each control step it gets that robot's
//! readings as its pins and ADC would (quantised to ADC counts), and what its pins do —
//! wheels, lights, IR payload — is what the robot does and what the others hear; the robot
//! runs no brain of its own beside it. The world is stepped as a teaching session (the lab's
//! `Lesson`): the target moves as the training target does for a person teaching (set down in
//! front of the chaser every few seconds), and the teacher is whoever sends advice over the
//! serial line. `--scenario stand-in` is a small world for trying the link (one target in an
//! empty square). The first lines printed say what runs.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context as _, bail};
use teachbots_brain::{AvoidTable, FollowTable};
use teachbots_chip::{
    CHASER_ID, Chip, ChipController, MemEeprom, STEP_MS, SerialRobot, host_chip_for,
    serve as chip_serve,
};
use teachbots_lab::lesson::{Lesson, Pupil as _, SimPupil};
use teachbots_lab::sections::LabSections;
use teachbots_lab::teacher::Nobody;
use teachbots_lab::trainer::Trainer;
use teachbots_link::serial::Pty;
use teachbots_link::wire::TableImage;
use teachbots_sim::{Controller, Kind, Scenario, World};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The world the robot lives in: a built-in scenario name (`stand-in`: one target in an
    /// empty square, for trying the link) or a scenario file. The emulated robot is its first
    /// chaser, which must have the program's ID (0). The program that runs is the one of the
    /// chaser's four builds whose settings are the scenario's (`follow-training`: the image
    /// for teaching).
    #[arg(long, default_value = "follow-training")]
    scenario: String,
    /// Pace: real time × S (0.1..=100).
    #[arg(long, default_value_t = 1.0, value_parser = crate::num::float(0.1, 100.0))]
    speed: f64,
    /// The session's root seed [default: the scenario's]: the world's placement and noise and
    /// the training target, by the one seed scheme. The program keeps its own random
    /// generator, as a robot does.
    #[arg(long, value_parser = crate::num::int(0, u64::MAX))]
    seed: Option<u64>,
    /// Start from the tables of this Q-table file (a table it lacks stays the world's): they
    /// are written into the program's EEPROM, as if saved on the robot.
    #[arg(long)]
    tables: Option<PathBuf>,
    /// Stop after this many control steps (default: run until interrupted).
    #[arg(long, value_parser = crate::num::int(0, u32::MAX))]
    steps: Option<u32>,
    /// Run this robot program's ELF (built by `scripts/firmware build`) on a simulated AVR
    /// (simavr) instead of the program's host build: processor in the loop, its UART on the
    /// pty. The image must run with the scenario's sensor model, control step and brain
    /// settings, else it is refused, naming what differs: firmware/target/<board>-teach.elf
    /// fits follow-training, <board>.elf a scenario with the default settings (multi-target).
    /// Needs a teachbots built with `--features avr`.
    #[arg(long)]
    firmware: Option<PathBuf>,
    /// Keep the program's EEPROM in this file (read at start if it exists, written whenever
    /// the program saves), so taught tables survive a restart as on a robot switched off and
    /// on. A new file starts with the world's (or --tables') tables.
    #[arg(long)]
    eeprom: Option<PathBuf>,
}

/// What `--firmware` says on a teachbots built without the simavr harness.
#[cfg(not(feature = "avr"))]
pub const NO_AVR: &str = "this teachbots was built without the AVR simulator. Install Debian's simavr, libsimavr-dev, gcc-avr and avr-libc (`sudo apt-get install simavr libsimavr-dev gcc-avr avr-libc`; scripts/test does it) and build with `cargo build --release --features avr`; the images come from `scripts/firmware build`";

/// The EEPROM a program starts with: the file's (if it exists), else the firmware's record of
/// these tables.
pub(crate) fn start_eeprom(
    file: Option<&Path>,
    avoid: &AvoidTable,
    follow: &FollowTable,
) -> anyhow::Result<MemEeprom> {
    let Some(p) = file.filter(|p| p.exists()) else {
        return Ok(MemEeprom::with_tables(&TableImage::of(avoid, follow)));
    };
    let bytes = std::fs::read(p)
        .with_context(|| format!("cannot read the EEPROM image {}", p.display()))?;
    let want = usize::from(teachbots_chip::EEPROM_BYTES);
    if bytes.len() != want {
        bail!(
            "{}: an EEPROM image of {} bytes, the robot program's is {want}",
            p.display(),
            bytes.len()
        );
    }
    Ok(MemEeprom(bytes))
}

/// Put `chip` in robot `index`'s controller slot, refused with what differs unless its
/// program runs with the world's sensor model, control step and brain settings; says what
/// runs. `line` — the chip's UART goes to a serial line (another host on it): the world's
/// jumps do not reach the chip; else they do, as a jumped request on its UART
/// (`ChipController::told_of_jumps`), as the world's own chasers take them.
pub(crate) fn put(
    world: &mut World,
    index: usize,
    chip: Box<dyn Chip>,
    line: bool,
) -> anyhow::Result<String> {
    let c = ChipController::fitted(chip, world)?;
    let c = if line { c } else { c.told_of_jumps() };
    let what = teachbots_sim::ExternalController::describe(&c);
    world.set_controller(index, Controller::External(Box::new(c)))?;
    Ok(what)
}

/// A world stepped as a teaching session with a chip in its chaser's slot; the serial line
/// goes to the chip's UART.
pub(crate) struct ChipHost {
    pub lesson: Lesson<SimPupil>,
    pub index: usize,
    /// The chip's EEPROM is kept in this file (written whenever it changes).
    pub eeprom: Option<(PathBuf, Vec<u8>)>,
    /// Set when the chip stops (then the serving ends and [`ChipHost::check`] says why).
    pub stop: Arc<AtomicBool>,
}

impl ChipHost {
    fn chip(&mut self) -> Option<&mut ChipController> {
        let i = self.index;
        self.lesson
            .pupil_mut()
            .world_mut()
            .external_mut::<ChipController>(i)
    }

    /// Fail if the chip stopped.
    pub fn check(&self) -> anyhow::Result<()> {
        let w = self.lesson.pupil().world();
        match w
            .external::<ChipController>(self.index)
            .and_then(ChipController::fault)
        {
            Some(f) => bail!("the simulated chip stopped: {f}"),
            None => Ok(()),
        }
    }

    /// Write the chip's EEPROM to its file if it changed (temporary file, then rename).
    fn keep_eeprom(&mut self) -> anyhow::Result<()> {
        let Some(bytes) = self.chip().map(|c| c.chip().eeprom()) else {
            return Ok(());
        };
        let Some((path, last)) = self.eeprom.as_mut() else {
            return Ok(());
        };
        if *last == bytes {
            return Ok(());
        }
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, &bytes)
            .and_then(|()| std::fs::rename(&tmp, &*path))
            .with_context(|| format!("cannot write the EEPROM image {}", path.display()))?;
        *last = bytes;
        Ok(())
    }
}

impl SerialRobot for ChipHost {
    fn control_step(&mut self) {
        // The teacher is at the other end of the serial line: its advice reaches the program
        // directly, so the session holds no button of its own.
        if let Err(e) = self.lesson.step(&mut Nobody) {
            eprintln!("teachbots emulate: {e}");
        }
        if self.check().is_err() {
            self.stop.store(true, Ordering::Relaxed);
        }
        if let Err(e) = self.keep_eeprom() {
            eprintln!("teachbots emulate: {e:#}");
            self.stop.store(true, Ordering::Relaxed);
        }
    }
    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        if let Some(c) = self.chip() {
            c.chip_mut().uart_send(bytes);
            out.extend(c.chip_mut().uart_take());
        }
    }
    fn sent(&mut self, out: &mut Vec<u8>) {
        if let Some(c) = self.chip() {
            out.extend(c.chip_mut().uart_take());
        }
    }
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

/// A world of `scenario` (its seed the session's root) with the robot program in its first
/// chaser's slot — the AVR image `elf` on simavr, or else the host build that fits the
/// scenario — its EEPROM the `eeprom` file's or holding the world's tables (or those of
/// `tables`); stepped as a teaching session with the training target as for a person, in
/// test mode as a robot switched on, stepped once (so that there is always a report). Also
/// says what runs.
pub(crate) fn chip_host(
    scenario: &Scenario,
    tables: Option<&teachbots_tables::Tables>,
    elf: Option<&Path>,
    eeprom: Option<&Path>,
) -> anyhow::Result<(ChipHost, String)> {
    let name = &scenario.name;
    let mut world = World::new(scenario)?;
    let index = world
        .robots()
        .iter()
        .position(|r| r.kind() == Kind::Chaser)
        .with_context(|| format!("scenario `{name}` has no chaser"))?;
    let robot = world.robot(index)?;
    let id = robot.id();
    if id != CHASER_ID {
        bail!(
            "scenario `{name}`: its first chaser has ID {id}, the robot program's is {CHASER_ID} (crates/onboard/src/cal.rs)"
        );
    }
    let (avoid, follow) = start_tables(robot, tables);
    let e = start_eeprom(eeprom, &avoid, &follow)?;
    let chip = match elf {
        Some(elf) => crate::avr::load_chip(elf, &e)?,
        None => host_chip_for(&world, e)?,
    };
    let what = put(&mut world, index, chip, true)?;
    let training = LabSections::of(scenario)?.training.for_a_person();
    let trainer = Trainer::new(training, scenario.seed);
    let mut pupil = SimPupil::new(world, None, Some(trainer))?;
    // The program starts in test mode, as a robot switched on does: `robot mode learn`.
    pupil.set_learning(false)?;
    let mut host = ChipHost {
        lesson: Lesson::new(pupil),
        index,
        eeprom: eeprom.map(|p| (p.to_path_buf(), Vec::new())),
        stop: Arc::new(AtomicBool::new(false)),
    };
    host.control_step();
    host.check()?;
    Ok((host, what))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let from_file = match &a.tables {
        Some(p) => Some(teachbots_tables::load(p)?),
        None => None,
    };
    let mut scenario = Scenario::resolve(&a.scenario)?;
    if let Some(seed) = a.seed {
        scenario.seed = seed;
    }
    let (mut host, what) = chip_host(
        &scenario,
        from_file.as_ref(),
        a.firmware.as_deref(),
        a.eeprom.as_deref(),
    )?;
    let kind = if a.firmware.is_some() {
        " (processor in the loop)"
    } else {
        ""
    };
    let mut pty = Pty::open().context("cannot open a pseudo-terminal")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "teachbots emulate: robot on {}", pty.path)?;
    writeln!(
        out,
        "  chaser {CHASER_ID} in `{}`: simulated world (teachbots-sim), robot #{}: {what} in its controller slot{kind}; control step {STEP_MS} ms, speed x{}",
        scenario.name, host.index, a.speed
    )?;
    writeln!(
        out,
        "  try: teachbots robot --port {} hello   (Ctrl-C stops)",
        pty.path
    )?;
    out.flush()?;
    drop(out);
    let stop = host.stop.clone();
    chip_serve(&mut host, &mut pty.master, a.speed, &stop, a.steps)
        .with_context(|| format!("emulated robot on {}", pty.path))?;
    host.check()
}
