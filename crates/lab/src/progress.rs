//! Progress for long work: a bar on a terminal, plain lines (every 10 %) otherwise, so logs
//! from CI or a job runner stay readable.

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

/// A progress reporter that may be shared between threads.
pub struct Progress {
    bar: Option<ProgressBar>,
    label: String,
    len: u64,
    done: AtomicU64,
    quiet: bool,
}

impl Progress {
    /// Progress over `len` units of work, labelled; `quiet` prints nothing at all.
    pub fn new(label: &str, len: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(len);
            b.set_style(
                ProgressStyle::with_template(
                    "{msg:>12} [{bar:40}] {pos}/{len} {elapsed} (eta {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_message(label.to_string());
            b
        });
        Self {
            bar,
            label: label.to_string(),
            len: len.max(1),
            done: AtomicU64::new(0),
            quiet,
        }
    }

    /// `n` more units done.
    pub fn inc(&self, n: u64) {
        let before = self.done.fetch_add(n, Ordering::Relaxed);
        let after = before + n;
        match &self.bar {
            Some(b) => b.inc(n),
            None if !self.quiet => {
                let tenth = |v: u64| v * 10 / self.len;
                if tenth(after) > tenth(before) {
                    eprintln!(
                        "{}: {after}/{} ({}%)",
                        self.label,
                        self.len,
                        after * 100 / self.len
                    );
                }
            }
            None => {}
        }
    }

    /// Finish the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
