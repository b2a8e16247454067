//! `teachbots reproduce`: E1–E5 from one command, into one folder that anyone can rerun.
//!
//! A run writes everything E4's trials do not depend on (E1–E3, E5, the figures of tracks) and
//! its share of E4's trials into `shard.json`; the report (`report.md`, `summary.json`, the E4
//! figures and tables) is then made from the shard files alone. An unsharded run is one shard
//! of one, so `teachbots merge` over N shard folders gives exactly the report of the unsharded
//! run with the same seed (wall-clock times live apart, in `timing.json`).
//!
//! This file runs the experiments in order and draws their figures; [`summary`] holds the
//! headline numbers (`summary.json`, the report's figures, the lines the CLI prints), `files`
//! writes the tables and the data, `markdown` the report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::json;
use teachbots_sim::{Scenario, render};

use crate::ablations::{Ablation, ablations};
use crate::avoidance::AvoidResult;
use crate::follow::{Arm, TeachResult, TeacherKind, teach};
use crate::multi_target::{Trial, multi_target, summarize_e4};
use crate::plot::{self, Series};
use crate::progress::Progress;
use crate::settings::{
    MAX_TRIALS, Part, Settings, follow_training_tones, follow_training_tones_text, with_seed,
};
use crate::yardstick::TRIALS;

mod files;
mod markdown;
pub mod summary;

pub use summary::Summary;

pub(crate) use files::{file_err, write, write_png_bytes};
pub(crate) use markdown::{opt_s, test_cells};

