//! `teachbots reproduce` and `teachbots merge`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use teachbots_lab::experiments::{MAX_TRIALS, Settings};
use teachbots_lab::reproduce::{self, Options};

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
        return Ok(());
    }
    print_headlines(&out.join("summary.json"))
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
    print_headlines(&a.out.join("summary.json"))
}

/// The headline numbers on the terminal: E3's criterion times and the paper's Table I beside ours.
fn print_headlines(summary: &std::path::Path) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(summary)
        .with_context(|| format!("reading {}", summary.display()))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("reading {}", summary.display()))?;
    let secs = |v: &serde_json::Value| {
        v.as_f64()
            .map(|x| format!("{x:.1} s"))
            .unwrap_or_else(|| "not reached".into())
    };
    println!("E3 follow criterion (greedy policy = expert's in all 9 states):");
    for t in ["scripted", "simulated_human", "none"] {
        println!("  {t:<16} {}", secs(&s["e3"]["criterion_seconds"][t]));
    }
    let e4 = &s["e4"];
    if e4.is_object() {
        println!("E4 time to capture all four targets (paper's Table I beside ours):");
        println!("  {:<10} {:>8} {:>12}", "iteration", "paper", "ours");
        for i in 0..6 {
            println!(
                "  {:<10} {:>8} {:>12}",
                i + 1,
                format!("{} s", e4["paper_table_i_s"][i]),
                secs(&e4["first_six_s"][i])
            );
        }
        println!(
            "  {} trials: mean {}, median {}, min {}, max {}, 95 % CI [{:.1}, {:.1}] s, {} unfinished; learned/expert {:.2}",
            e4["trials"],
            secs(&e4["mean_s"]),
            secs(&e4["median_s"]),
            secs(&e4["min_s"]),
            secs(&e4["max_s"]),
            e4["ci95_s"][0].as_f64().unwrap_or(f64::NAN),
            e4["ci95_s"][1].as_f64().unwrap_or(f64::NAN),
            e4["unfinished"],
            e4["expert_ratio"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
