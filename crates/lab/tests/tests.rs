//! Integration tests of teachbots-lab (one binary).

// Teachers: the scripted expert, the simulated human's delay, mistakes and lapses, the remote.
mod teacher;
// The lab's sections of a scenario file ([teacher], [training]): defaults and errors.
mod sections;
// A session recorded by the teaching page, replayed by the lab to the page's criterion time.
mod page_session;
// Summary statistics and intervals.
mod stats;
// Figures are drawn and are real PNGs.
mod plot;

/// A fresh temporary folder for one test.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("teachbots-lab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
// The yardstick of E1/E2: the hand-written avoidance table, punishments by cause.
mod yardstick;
// `merge` refuses edited or old shard files, naming the file and field.
mod shards;
// Training loops and E1–E5 on short settings; shard + merge equals the unsharded run.
mod reproduce;
// The README's headline numbers are those of docs/summary.json (reads files, runs nothing).
mod readme;