/// What can go wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// The simulator refused.
    #[error(transparent)]
    Sim(#[from] teachbots_sim::SimError),
    /// A scenario could not be read.
    #[error(transparent)]
    Scenario(#[from] teachbots_sim::ScenarioError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A table file.
    #[error(transparent)]
    Table(#[from] teachbots_tables::TableError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Shards that do not belong together.
    #[error("merge: {0}")]
    Merge(String),
    /// A shard file that cannot be right (edited, or from another version).
    #[error("{path}: {field}: {message}")]
    Shard {
        /// The shard file.
        path: PathBuf,
        /// The field, e.g. `e4[3].index`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Settings a run cannot take.
    #[error("settings: {0}")]
    Settings(String),
}

pub use crate::multi_target::PAPER_TABLE_I;

/// Options of a run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Durations, trials, seeds.
    pub settings: Settings,
    /// Output folder.
    pub out: PathBuf,
    /// `(k, n)`: run only E4 trials with `index % n == k`.
    pub shard: Option<(u32, u32)>,
    /// No progress output.
    pub quiet: bool,
    /// Whether this is the quick run (for the rerun command in the report).
    pub quick: bool,
}

/// What a run or a merge wrote.
#[derive(Clone, Debug)]
pub struct Written {
    /// The report (`report.md`), or a shard's `shard.json`.
    pub path: PathBuf,
    /// The report's headline numbers, as in `summary.json` (None for a shard: merge the
    /// shards for a report).
    pub summary: Option<Summary>,
}

/// Everything a shard contributes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Shard {
    /// Settings (must match across shards).
    pub settings: Settings,
    /// Quick run?
    pub quick: bool,
    /// `(k, n)`.
    pub shard: (u32, u32),
    /// E1.
    pub e1: AvoidResult,
    /// E2.
    pub e2: AvoidResult,
    /// E3, one per teacher.
    pub e3: Vec<TeachResult>,
    /// E3b: the real robot's tone-detector locator, taught by the simulated human (Fig. 15).
    #[serde(default)]
    pub e3_tones: Option<TeachResult>,
    /// E4 trials of this shard.
    pub e4: Vec<Trial>,
    /// E1's and E2's yardstick: the hand-written avoidance table beside the learned ones.
    #[serde(default)]
    pub yardstick: Option<crate::yardstick::Yardsticks>,
    /// E5.
    pub e5: Vec<Ablation>,
}

/// Run E1–E5 (or one shard of E4) and write the folder; returns the report's path and its
/// summary, or the shard file's path.
pub fn run(opts: &Options) -> Result<Written, LabError> {
    let t0 = Instant::now();
    if opts.settings.trials > MAX_TRIALS {
        return Err(LabError::Settings(format!(
            "{} E4 trials, at most {}",
            opts.settings.trials, MAX_TRIALS
        )));
    }
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(|e| file_err(out, e))?;
    let open = Scenario::builtin("open")?;
    let ft = Scenario::builtin("follow-training")?;
    let mt = Scenario::builtin("multi-target")?;
    // The simulated person and the training target are the follow-training scenario's
    // `[teacher]` and `[training]`.
    let settings = opts.settings.clone().taught_in(&ft)?;
    let set = &settings;
    for name in ["open", "follow-training", "multi-target"] {
        if let Some(text) = Scenario::builtin_text(name) {
            write(&out.join("scenarios").join(format!("{name}.toml")), text)?;
        }
    }
    let ft_tones = follow_training_tones()?;
    write(
        &out.join("scenarios/follow-training-tones.toml"),
        &follow_training_tones_text(),
    )?;
    // Every part's root seed, by the one seed scheme (`settings::Part`).
    let seed = |part: Part| part.seed(set.seed);
    let say = |m: &str| {
        if !opts.quiet {
            eprintln!("{m}");
        }
    };

    say("E1: avoidance, 1 robot");
    let (e1, e1_track, y1) =
        crate::yardstick::measured(&open, 1, set.e1_learn_s, 180.0, seed(Part::E1), TRIALS)?;
    write_png_bytes(
        &out.join("figures/e1_track.png"),
        &render::png(&e1_track, 900).map_err(|e| file_err(out, e))?,
    )?;
    let e1_avoid = e1.tables[0];
    plot::avoid_table_heatmap(
        &out.join("figures/e1_avoid_table.png"),
        "E1: learned avoidance table (greedy action outlined)",
        &e1.tables[0],
    )?;

    say("E2: avoidance, 4 robots");
    let (e2, e2_track, y2) =
        crate::yardstick::measured(&open, 4, set.e2_learn_s, 60.0, seed(Part::E2), TRIALS)?;
    write_png_bytes(
        &out.join("figures/e2_tracks.png"),
        &render::png(&e2_track, 900).map_err(|e| file_err(out, e))?,
    )?;
    let series: Vec<Series> = e2
        .rewards
        .iter()
        .map(|r| Series {
            label: format!("robot {}", r.id),
            points: r
                .points
                .iter()
                .map(|&(t, v)| (t / 60.0, v as f64))
                .collect(),
        })
        .collect();
    plot::line_chart(
        &out.join("figures/e2_rewards.png"),
        "E2: cumulative reward while learning avoidance (Fig. 11)",
        "minutes",
        "cumulative reward",
        &series,
    )?;

    // E1's and E2's yardsticks were measured on their learning runs (an observer rode along)
    // and by tests of both tables, the hand-written one with the same seeds and poses.
    let yardstick = crate::yardstick::Yardsticks { e1: y1, e2: y2 };
    crate::yardstick::figures(&yardstick, &out.join("figures"))?;

    say("E3: follow, taught");
    let mut e3 = Vec::new();
    let mut curves = Vec::new();
    for (k, teacher) in TeacherKind::ALL.into_iter().enumerate() {
        let arm = Arm {
            scenario: &ft,
            teacher,
            teach_s: set.e3_teach_s,
            stop_at_criterion: false,
            training: Some(set.training),
            config: None,
        };
        let (r, track) = teach(&arm, set.human, seed(Part::E3(k as u32)), Some(120.0))?;
        if let Some(t) = track {
            write_png_bytes(
                &out.join(format!("figures/e3_track_{}.png", teacher.name())),
                &render::png(&t, 900).map_err(|e| file_err(out, e))?,
            )?;
        }
        plot::follow_table_heatmap(
            &out.join(format!("figures/e3_follow_{}.png", teacher.name())),
            &format!(
                "E3: follow table taught by {} (greedy outlined)",
                teacher.name()
            ),
            &r.table,
        )?;
        curves.push(Series {
            label: teacher.name().into(),
            points: r.curve.iter().map(|&(t, k)| (t / 60.0, k as f64)).collect(),
        });
        e3.push(r);
    }
    plot::line_chart(
        &out.join("figures/e3_learning.png"),
        "E3: states whose greedy action is the expert's",
        "minutes taught",
        "states (of 9)",
        &curves,
    )?;

    say("E3b: follow, the real robot's tone detectors, taught by the simulated human");
    let arm = Arm {
        scenario: &ft_tones,
        teacher: TeacherKind::SimulatedHuman,
        teach_s: set.e3_tones_teach_s,
        stop_at_criterion: false,
        training: Some(set.training),
        config: None,
    };
    let (e3_tones, track) = teach(&arm, set.human, seed(Part::E3Tones), Some(120.0))?;
    if let Some(t) = track {
        write_png_bytes(
            &out.join("figures/e3_track_tones.png"),
            &render::png(&t, 900).map_err(|e| file_err(out, e))?,
        )?;
    }
    plot::follow_table_heatmap(
        &out.join("figures/e3_follow_tones.png"),
        "E3b: follow table, tone detectors (greedy outlined)",
        &e3_tones.table,
    )?;

    let follow = e3[0].table;
    let (k, n) = opts.shard.unwrap_or((0, 1));
    let indices: Vec<u32> = (0..set.trials).filter(|i| i % n == k).collect();
    say(&format!("E4: multi-target, {} trials", indices.len()));
    let progress = Progress::new("E4 trials", indices.len() as u64, opts.quiet);
    let mt = with_seed(&mt, seed(Part::E4));
    let e4 = multi_target(&mt, &e1_avoid, &follow, &indices, set.limit_s, &progress)?;
    progress.finish();

    say("E5: each fix switched off");
    let e5 = ablations(&ft, &open, set)?;

    let shard = Shard {
        settings: set.clone(),
        quick: opts.quick,
        shard: (k, n),
        e1,
        e2,
        e3,
        e3_tones: Some(e3_tones),
        e4,
        e5,
        yardstick: Some(yardstick),
    };
    let text = serde_json::to_string_pretty(&shard).map_err(|e| file_err(out, e))?;
    write(&out.join("shard.json"), &text)?;
    write(
        &out.join("timing.json"),
        &json!({ "wall_s": t0.elapsed().as_secs_f64(), "shard": [k, n] }).to_string(),
    )?;
    if n == 1 {
        report(&[shard], std::slice::from_ref(out), out)
    } else {
        Ok(Written {
            path: out.join("shard.json"),
            summary: None,
        })
    }
}

/// Combine shard folders into one report in `out`; returns the report's path and summary.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Written, LabError> {
    let mut files = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p).map_err(|e| file_err(&p, e))?;
        let s: Shard = serde_json::from_str(&text).map_err(|e| file_err(&p, e))?;
        files.push((p, s));
    }
    crate::shard_check::check(&files)?;
    let shards: Vec<Shard> = files.into_iter().map(|(_, s)| s).collect();
    std::fs::create_dir_all(out).map_err(|e| file_err(out, e))?;
    report(&shards, dirs, out)
}

