//! `teachbots reproduce` and `teachbots merge`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use teachbots_lab::reproduce::{self, Options};
use teachbots_lab::settings::{MAX_TRIALS, Settings};

use crate::num;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Shorter phases, 100 E4 trials, 4 seeds per E5 arm (a few seconds).
    #[arg(long)]
    quick: bool,
    /// Output folder (default: runs/<UTC time>/, e.g. runs/2026-12-12T22-55-01Z).
    #[arg(long)]
    out: Option<PathBuf>,
    /// E4 trials (default 1000; 100 with --quick; at most 1,000,000).
    #[arg(long, value_parser = num::int(0, MAX_TRIALS))]
    trials: Option<u32>,
    /// Worker threads (default: all cores; 1 to 1024).
    #[arg(long, value_parser = num::int(1_usize, 1024))]
    jobs: Option<usize>,
    /// The run's seed.
    #[arg(long, default_value_t = 1, value_parser = num::int(0, u64::MAX))]
    seed: u64,
    /// Run only every N-th E4 trial, starting at K: `K/N` (merge the folders afterwards).
    #[arg(long, value_parser = num::with(parse_shard))]
    shard: Option<(u32, u32)>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let shown = num::shown(s);
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{shown}: expected K/N, e.g. 0/4"))?;
    let k: u32 = k
        .trim()
        .parse()
        .map_err(|_| format!("K in {shown} is not a whole number up to {MAX_TRIALS}"))?;
    let n: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("N in {shown} is not a whole number up to {MAX_TRIALS}"))?;
    if n == 0 || k >= n || n > MAX_TRIALS {
        return Err(format!("{shown}: need 0 <= K < N <= {MAX_TRIALS}"));
    }
    Ok((k, n))
}

fn default_out() -> PathBuf {
    PathBuf::from("runs").join(crate::stamp())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(j) = a.jobs {
        rayon::ThreadPoolBuilder::new()
            .num_threads(j)
            .build_global()
            .context("setting up worker threads")?;
    }
    let mut settings = if a.quick {
        Settings::quick(a.seed)
    } else {
        Settings::full(a.seed)
    };
    if let Some(t) = a.trials {
        settings.trials = t;
    }
    let out = a.out.unwrap_or_else(default_out);
    let t0 = Instant::now();
    let written = reproduce::run(&Options {
        settings,
        out,
        shard: a.shard,
        quiet: a.quiet,
        quick: a.quick,
    })?;
    eprintln!(
        "wrote {} in {:.1} s",
        written.path.display(),
        t0.elapsed().as_secs_f64()
    );
    match written.summary {
        Some(s) => print!("{}", s.headlines()),
        None => eprintln!("merge the shard folders with: teachbots merge --out DIR SHARD_DIR..."),
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Where to write the combined report.
    #[arg(long)]
    out: PathBuf,
    /// The shard folders (`teachbots reproduce --shard K/N --out DIR`).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
}

pub fn merge(a: MergeArgs) -> anyhow::Result<()> {
    let written = reproduce::merge(&a.dirs, &a.out)?;
    eprintln!("wrote {}", written.path.display());
    if let Some(s) = written.summary {
        print!("{}", s.headlines());
    }
    Ok(())
}
