//! `firmware-report`: everything the firmware claims, measured on simavr.
//!
//! For each board, for the chaser's program (the JSON's figures) and the target's: flash and
//! static RAM (avr-size), the stack's high-water mark (SRAM painted before reset, the program
//! run through every protocol message, learning, button presses, the IR mailbox and an
//! EEPROM save), the protocol and the EEPROM records end to end ([`program`]); and on the two
//! probe images the differential test against the host brain with the cycles per control
//! step ([`probe`]). `--json` prints the JSON array; `--check` fails (exit 1) naming
//! every figure past its bar.
//!
//! Usage: `firmware-report [--json] [--check] [--steps N] [--seed S] [--dir firmware/target]
//! [--boards atmega16,atmega328p] [--profile CASE[:max]]` (`:max`: only the slowest step of
//! the case is profiled)

mod probe;
mod program;

use std::path::PathBuf;

use anyhow::{Context, bail, ensure};
use serde_json::json;
use teachbots_simavr::elf;

/// A board: its simavr core, clock and budget.
pub struct Board {
    pub name: &'static str,
    /// The simavr core of the programs and of the probes.
    pub mcu: &'static str,
    pub freq: u32,
    /// Bar: static RAM + stack peak.
    ram_bar: u32,
    /// The chip's own SRAM.
    sram: u32,
    /// Bar: the flash of every program: the chaser with the receiver pair (`<board>.elf`),
    /// with the tone detectors (`-tones.elf`), their teaching images (`-teach.elf`,
    /// `-teach-tones.elf`) and the target (on the atmega16 the ATmega8535's 8 KiB).
    flash_bar: u32,
    /// Goal: flash.
    flash_goal: u32,
    /// The control tick's interrupt vector (timer 2's compare match).
    pub tick_vector: &'static str,
}

const BOARDS: [Board; 2] = [
    Board {
        name: "atmega16",
        mcu: "atmega16",
        freq: 8_000_000,
        ram_bar: 512,
        sram: 1_024,
        flash_bar: 8_192,
        flash_goal: 8_192,
        tick_vector: "__vector_3",
    },
    Board {
        name: "atmega328p",
        mcu: "atmega328p",
        freq: 16_000_000,
        ram_bar: 2_048,
        sram: 2_048,
        flash_bar: 32_768,
        flash_goal: 32_768,
        tick_vector: "__vector_7",
    },
];

/// Bar and goal for the cycles of one brain step.
const CYCLES_BAR: u64 = 8_000;
/// Bar for the whole control step, tick interrupt to sleep: 2 ms, 16,000 cycles at the
/// ATmega16's 8 MHz (the ATmega328P's 16 MHz: 32,000; its ADC conversions take as long in
/// time, twice the cycles).
fn tick_bar(b: &Board) -> u64 {
    u64::from(b.freq) / 500
}
const CYCLES_GOAL: u64 = 3_000;
/// The byte the SRAM is painted with before the first instruction.
pub const PAINT: u8 = 0xA5;

struct Args {
    json: bool,
    check: bool,
    steps: u32,
    seed: u64,
    dir: PathBuf,
    boards: Vec<String>,
    /// Profile the brain steps of this case (cycles per function).
    profile: Option<String>,
}

fn args() -> anyhow::Result<Args> {
    let mut a = Args {
        json: false,
        check: false,
        steps: 12_000,
        seed: 0,
        dir: PathBuf::from("firmware/target"),
        boards: BOARDS.iter().map(|b| b.name.to_string()).collect(),
        profile: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(x) = it.next() {
        let mut val = |n: &str| it.next().with_context(|| format!("{n} needs a value"));
        match x.as_str() {
            "--json" => a.json = true,
            "--check" => a.check = true,
            "--steps" => a.steps = val("--steps")?.parse().context("--steps")?,
            "--seed" => a.seed = val("--seed")?.parse().context("--seed")?,
            "--dir" => a.dir = PathBuf::from(val("--dir")?),
            "--boards" => a.boards = val("--boards")?.split(',').map(String::from).collect(),
            "--profile" => a.profile = Some(val("--profile")?),
            _ => bail!("unknown argument {x} (see the source's header for the usage)"),
        }
    }
    if a.seed == 0 {
        a.seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)?
            .as_nanos() as u64
            | 1;
    }
    Ok(a)
}

