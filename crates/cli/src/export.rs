//! `teachbots export`: Q-table file → C header, Rust const or checked JSON.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;
use teachbots_tables as tables;

/// Output formats.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A C header with `const uint8_t` arrays (PROGMEM on AVR).
    C,
    /// A Rust module with `const` row arrays for `QTable::from_rows`.
    Rust,
    /// The checked JSON file itself (normalised).
    Json,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output format.
    #[arg(long, value_enum, default_value = "c")]
    format: Format,
    /// Write here (atomically) instead of to standard output.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The Q-table file (or `builtin:expert`).
    file: String,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let t = if a.file == "builtin:expert" {
        tables::Tables {
            avoid: None,
            follow: Some(tables::expert_follow_table()),
            note: "built-in expert follow table".into(),
        }
    } else {
        tables::load(std::path::Path::new(&a.file))?
    };
    let text = match a.format {
        Format::C => tables::to_c_header(&t),
        Format::Rust => tables::to_rust(&t),
        Format::Json => t.to_json(),
    };
    match a.out {
        Some(p) => tables::write_atomic(&p, text.as_bytes())?,
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .context("writing to standard output")?,
    }
    Ok(())
}
