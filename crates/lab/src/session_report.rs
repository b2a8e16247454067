//! The lab's E3 table and figures for one teaching session recorded elsewhere (the teaching
//! page's session folder, replayed by `teachbots report`): the same measures as E3 in
//! `teachbots reproduce`, by the same rules (a [`crate::lesson::Tally`]), and the same
//! 2-minute test with the taught table.

use std::path::{Path, PathBuf};

use serde_json::json;
use teachbots_brain::FollowTable;
use teachbots_sim::{Scenario, render};
use teachbots_tables::{Tables, to_c_header};

use crate::follow::{TeachResult, follow_test};
use crate::lesson::Tally;
use crate::plot::{self, Series};
use crate::reproduce::{LabError, file_err, opt_s, test_cells, write, write_png_bytes};

/// The test length of the report, s (E3's).
pub const TEST_S: f64 = 120.0;

/// What one session was: where it came from and how it was taught.
pub struct SessionInfo<'a> {
    /// A name for the session (its folder).
    pub name: &'a str,
    /// The scenario it was taught in.
    pub scenario: &'a Scenario,
    /// The chaser's index.
    pub chaser: usize,
    /// The tally of the teaching (since the last reset).
    pub tally: &'a Tally,
    /// The table at the end.
    pub table: &'a FollowTable,
    /// The control step, ms.
    pub step_ms: u32,
}

/// Write `report.md`, `summary.json`, the figures and the taught table of a session into
/// `out`; returns the result (with its test) and the report's path.
pub fn write_session_report(
    info: &SessionInfo<'_>,
    test_s: f64,
    out: &Path,
) -> Result<(TeachResult, PathBuf), LabError> {
    std::fs::create_dir_all(out).map_err(|e| file_err(out, e))?;
    let taught_s = info.tally.taught_ms as f64 / 1000.0;
    let mut r = TeachResult::of(
        crate::follow::TeacherKind::Person,
        taught_s,
        info.tally,
        info.table,
        info.step_ms,
    );
    let (test, world) = follow_test(info.scenario, info.chaser, info.table, test_s)?;
    r.test = Some(test);
    write_png_bytes(
        &out.join("figures/track.png"),
        &render::png(&world, 900).map_err(|e| file_err(out, e))?,
    )?;
    plot::follow_table_heatmap(
        &out.join("figures/follow_table.png"),
        &format!("{}: the taught follow table (greedy outlined)", info.name),
        &r.table,
    )?;
    plot::line_chart(
        &out.join("figures/learning.png"),
        "states whose greedy action is the expert's",
        "minutes (simulated)",
        "states (of 9)",
        &[Series {
            label: "this session".into(),
            points: r.curve.iter().map(|&(t, k)| (t / 60.0, k as f64)).collect(),
        }],
    )?;
    let t = Tables {
        avoid: None,
        follow: Some(*info.table),
        note: format!("follow table taught in session {}", info.name),
    };
    write(&out.join("tables/taught.json"), &t.to_json())?;
    write(&out.join("tables/taught.h"), &to_c_header(&t))?;
    let summary = json!({
        "session": info.name,
        "scenario": info.scenario.name,
        "seed": info.scenario.seed,
        "taught_s": taught_s,
        "criterion_seconds": r.criterion_s,
        "criterion_ms": info.tally.criterion_ms,
        "states_met": r.states_met,
        "all_met_seconds": r.all_met_s,
        "like_expert": r.like_expert,
        "rewards": { "given": info.tally.rewards, "sum": info.tally.reward_sum, "false_punishments": info.tally.false_punishments },
        "test": r.test,
    });
    write(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&summary).unwrap_or_default(),
    )?;
    let [goal, view, gap] = test_cells(&r);
    let md = format!(
        "# Teaching session `{name}`\n\n\
         Scenario `{scenario}` (seed {seed}), taught for {taught_s:.0} s of simulated time. The measures are the lab's E3 measures by the same rules (`teachbots reproduce`): the criterion is that the greedy follow policy equals the expert's in all 9 states, checked after every control step; states met are those the chaser was in while learning; the test is 2 minutes with the taught table from the scenario's start.\n\n\
         | teacher | criterion reached | states met | like expert (of 9) | goal state in test | target in view | mean gap between paths |\n|---|---|---|---|---|---|---|\n\
         | person | {crit} | {met}/9 | {like} | {goal} | {view} | {gap} |\n\n\
         Rewards given {given} (sum {sum}); punishments of the expert's action {fp}.\n\n\
         ![the 2-minute test](figures/track.png)\n\n![learning](figures/learning.png)\n\n![the taught table](figures/follow_table.png)\n\n\
         The taught table is in `tables/taught.json` (and `tables/taught.h` for a firmware build); every number in `summary.json`.\n",
        name = info.name,
        scenario = info.scenario.name,
        seed = info.scenario.seed,
        crit = opt_s(r.criterion_s),
        met = r.states_met,
        like = r.like_expert,
        given = info.tally.rewards,
        sum = info.tally.reward_sum,
        fp = info.tally.false_punishments,
    );
    let path = out.join("report.md");
    write(&path, &md)?;
    Ok((r, path))
}