fn stats(v: &[u64]) -> (u64, u64) {
    let mean = v
        .iter()
        .sum::<u64>()
        .checked_div(v.len() as u64)
        .unwrap_or(0);
    (mean, v.iter().copied().max().unwrap_or(0))
}

/// The budget checks of one program: flash and RAM against the board's bars.
fn budget(b: &Board, what: &str, flash: u32, ram: u32, stack: u32, failures: &mut Vec<String>) {
    let name = b.name;
    let flash_bar = b.flash_bar;
    if flash > flash_bar {
        failures.push(format!(
            "{name} {what}: flash_bytes = {flash} > {flash_bar} (bar)"
        ));
    }
    for (limit, why) in [(b.ram_bar, "bar"), (b.sram, "the chip's SRAM")] {
        if ram + stack > limit {
            failures.push(format!(
                "{name} {what}: ram_static_bytes + stack_peak_bytes = {ram} + {stack} = {} > {limit} ({why})",
                ram + stack
            ));
        }
    }
}

/// The cycle bars of a program's own run: its brain steps and its whole control steps.
fn program_cycles(b: &Board, what: &str, run: &program::Run, failures: &mut Vec<String>) {
    let name = b.name;
    if run.steps.0 == 0 || run.ticks.0 == 0 {
        failures.push(format!("{name} {what}: no steps timed"));
    }
    if run.steps.2 > CYCLES_BAR {
        failures.push(format!(
            "{name} {what}: step_cycles_max = {} > {CYCLES_BAR} (bar)",
            run.steps.2
        ));
    }
    if run.ticks.2 > tick_bar(b) {
        failures.push(format!(
            "{name} {what}: tick_cycles_max = {} > {} (bar: 2 ms)",
            run.ticks.2,
            tick_bar(b)
        ));
    }
}

