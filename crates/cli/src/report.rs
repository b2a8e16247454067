//! `teachbots report SESSION_DIR`: a recorded teaching session (the teaching page's folder)
//! turned into the lab's E3 table and figures for that session.

use std::path::PathBuf;

use anyhow::{Context as _, bail};
use teachbots_lab::session_report::{SessionInfo, TEST_S, write_session_report};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The session folder (`teachbots teach --session DIR`).
    session: PathBuf,
    /// Where to write the report [default: SESSION_DIR/report].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Length of the test with the taught table, simulated seconds.
    #[arg(long, default_value_t = TEST_S)]
    test_seconds: f64,
    /// Replay a session taught with `teach --firmware ELF` on the same image (simavr, so
    /// that the replay takes the chip's path; `--features avr`).
    #[arg(long)]
    firmware: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if !(a.test_seconds.is_finite() && (1.0..=3600.0).contains(&a.test_seconds)) {
        bail!("--test-seconds {} is outside 1..=3600", a.test_seconds);
    }
    let taught = teachbots_web::session_chaser(&a.session)
        .with_context(|| format!("reading the session in {}", a.session.display()))?;
    match (&taught, &a.firmware) {
        (Some(what), None) => bail!(
            "{}: the session was taught with {what}; replay it on the same image: `teachbots report {} --firmware ELF` (the simulator's brain would not take the session's path)",
            a.session.display(),
            a.session.display()
        ),
        (None, Some(elf)) => bail!(
            "{}: the session was taught with the simulator's own brain, not {}; leave out --firmware",
            a.session.display(),
            elf.display()
        ),
        _ => {}
    }
    let lesson = teachbots_web::replay_session_with(&a.session, crate::teach::slot(a.firmware)?)
        .with_context(|| format!("replaying the session in {}", a.session.display()))?;
    match lesson.slot_holds() {
        Some(what) => println!("replayed on {what}"),
        None => println!("replayed with the simulator's brain (as taught)"),
    }
    let out = a.out.unwrap_or_else(|| a.session.join("report"));
    let name = a
        .session
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| a.session.display().to_string());
    let info = SessionInfo {
        name: &name,
        scenario: lesson.scenario(),
        chaser: lesson.chaser(),
        tally: lesson.tally(),
        table: lesson.follow_table(),
        step_ms: lesson.world().step_ms(),
    };
    let (r, path) = write_session_report(&info, a.test_seconds, &out)?;
    let crit = r
        .criterion_s
        .map(|s| format!("{s:.3} s"))
        .unwrap_or_else(|| "not reached".into());
    println!(
        "{}: taught {:.0} s, criterion {crit}, states met {}/9, like the expert {}/9",
        path.display(),
        r.teach_s,
        r.states_met,
        r.like_expert
    );
    if lesson.slot_holds().is_some() {
        println!(
            "the {:.0} s test ran the simulator's brain with the table the chip learned (its own sensor model, not the chip's readings)",
            a.test_seconds
        );
    }
    Ok(())
}
