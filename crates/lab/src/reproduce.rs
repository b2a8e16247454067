//! `teachbots reproduce`: E1–E5 from one command, into one folder that anyone can rerun.
//!
//! A run writes everything E4's trials do not depend on (E1–E3, E5, the figures of tracks) and
//! its share of E4's trials into `shard.json`; the report (`report.md`, `summary.json`, the E4
//! figures and tables) is then made from the shard files alone. An unsharded run is one shard
//! of one, so `teachbots merge` over N shard folders gives exactly the report of the unsharded
//! run with the same seed (wall-clock times live apart, in `timing.json`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::json;
use teachbots_brain::{AvoidTable, FollowState, FollowTable, QTable};
use teachbots_sim::{Scenario, render};
use teachbots_tables::{Tables, to_c_header, write_atomic};

use crate::experiments::{
    self, Ablation, Arm, AvoidResult, E4Summary, Settings, TeachResult, TeacherKind, Trial,
};
use crate::multi_target::Cause;
use crate::plot::{self, Series};
use crate::progress::Progress;
use crate::settings::{Part, with_seed};
use crate::yardstick::TRIALS;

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

pub(crate) fn file_err(path: &Path, e: impl std::fmt::Display) -> LabError {
    LabError::File {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

pub(crate) fn write(path: &Path, text: &str) -> Result<(), LabError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| file_err(d, e))?;
    }
    write_atomic(path, text.as_bytes()).map_err(LabError::from)
}

pub(crate) fn write_png_bytes(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| file_err(d, e))?;
    }
    write_atomic(path, bytes).map_err(LabError::from)
}

pub(crate) fn follow_labels() -> Vec<String> {
    (0..9)
        .map(|i| FollowState::from_index(i).label().to_string())
        .collect()
}

fn avoid_labels() -> Vec<String> {
    (0..16)
        .map(|i| {
            let n = ["FL", "FR", "L", "R"];
            let on: Vec<&str> = (0..4).filter(|b| i & (1 << b) != 0).map(|b| n[b]).collect();
            if on.is_empty() {
                "clear".to_string()
            } else {
                on.join("+")
            }
        })
        .collect()
}