/// Write the report of a set of shards (E1–E3 and E5 from the first; E4 from all).
fn report(shards: &[Shard], dirs: &[PathBuf], out: &Path) -> Result<Written, LabError> {
    let first = &shards[0];
    let set = &first.settings;
    files::copy_shared(&dirs[0], out)?;
    let mut trials: Vec<Trial> = shards.iter().flat_map(|s| s.e4.iter().copied()).collect();
    trials.sort_by_key(|t| t.index);
    let e4 = summarize_e4(&trials, set.limit_s);
    files::tables(first, out)?;
    files::data(first, &trials, out)?;
    if let Some(s) = &e4 {
        let finished: Vec<f64> = trials.iter().filter_map(|t| t.learned_s).collect();
        plot::histogram(
            &out.join("figures/e4_capture_times.png"),
            &format!(
                "E4: time to capture all 4 targets, {} trials ({} unfinished at {:.0} s, not shown)",
                s.trials, s.unfinished, set.limit_s
            ),
            "seconds",
            &finished,
            10.0,
            &[
                (
                    format!(
                        "paper mean {:.1} s",
                        PAPER_TABLE_I.iter().sum::<f64>() / 6.0
                    ),
                    PAPER_TABLE_I.iter().sum::<f64>() / 6.0,
                ),
                (format!("our mean {:.1} s", s.learned.mean), s.learned.mean),
            ],
        )?;
    }

    let summary = Summary::of(first, &trials, e4.as_ref());
    let json = summary.to_json().map_err(|e| file_err(out, e))?;
    write(&out.join("summary.json"), &json)?;
    let md = markdown::markdown(&summary, first, e4.as_ref());
    let path = out.join("report.md");
    write(&path, &md)?;
    write(&out.join("report.html"), &markdown::html(&md))?;
    Ok(Written {
        path,
        summary: Some(summary),
    })
}
