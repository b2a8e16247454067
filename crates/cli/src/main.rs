//! `teachbots`: parse, validate, dispatch — nothing else (each command lives in its module).
//!
//! Exit codes: 0 ok, 1 failure, 2 usage error (clap's own).

mod avr;
mod bench;
mod bench_brain;
mod bench_firmware;
mod bench_lab;
mod bench_learning;
mod e3_chip;
mod emulate;
mod export;
mod num;
mod report;
mod reproduce;
mod robot;
mod run;
mod scenario;
mod teach;

/// The current UTC time for a folder name: `2026-12-12T22-55-01Z` (RFC 3339 with `-` for `:`,
/// which some file systems refuse).
fn stamp() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now())
        .to_string()
        .replace(':', "-")
}

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Small robots that learn by integer Q-learning, and a person who teaches them.
///
/// A chaser robot learns to follow a target from a teacher who watches its lights and picks
/// its actions; a team of chasers then tracks and captures a team of wandering targets.
#[derive(Parser, Debug)]
#[command(
    name = "teachbots",
    version,
    about,
    long_about,
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Convert a Q-table file for a firmware build (C header, Rust const) or re-check it (JSON).
    ///
    /// FILE is a teachbots Q-table JSON file; `builtin:expert` gives the expert follow table.
    /// The file is checked (format, version, shape, range, checksum) before anything is
    /// written.
    Export(export::Args),
    /// The built-in scenarios: list them, or print one's TOML to copy and edit.
    #[command(subcommand)]
    Scenario(scenario::Command),
    /// Run a scenario and write its trails (CSV), a summary (JSON) and pictures (PNG, SVG).
    Run(run::Args),
    /// Re-run the paper's experiments E1–E5 and write a report with figures.
    ///
    /// Writes report.md, summary.json, figures/, data/, tables/ and the scenarios used to the
    /// output folder. `--quick` takes a few seconds; the full run under a minute (release
    /// build, 2 cores).
    Reproduce(reproduce::Args),
    /// Combine the folders of a sharded `reproduce --shard K/N` into one report.
    Merge(reproduce::MergeArgs),
    /// Turn a recorded teaching session (a `teach --session` folder) into the lab's E3 table
    /// and figures for it: criterion time, states met, like expert, a 2-minute test, the track.
    Report(report::Args),
    /// What the chip's quantisation changes in E3: the simulated human teaching the
    /// simulator's brain (float sensors), the robot program on the chip's readings (host
    /// build), and the AVR image on simavr (`--features avr`).
    E3Chip(e3_chip::Args),
    /// Benchmarks that print their figures (medians, ratios, instruction counts).
    #[command(subcommand)]
    Bench(BenchTarget),
    /// Run the robot's firmware (the brain) on an emulated body behind a pseudo-terminal.
    ///
    /// Prints the pseudo-terminal's path; `teachbots robot --port PATH ...` talks to it as
    /// to a real robot on a serial port.
    Emulate(emulate::Args),
    /// Talk to a robot over a serial port: hello, mode, advice, state, Q-tables, teaching.
    Robot(robot::Args),
    /// Teach the chaser yourself in the browser: serves a local page and prints its URL.
    ///
    /// The session (a log of every step and a Q-table checkpoint) is written to --session
    /// continuously; --resume continues it exactly. Ctrl-C writes learned.json there.
    Teach(teach::Args),
}

#[derive(Subcommand, Debug)]
enum BenchTarget {
    /// One chaser control step: wall time and callgrind instruction count, RAM state.
    Brain(bench_brain::Args),
    /// The lab's numbers to reach: follow criterion times, E4 wall time, reproduce --quick.
    Lab(bench_lab::Args),
    /// Self-taught avoidance seed by seed: E1 contacts, E2 greedy rewards, E4 with the run's
    /// own tables against the hand-written ones, and their distribution over the seeds.
    Learning(bench_learning::Args),
    /// Processor in the loop: real-time factor and simulated MHz of the AVR images in the
    /// teaching world (`--features avr`).
    Firmware(bench_firmware::Args),
    #[command(flatten)]
    Sim(bench::Command),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("teachbots: error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Export(a) => export::run(a),
        Command::Scenario(c) => scenario::run(c),
        Command::Run(a) => run::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Merge(a) => reproduce::merge(a),
        Command::Report(a) => report::run(a),
        Command::E3Chip(a) => e3_chip::run(a),
        Command::Bench(BenchTarget::Brain(a)) => bench_brain::run(a),
        Command::Bench(BenchTarget::Lab(a)) => bench_lab::run(a),
        Command::Bench(BenchTarget::Learning(a)) => bench_learning::run(a),
        Command::Bench(BenchTarget::Firmware(a)) => bench_firmware::run(a),
        Command::Bench(BenchTarget::Sim(c)) => bench::run(c),
        Command::Emulate(a) => emulate::run(a),
        Command::Robot(a) => robot::run(a),
        Command::Teach(a) => teach::run(a),
    }
}

#[cfg(test)]
mod tests {
    use clap::{CommandFactory, Parser};

    use super::Cli;

    /// Every command parses with its defaults: a value parser whose type differs from its
    /// field's panics here, not in a user's hands.
    #[test]
    fn every_command_parses_its_defaults() {
        Cli::command().debug_assert();
        for args in [
            &["run", "open", "--out", "x"][..],
            &[
                "run", "open", "--out", "x", "--pace", "2", "--seed", "3", "--trial", "1",
            ],
            &[
                "reproduce",
                "--trials",
                "10",
                "--jobs",
                "2",
                "--shard",
                "1/4",
            ],
            &["merge", "--out", "x", "a", "b"],
            &["emulate", "--steps", "5"],
            &["robot", "--port", "p", "advise", "stop", "--hold-ms", "5"],
            &["teach", "--speed", "2"],
            &["bench", "sim", "--threads", "1"],
            &["bench", "brain"],
            &["bench", "lab"],
            &["export", "builtin:expert"],
            &["scenario", "list"],
        ] {
            let argv = std::iter::once("teachbots").chain(args.iter().copied());
            if let Err(e) = Cli::try_parse_from(argv) {
                panic!("{args:?}: {e}");
            }
        }
    }
}
