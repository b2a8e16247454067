//! `teachbots reproduce` and `teachbots merge`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, bail};
use teachbots_lab::experiments::Settings;
use teachbots_lab::reproduce::{self, Options};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Shorter phases, 100 E4 trials, 4 seeds per E5 arm (about a minute).
    #[arg(long)]
    quick: bool,
    /// Output folder (default: runs/<timestamp>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// E4 trials (default 1000; 100 with --quick).
    #[arg(long)]
    trials: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run only every N-th E4 trial, starting at K: `K/N` (merge the folders afterwards).
    #[arg(long, value_parser = parse_shard)]
    shard: Option<(u32, u32)>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 0/4")?;
    let k: u32 = k
        .trim()
        .parse()
        .map_err(|_| format!("K in {s:?} is not a number"))?;
    let n: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("N in {s:?} is not a number"))?;
    if n == 0 || k >= n {
        return Err(format!("{s:?}: need 0 <= K < N"));
    }
    Ok((k, n))
}

fn default_out() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("runs").join(format!("{secs}"))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(j) = a.jobs {
        if j == 0 {
            bail!("--jobs must be at least 1");
        }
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
    let path = reproduce::run(&Options {
        settings,
        out: out.clone(),
        shard: a.shard,
        quiet: a.quiet,
        quick: a.quick,
    })?;
    eprintln!(
        "wrote {} in {:.1} s",
        path.display(),
        t0.elapsed().as_secs_f64()
    );
    if a.shard.is_some() {
        eprintln!("merge the shard folders with: teachbots merge --out DIR SHARD_DIR...");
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
    let path = reproduce::merge(&a.dirs, &a.out)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}