fn main() -> anyhow::Result<()> {
    let a = args()?;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    eprintln!(
        "differential test seed {} (rerun with --seed {})",
        a.seed, a.seed
    );
    for name in &a.boards {
        let b = BOARDS
            .iter()
            .find(|b| b.name == name)
            .with_context(|| format!("unknown board {name}"))?;
        let elf_of = |what: &str| a.dir.join(format!("{name}{what}.elf"));
        let (chaser_elf, target_elf, tones_elf) = (elf_of(""), elf_of("-target"), elf_of("-tones"));
        let (teach_elf, teach_tones_elf) = (elf_of("-teach"), elf_of("-teach-tones"));
        for p in [
            &chaser_elf,
            &teach_elf,
            &teach_tones_elf,
            &target_elf,
            &tones_elf,
            &elf_of("-probe"),
            &elf_of("-probe-robot"),
        ] {
            ensure!(
                p.exists(),
                "{} is missing: run scripts/firmware build",
                p.display()
            );
        }
        let (text, data, bss) = elf::sizes(&chaser_elf)?;
        let (flash, ram) = (text + data, data + bss);
        let run = program::chaser(b, &chaser_elf, false)
            .with_context(|| format!("{name}: chaser program"))?;
        let stack = run.stack;
        budget(b, "chaser", flash, ram, stack, &mut failures);
        program_cycles(b, "chaser", &run, &mut failures);
        // The teaching images (captures and escape off), with the receiver pair and with the
        // tone detectors: the same programs but for their configuration, held to the flash bar
        // (their RAM and cycles are the chasers': the end-to-end run and the
        // processor-in-the-loop tests run them).
        let mut teach_sizes = [0; 2];
        for (size, (elf, what)) in teach_sizes.iter_mut().zip([
            (&teach_elf, "teach chaser"),
            (&teach_tones_elf, "teach tones chaser"),
        ]) {
            let (e_text, e_data, _) = elf::sizes(elf)?;
            *size = e_text + e_data;
            if *size > b.flash_bar {
                failures.push(format!(
                    "{name} {what}: flash_bytes = {size} > {} (bar)",
                    b.flash_bar
                ));
            }
        }
        let [teach_flash, teach_tones_flash] = teach_sizes;
        let (t_text, t_data, t_bss) = elf::sizes(&target_elf)?;
        let (t_flash, t_ram) = (t_text + t_data, t_data + t_bss);
        let t_run =
            program::target(b, &target_elf).with_context(|| format!("{name}: target program"))?;
        budget(b, "target", t_flash, t_ram, t_run.stack, &mut failures);
        program_cycles(b, "target", &t_run, &mut failures);
        // The chaser built with the tone detectors (the paper's real locator): the chaser's
        // bars.
        let (n_text, n_data, n_bss) = elf::sizes(&tones_elf)?;
        let (n_flash, n_ram) = (n_text + n_data, n_data + n_bss);
        let n_run = program::chaser(b, &tones_elf, true)
            .with_context(|| format!("{name}: chaser program with the tone detectors"))?;
        budget(
            b,
            "tones chaser",
            n_flash,
            n_ram,
            n_run.stack,
            &mut failures,
        );
        program_cycles(b, "tones chaser", &n_run, &mut failures);
        let d = probe::differential(b, &a.dir, a.steps, a.seed, a.profile.as_deref())
            .with_context(|| format!("{name}: differential test"))?;
        let mut means = serde_json::Map::new();
        let mut maxes = serde_json::Map::new();
        for case in [
            "chaser_learning",
            "chaser_test",
            "chaser_tones_learning",
            "chaser_tones_test",
            "target",
            "random_chaser",
            "random_target",
            "garbage_chaser",
        ] {
            let v = d.cycles.get(case).map_or(&[][..], |v| &v[..]);
            let (mean, max) = stats(v);
            if v.is_empty() {
                failures.push(format!("{name}: no {case} steps ran"));
            }
            // The bar is the robot's: the programs' own steps (their configuration, readings
            // as the robot takes them). Random configurations (the E5 switches), up to three
            // carriers and strengths no sensor can give are there to prove the brain exact and
            // panic-free on anything; their cycles are reported, not held to the bar.
            let robots = !case.starts_with("random") && case != "garbage_chaser";
            if robots && max > CYCLES_BAR {
                failures.push(format!(
                    "{name}: cycles_max.{case} = {max} > {CYCLES_BAR} (bar)"
                ));
            }
            if robots {
                means.insert(case.into(), json!(mean));
                maxes.insert(case.into(), json!(max));
            }
            if !a.json {
                let how = if robots {
                    "the robot program's step"
                } else if case.starts_with("random") {
                    "random configurations and inputs, 0-3 carriers: not held to the bar"
                } else {
                    "random configurations, strengths no sensor gives: not held to the bar"
                };
                println!(
                    "{name}: {case} ({how}): {} steps, cycles mean {mean}, max {max} (bar {CYCLES_BAR}, goal {CYCLES_GOAL})",
                    v.len()
                );
            }
        }
        if d.mismatches > 0 {
            failures.push(format!(
                "{name}: diff_mismatches = {} (seed {})",
                d.mismatches, a.seed
            ));
        }
        // Each of the three probe images runs at least `--steps` steps (whole episodes).
        if a.steps < 10_000 {
            failures.push(format!(
                "{name}: differential steps per probe image = {} < 10000",
                a.steps
            ));
        }
        if !a.json {
            for (what, r) in [("chaser", &run), ("target", &t_run)] {
                let (n, mean, max) = r.steps;
                println!(
                    "{name}: the {what} program's own brain steps on simavr (interrupts included): {n} steps, cycles mean {mean}, max {max} (bar {CYCLES_BAR})"
                );
                let (n, mean, max) = r.ticks;
                println!(
                    "{name}: the {what} program's whole control steps, tick interrupt to sleep: {n} steps, cycles mean {mean}, max {max} (bar {}: 2 ms)",
                    tick_bar(b)
                );
            }
            println!(
                "{name}: chaser program: flash {flash} B (bar {}, goal {}: margin {}), static RAM {ram} B, stack peak {stack} B, RAM in use {} of {} B",
                b.flash_bar,
                b.flash_goal,
                i64::from(b.flash_goal) - i64::from(flash),
                ram + stack,
                b.ram_bar
            );
            println!(
                "{name}: target program: flash {t_flash} B (bar {}, goal {}: margin {}), static RAM {t_ram} B, stack peak {} B, RAM in use {} of {} B",
                b.flash_bar,
                b.flash_goal,
                i64::from(b.flash_goal) - i64::from(t_flash),
                t_run.stack,
                t_ram + t_run.stack,
                b.ram_bar
            );
            println!(
                "{name}: chaser program with the tone detectors: flash {n_flash} B (bar {}, goal {}: margin {}), static RAM {n_ram} B, stack peak {} B, RAM in use {} of {} B; whole control steps: {} steps, cycles mean {}, max {}",
                b.flash_bar,
                b.flash_goal,
                i64::from(b.flash_goal) - i64::from(n_flash),
                n_run.stack,
                n_ram + n_run.stack,
                b.ram_bar,
                n_run.ticks.0,
                n_run.ticks.1,
                n_run.ticks.2
            );
            println!(
                "{name}: chaser program for teaching (captures and escape off): flash {teach_flash} B (bar {}, goal {}: margin {}); with the tone detectors {teach_tones_flash} B (margin {})",
                b.flash_bar,
                b.flash_goal,
                i64::from(b.flash_goal) - i64::from(teach_flash),
                i64::from(b.flash_goal) - i64::from(teach_tones_flash),
            );
            let [
                (robot_peak, robot_free),
                (tones_peak, tones_free),
                (generic_peak, generic_free),
            ] = d.stacks[..]
            else {
                bail!("three probe images");
            };
            println!(
                "{name}: probe images' stacks: robot {robot_peak} B ({robot_free} B to spare), robot with the tone detectors {tones_peak} B ({tones_free} B to spare), generic {generic_peak} B ({generic_free} B to spare)"
            );
            println!(
                "{name}: differential test: {} steps, {} mismatches, {} captures",
                d.steps, d.mismatches, d.captures
            );
            println!("{name}: largest symbols of the chaser program (avr-nm --size-sort):");
            for (size, ty, sym) in elf::largest(&chaser_elf, 15)? {
                println!("  {size:6} {ty} {sym}");
            }
        }
        rows.push(json!({
            "board": name,
            "flash_bytes": flash,
            "ram_static_bytes": ram,
            "stack_peak_bytes": stack,
            "cycles_mean": means,
            "cycles_max": maxes,
            "step_cycles_mean": run.steps.1,
            "step_cycles_max": run.steps.2,
            "tick_cycles_mean": run.ticks.1,
            "tick_cycles_max": run.ticks.2,
            "target_flash_bytes": t_flash,
            "target_ram_static_bytes": t_ram,
            "target_stack_peak_bytes": t_run.stack,
            "target_tick_cycles_mean": t_run.ticks.1,
            "target_tick_cycles_max": t_run.ticks.2,
            "teach_flash_bytes": teach_flash,
            "teach_tones_flash_bytes": teach_tones_flash,
            "tones_flash_bytes": n_flash,
            "tones_ram_static_bytes": n_ram,
            "tones_stack_peak_bytes": n_run.stack,
            "tones_tick_cycles_mean": n_run.ticks.1,
            "tones_tick_cycles_max": n_run.ticks.2,
            "diff_steps": d.steps,
            "diff_mismatches": d.mismatches,
        }));
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    for f in &failures {
        eprintln!("BUDGET: {f}");
    }
    if a.check && !failures.is_empty() {
        std::process::exit(1);
    }
    Ok(())
}