/// Run E1–E5 (or one shard of E4) and write the folder; returns the report path.
pub fn run(opts: &Options) -> Result<PathBuf, LabError> {
    let t0 = Instant::now();
    if opts.settings.trials > experiments::MAX_TRIALS {
        return Err(LabError::Settings(format!(
            "{} E4 trials, at most {}",
            opts.settings.trials,
            experiments::MAX_TRIALS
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
    let ft_tones = experiments::follow_training_tones()?;
    write(
        &out.join("scenarios/follow-training-tones.toml"),
        &experiments::follow_training_tones_text(),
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
    let e1_avoid = AvoidTable::from_rows(rows3(&e1.tables[0]));
    plot::qtable_heatmap(
        &out.join("figures/e1_avoid_table.png"),
        "E1: learned avoidance table (greedy action outlined)",
        &avoid_labels(),
        &["right", "left", "forward"],
        &e1.tables[0].iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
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
        let (r, track) =
            experiments::teach(&arm, set.human, seed(Part::E3(k as u32)), Some(120.0))?;
        if let Some(t) = track {
            write_png_bytes(
                &out.join(format!("figures/e3_track_{}.png", teacher.name())),
                &render::png(&t, 900).map_err(|e| file_err(out, e))?,
            )?;
        }
        plot::qtable_heatmap(
            &out.join(format!("figures/e3_follow_{}.png", teacher.name())),
            &format!(
                "E3: follow table taught by {} (greedy outlined)",
                teacher.name()
            ),
            &follow_labels(),
            &["right", "left", "forward", "stop"],
            &r.table.iter().map(|x| x.to_vec()).collect::<Vec<_>>(),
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
    let (e3_tones, track) = experiments::teach(&arm, set.human, seed(Part::E3Tones), Some(120.0))?;
    if let Some(t) = track {
        write_png_bytes(
            &out.join("figures/e3_track_tones.png"),
            &render::png(&t, 900).map_err(|e| file_err(out, e))?,
        )?;
    }
    plot::qtable_heatmap(
        &out.join("figures/e3_follow_tones.png"),
        "E3b: follow table, tone detectors (greedy outlined)",
        &follow_labels(),
        &["right", "left", "forward", "stop"],
        &e3_tones
            .table
            .iter()
            .map(|x| x.to_vec())
            .collect::<Vec<_>>(),
    )?;

    let follow = FollowTable::from_rows(rows4(&e3[0].table));
    let (k, n) = opts.shard.unwrap_or((0, 1));
    let indices: Vec<u32> = (0..set.trials).filter(|i| i % n == k).collect();
    say(&format!("E4: multi-target, {} trials", indices.len()));
    let progress = Progress::new("E4 trials", indices.len() as u64, opts.quiet);
    let mt = with_seed(&mt, seed(Part::E4));
    let e4 = experiments::multi_target(&mt, &e1_avoid, &follow, &indices, set.limit_s, &progress)?;
    progress.finish();

    say("E5: each fix switched off");
    let e5 = experiments::ablations(&ft, &open, set)?;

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
        Ok(out.join("shard.json"))
    }
}

fn rows3(v: &[[u8; 3]]) -> [[u8; 3]; 16] {
    let mut r = [[0; 3]; 16];
    for (a, b) in r.iter_mut().zip(v) {
        *a = *b;
    }
    r
}

fn rows4(v: &[[u8; 4]]) -> [[u8; 4]; 9] {
    let mut r = [[0; 4]; 9];
    for (a, b) in r.iter_mut().zip(v) {
        *a = *b;
    }
    r
}

/// Combine shard folders into one report in `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<PathBuf, LabError> {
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
fn report(shards: &[Shard], dirs: &[PathBuf], out: &Path) -> Result<PathBuf, LabError> {
    let first = &shards[0];
    let set = &first.settings;
    // Figures of E1–E3 from the first shard's folder (identical in every shard).
    if dirs[0] != out {
        for sub in ["figures", "scenarios"] {
            let from = dirs[0].join(sub);
            if let Ok(rd) = std::fs::read_dir(&from) {
                for e in rd.flatten() {
                    let to = out.join(sub).join(e.file_name());
                    std::fs::create_dir_all(out.join(sub)).map_err(|x| file_err(&to, x))?;
                    std::fs::copy(e.path(), &to).map_err(|x| file_err(&to, x))?;
                }
            }
        }
    }
    let mut trials: Vec<Trial> = shards.iter().flat_map(|s| s.e4.iter().copied()).collect();
    trials.sort_by_key(|t| t.index);
    let e4 = experiments::summarize_e4(&trials, set.limit_s);

    // Tables.
    let e1_avoid = AvoidTable::from_rows(rows3(&first.e1.tables[0]));
    let scripted = FollowTable::from_rows(rows4(&first.e3[0].table));
    let both = Tables::both(
        e1_avoid,
        scripted,
        format!(
            "teachbots reproduce, seed {}: avoidance from E1, follow taught by the scripted teacher in E3",
            set.seed
        ),
    );
    write(&out.join("tables/learned.json"), &both.to_json())?;
    write(&out.join("tables/learned.h"), &to_c_header(&both))?;
    for r in &first.e3 {
        let t = Tables {
            avoid: None,
            follow: Some(QTable::from_rows(rows4(&r.table))),
            note: format!("E3 follow table, teacher {}", r.teacher.name()),
        };
        write(
            &out.join(format!("tables/e3_follow_{}.json", r.teacher.name())),
            &t.to_json(),
        )?;
    }
    if let Some(r) = &first.e3_tones {
        let t = Tables {
            avoid: None,
            follow: Some(QTable::from_rows(rows4(&r.table))),
            note: "E3b follow table, tone detectors (the real robot's locator), taught by the simulated human".into(),
        };
        write(&out.join("tables/e3_follow_tones.json"), &t.to_json())?;
        write(&out.join("tables/e3_follow_tones.h"), &to_c_header(&t))?;
    }

    // Data.
    let mut csv =
        String::from("trial,learned_s,expert_s,learned_captured,hand_s,learned_cause,hand_cause\n");
    for t in &trials {
        let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_default();
        let c = |v: Option<Cause>| v.map(Cause::name).unwrap_or_default();
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            t.index,
            f(t.learned_s),
            f(t.expert_s),
            t.learned_captured,
            f(t.hand_s),
            c(t.learned_cause),
            c(t.hand_cause)
        );
    }
    write(&out.join("data/e4_trials.csv"), &csv)?;
    let mut rcsv = String::from("robot,seconds,cumulative_reward\n");
    for r in &first.e2.rewards {
        for (t, v) in &r.points {
            let _ = writeln!(rcsv, "{},{t:.3},{v}", r.id);
        }
    }
    write(&out.join("data/e2_rewards.csv"), &rcsv)?;
    for (name, v) in [
        ("e1", serde_json::to_value(&first.e1)),
        ("e2", serde_json::to_value(&first.e2)),
        ("e3", serde_json::to_value(&first.e3)),
        ("e3_tones", serde_json::to_value(&first.e3_tones)),
        ("e5", serde_json::to_value(&first.e5)),
        ("yardstick", serde_json::to_value(&first.yardstick)),
    ] {
        let v = v.map_err(|e| file_err(out, e))?;
        write(
            &out.join(format!("data/{name}.json")),
            &serde_json::to_string_pretty(&v).unwrap_or_default(),
        )?;
    }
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

    // summary.json
    let crit = |k: TeacherKind| {
        first
            .e3
            .iter()
            .find(|r| r.teacher == k)
            .and_then(|r| r.criterion_s)
    };
    let summary = json!({
        "seed": set.seed,
        "quick": first.quick,
        "settings": set,
        "e1": { "collisions_per_min": first.e1.collisions_per_min[0], "learning_collisions_per_min": first.e1.learning_collisions_per_min[0], "learn_s": first.e1.learn_s },
        "e2": { "collisions_per_min": first.e2.collisions_per_min, "test_reward_per_min": first.e2.test_reward_per_min, "final_reward": first.e2.rewards.iter().map(|r| r.points.last().map(|p| p.1).unwrap_or(0)).collect::<Vec<_>>() },
        "e3": {
            "criterion_seconds": { "scripted": crit(TeacherKind::Scripted), "simulated_human": crit(TeacherKind::SimulatedHuman), "none": crit(TeacherKind::None) },
            "test": first.e3.iter().map(|r| (r.teacher.name().to_string(), json!(r.test))).collect::<serde_json::Map<_, _>>(),
            "states_met": first.e3.iter().map(|r| (r.teacher.name().to_string(), json!(r.states_met))).collect::<serde_json::Map<_, _>>(),
        },
        "e3_tones": first.e3_tones.as_ref().map(|r| json!({
            "teacher": r.teacher.name(), "teach_s": r.teach_s, "criterion_seconds": r.criterion_s,
            "like_expert": r.like_expert, "states_met": r.states_met, "test": r.test,
        })),
        "e4": e4.as_ref().map(|s: &E4Summary| json!({
            "trials": s.trials, "unfinished": s.unfinished, "limit_s": set.limit_s,
            "mean_s": s.learned.mean, "median_s": s.learned.median, "min_s": s.learned.min, "max_s": s.learned.max,
            "ci95_s": s.learned.ci95, "expert_ratio": s.expert_ratio,
            "expert": { "mean_s": s.expert.mean, "median_s": s.expert.median, "ci95_s": s.expert.ci95, "unfinished": s.expert_unfinished },
            "hand_tables": s.hand.as_ref().map(|h| json!({ "mean_s": h.mean, "median_s": h.median, "ci95_s": h.ci95, "unfinished": s.hand_unfinished, "causes": s.hand_causes })),
            "hand_ratio": s.hand.as_ref().map(|h| s.learned.mean / h.mean),
            "causes": s.learned_causes,
            "first_six_s": trials.iter().take(6).map(|t| t.learned_s).collect::<Vec<_>>(),
            "paper_table_i_s": PAPER_TABLE_I,
            "verdict": crate::multi_target::verdict(s),
        })),
        "avoid_yardstick": first.yardstick.as_ref().map(crate::yardstick::summary),
        "e5": first.e5.iter().map(|a| json!({
            "fix": a.fix, "measure": a.measure,
            "with_fix": a.with_summary.as_ref().map(|s| json!({"mean": s.mean, "ci95": s.ci95})),
            "without": a.without_summary.as_ref().map(|s| json!({"mean": s.mean, "ci95": s.ci95})),
        })).collect::<Vec<_>>(),
    });
    write(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&summary).unwrap_or_default(),
    )?;
    let md = markdown(first, &trials, e4.as_ref());
    let path = out.join("report.md");
    write(&path, &md)?;
    write(&out.join("report.html"), &html(&md))?;
    Ok(path)
}

/// The report as one HTML page (the figures are the same relative paths).
fn html(md: &str) -> String {
    use pulldown_cmark::{Options, Parser, html::push_html};
    let mut body = String::new();
    push_html(&mut body, Parser::new_ext(md, Options::ENABLE_TABLES));
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>teachbots report</title>\n<style>\nbody {{ font: 16px/1.5 system-ui, sans-serif; max-width: 980px; margin: 2em auto; padding: 0 1em; color: #222; }}\ntable {{ border-collapse: collapse; margin: 1em 0; }}\nth, td {{ border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; }}\nth {{ background: #f3f3f3; }}\nimg {{ max-width: 100%; }}\ncode {{ background: #f5f5f5; padding: 0 0.2em; }}\n</style></head><body>\n{body}</body></html>\n"
    )
}

/// A teaching run's test figures as report cells: goal state, target in view, mean gap.
pub(crate) fn test_cells(r: &TeachResult) -> [String; 3] {
    let t = r.test.as_ref();
    [
        t.map(|t| format!("{:.0} %", t.goal_pct))
            .unwrap_or_default(),
        t.map(|t| format!("{:.0} %", t.in_view_pct))
            .unwrap_or_default(),
        t.map(|t| format!("{:.1} cm", t.mean_gap_cm))
            .unwrap_or_default(),
    ]
}

pub(crate) fn opt_s(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.1} s"))
        .unwrap_or_else(|| "not reached".into())
}

fn markdown(first: &Shard, trials: &[Trial], e4: Option<&E4Summary>) -> String {
    let set = &first.settings;
    let rerun = match crate::rerun::command(set, first.quick) {
        Some(cmd) => format!("Rerun exactly: `{cmd}`."),
        None => "These settings are not those of a `teachbots reproduce` command line; they are in `summary.json` (`settings`).".into(),
    };
    let mut m = String::new();
    let _ = writeln!(m, "# teachbots: the paper's experiments, re-run\n");
    let _ = writeln!(
        m,
        "Seed {}, {} run. {rerun} Scenarios used are in `scenarios/`, every number in `summary.json` and `data/`, the learned tables in `tables/` (JSON and C header).\n",
        set.seed,
        if first.quick { "quick" } else { "full" }
    );

    let _ = writeln!(m, "## E1 — avoidance, one robot (paper Fig. 10)\n");
    let _ = writeln!(
        m,
        "The paper: a robot learned avoidance by itself and wandered safely in a 3-minute test. We: learned for {:.0} s from small random values (roulette wheel + Algorithm 1), then a 3-minute test.\n",
        first.e1.learn_s
    );
    let _ = writeln!(
        m,
        "| | collisions per minute |\n|---|---|\n| while learning | {:.2} |\n| test (3 min) | {:.2} |\n",
        first.e1.learning_collisions_per_min[0], first.e1.collisions_per_min[0]
    );
    let _ = writeln!(
        m,
        "![E1 track](figures/e1_track.png)\n\n![E1 table](figures/e1_avoid_table.png)\n"
    );

    let _ = writeln!(m, "## E2 — avoidance, four robots (paper Figs. 11–12)\n");
    let _ = writeln!(
        m,
        "Four robots learn together for {:.0} s; then a 1-minute test with the learned tables. Collisions per minute in the test: {}.\n",
        first.e2.learn_s,
        first
            .e2
            .collisions_per_min
            .iter()
            .map(|c| format!("{c:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        m,
        "![E2 rewards](figures/e2_rewards.png)\n\n![E2 tracks](figures/e2_tracks.png)\n"
    );
    if let Some(y) = &first.yardstick {
        m.push_str(&crate::yardstick::markdown(y));
    }

    let _ = writeln!(m, "## E3 — following, taught (paper Fig. 13)\n");
    let _ = writeln!(
        m,
        "The paper: a person taught the chaser for 10 minutes; in a 2-minute test the two paths nearly coincide. We: each teacher teaches for {:.0} s in `follow-training` (Algorithm 2 with the excess rule), then a 2-minute test. The criterion: the greedy follow policy equals the expert's in all 9 states.\n",
        set.e3_teach_s
    );
    let _ = writeln!(
        m,
        "| teacher | criterion reached | states met | like expert (of 9) | goal state in test | target in view | mean gap between paths |\n|---|---|---|---|---|---|---|"
    );
    for r in &first.e3 {
        let [goal, view, gap] = test_cells(r);
        let _ = writeln!(
            m,
            "| {} | {} | {}/9 | {} | {goal} | {view} | {gap} |",
            r.teacher.name(),
            opt_s(r.criterion_s),
            r.states_met,
            r.like_expert,
        );
    }
    let _ = writeln!(
        m,
        "\n![E3 learning](figures/e3_learning.png)\n\n![E3 track, scripted](figures/e3_track_scripted.png)\n\n![E3 follow table, scripted](figures/e3_follow_scripted.png)\n"
    );

    if let Some(r) = &first.e3_tones {
        let _ = writeln!(m, "## E3b — the real robot's locator (paper Fig. 15)\n");
        let [goal, view, gap] = test_cells(r);
        let _ = writeln!(
            m,
            "The paper: on the real robots (three tone detectors and an averaged magnitude instead of the two-receiver locator), a person taught the chaser for 15 minutes, and in the test the two paths were similar. We: the same `follow-training` with `model = \"tones\"` (`scenarios/follow-training-tones.toml`), the simulated human teaching for {:.0} s, then a 2-minute test. Criterion reached: {}; like the expert in {} of 9 states; in the test the goal state {goal} of the time, the target in view {view}, mean gap between the paths {gap}.\n\n![E3b track, tone detectors](figures/e3_track_tones.png)\n\n![E3b follow table](figures/e3_follow_tones.png)\n",
            r.teach_s,
            opt_s(r.criterion_s),
            r.like_expert,
        );
    }

    let _ = writeln!(m, "## E4 — multi-target tracking, 4 v 4 (paper Table I)\n");
    match e4 {
        Some(s) => {
            let _ = writeln!(
                m,
                "{} random placements; a trial ends when all four targets are captured, or unfinished at {:.0} s (counted at the limit, never dropped). Chasers use the E1 avoidance table and the E3 scripted teacher's follow table. The yardstick: a hand-written expert controller (steering proportional to cos φ, speed by distance, same sensors) on the same placements.\n",
                s.trials, set.limit_s
            );
            let _ = writeln!(m, "| iteration | paper (s) | ours (s) |\n|---|---|---|");
            for (i, p) in PAPER_TABLE_I.iter().enumerate() {
                let ours = trials
                    .get(i)
                    .map(|t| opt_s(t.learned_s))
                    .unwrap_or_default();
                let _ = writeln!(m, "| {} | {p:.0} | {ours} |", i + 1);
            }
            let _ = writeln!(
                m,
                "\n| | mean | median | min | max | 95 % CI of mean | unfinished |\n|---|---|---|---|---|---|---|"
            );
            let _ = writeln!(m, "| paper (6 trials) | 43.7 | 47.0 | 10 | 65 | — | — |");
            let row = |n: &str, x: &crate::stats::Summary, u: usize| {
                format!(
                    "| {n} | {:.1} | {:.1} | {:.1} | {:.1} | [{:.1}, {:.1}] | {u} |",
                    x.mean, x.median, x.min, x.max, x.ci95[0], x.ci95[1]
                )
            };
            let _ = writeln!(m, "{}", row("learned chasers", &s.learned, s.unfinished));
            let _ = writeln!(
                m,
                "{}",
                row("expert controller", &s.expert, s.expert_unfinished)
            );
            if let Some(h) = &s.hand {
                let _ = writeln!(m, "{}", row("hand-written tables", h, s.hand_unfinished));
            }
            let _ = writeln!(
                m,
                "\nLearned ÷ expert mean capture time: **{:.2}**.",
                s.expert_ratio
            );
            let _ = writeln!(
                m,
                "{}![E4 histogram](figures/e4_capture_times.png)\n",
                crate::multi_target::e4_markdown(s)
            );
        }
        None => {
            let _ = writeln!(m, "No trials were run.\n");
        }
    }

    let _ = writeln!(m, "## E5 — each fix of the paper switched off\n");
    let _ = writeln!(
        m,
        "{} seeds per arm, the same seeds with and without the fix; mean and 95 % bootstrap CI. The arms: the scripted teacher in `follow-training` for {:.0} s, unless said otherwise; \"training-environment\" without the fix is the same arena with a target that only wanders (no training pattern, no relocation); the excess-training rule is compared after {:.0} s of teaching by a novice, the simulated human with {:.0} % wrong buttons, whose slips teach other actions too (a script teaches one action per state, which can never tie); the sudden-stop measures come from 20 controlled stops at close range per seed (with the scenarios' wide centre band a stop straight ahead no longer flips the state with either kind of threshold; the changes and punishments while taught show what the triggers do).\n",
        set.e5_seeds,
        set.e3_teach_s,
        set.e5_long_s,
        crate::experiments::CARELESS_ERROR_RATE * 100.0
    );
    let _ = writeln!(
        m,
        "| fix | measure | with the fix | without |\n|---|---|---|---|"
    );
    for a in &first.e5 {
        let f = |s: &Option<crate::stats::Summary>| {
            s.as_ref()
                .map(|s| format!("{:.2} [{:.2}, {:.2}]", s.mean, s.ci95[0], s.ci95[1]))
                .unwrap_or_default()
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} |",
            a.fix,
            a.measure,
            f(&a.with_summary),
            f(&a.without_summary)
        );
    }
    m
}
