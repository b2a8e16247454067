//! Q-table files: the one place a robot's learning is written down.
//!
//! A teaching session is precious, so the file format is strict and self-checking:
//!
//! ```json
//! {
//!   "format": "teachbots-qtables",
//!   "version": 1,
//!   "avoid":  { "states": 16, "actions": ["right", "left", "forward"], "rows": [[...], ...] },
//!   "follow": { "states": 9,  "actions": ["right", "left", "forward", "stop"], "rows": [[...], ...] },
//!   "note": "free text: where the tables came from",
//!   "checksum": "crc32:89abcdef"
//! }
//! ```
//!
//! Either table may be absent. The checksum is CRC-32 (ISO-HDLC) over the table bytes:
//! `"avoid"` + its 48 bytes if present, then `"follow"` + its 36 bytes if present, so any
//! edit of a value, a lost row or a truncated file is caught. [`load`] refuses a bad file
//! with an error naming the file, and the line and column or the field at fault; [`save`]
//! writes to a temporary file in the same folder and renames it into place, so a crash never
//! leaves a half-written table.
//!
//! Firmware builds take the tables as a C header ([`to_c_header`]) or a Rust module
//! ([`to_rust`]); both carry the same checksum in a comment. Inside other files (the lab's
//! results, a shard) a table is written as its bare rows ([`rows`]).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use teachbots_brain::{AvoidTable, FollowTable, Q_MAX, QTable};

pub mod rows;

/// The `format` field of every file.
pub const FORMAT: &str = "teachbots-qtables";
/// The current format version.
pub const VERSION: u32 = 1;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Column names of the avoidance table, in order.
pub const AVOID_ACTIONS: [&str; 3] = ["right", "left", "forward"];
/// Column names of the follow table, in order.
pub const FOLLOW_ACTIONS: [&str; 4] = ["right", "left", "forward", "stop"];

/// A robot's tables, either or both.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tables {
    /// The avoidance table (16 × 3).
    pub avoid: Option<AvoidTable>,
    /// The follow table (9 × 4).
    pub follow: Option<FollowTable>,
    /// Free text: where the tables came from.
    pub note: String,
}

/// What can go wrong with a Q-table file.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not valid JSON, or a field has the wrong type.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// The JSON is well formed but a field is wrong.
    #[error("{path}: field `{field}`: {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, as a path such as `follow.rows[3][2]`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRepr {
    format: String,
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    avoid: Option<TableRepr>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    follow: Option<TableRepr>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    note: String,
    checksum: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableRepr {
    states: usize,
    actions: Vec<String>,
    rows: Vec<Vec<u32>>,
}

impl Tables {
    /// Both tables.
    pub fn both(avoid: AvoidTable, follow: FollowTable, note: impl Into<String>) -> Self {
        Self {
            avoid: Some(avoid),
            follow: Some(follow),
            note: note.into(),
        }
    }

    /// The CRC-32 of the tables (see the module docs).
    pub fn checksum(&self) -> u32 {
        let mut d = CRC.digest();
        if let Some(t) = &self.avoid {
            d.update(b"avoid");
            t.rows().iter().for_each(|r| d.update(r));
        }
        if let Some(t) = &self.follow {
            d.update(b"follow");
            t.rows().iter().for_each(|r| d.update(r));
        }
        d.finalize()
    }

    /// The checksum as written in files: `crc32:` and eight hex digits.
    pub fn checksum_text(&self) -> String {
        format!("crc32:{:08x}", self.checksum())
    }

    /// The file text (pretty JSON, one row a line).
    pub fn to_json(&self) -> String {
        let mut out = String::new();
        out.push_str("{\n");
        let _ = writeln!(out, "  \"format\": \"{FORMAT}\",");
        let _ = writeln!(out, "  \"version\": {VERSION},");
        if let Some(t) = &self.avoid {
            json_table(&mut out, "avoid", &AVOID_ACTIONS, t);
        }
        if let Some(t) = &self.follow {
            json_table(&mut out, "follow", &FOLLOW_ACTIONS, t);
        }
        if !self.note.is_empty() {
            let _ = writeln!(
                out,
                "  \"note\": {},",
                serde_json::to_string(&self.note).unwrap_or_else(|_| "\"\"".into())
            );
        }
        let _ = writeln!(out, "  \"checksum\": \"{}\"", self.checksum_text());
        out.push_str("}\n");
        out
    }

    /// Parse file text; `path` is only used in error messages.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, TableError> {
        let repr: FileRepr = serde_json::from_str(text).map_err(|e| TableError::Syntax {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let field = |field: &str, message: String| TableError::Field {
            path: path.to_owned(),
            field: field.to_owned(),
            message,
        };
        if repr.format != FORMAT {
            return Err(field(
                "format",
                format!(
                    "is {:?}, expected {FORMAT:?} (not a teachbots Q-table file?)",
                    repr.format
                ),
            ));
        }
        if repr.version != VERSION {
            return Err(field(
                "version",
                format!(
                    "is {}, this teachbots reads version {VERSION}",
                    repr.version
                ),
            ));
        }
        let avoid = repr
            .avoid
            .as_ref()
            .map(|t| table_from(t, "avoid", &AVOID_ACTIONS))
            .transpose()
            .map_err(|(f, m)| field(&f, m))?;
        let follow = repr
            .follow
            .as_ref()
            .map(|t| table_from(t, "follow", &FOLLOW_ACTIONS))
            .transpose()
            .map_err(|(f, m)| field(&f, m))?;
        if avoid.is_none() && follow.is_none() {
            return Err(field(
                "avoid",
                "neither `avoid` nor `follow` is present".into(),
            ));
        }
        let tables = Tables {
            avoid,
            follow,
            note: repr.note,
        };
        let want = tables.checksum_text();
        if repr.checksum != want {
            return Err(field(
                "checksum",
                format!(
                    "is {:?} but the tables give {want:?}: the file was corrupted or edited by hand \
                     (if the edit was meant, put {want:?} in the file)",
                    repr.checksum
                ),
            ));
        }
        Ok(tables)
    }
}

fn json_table<const S: usize, const A: usize>(
    out: &mut String,
    name: &str,
    actions: &[&str; A],
    t: &QTable<S, A>,
) {
    let _ = writeln!(out, "  \"{name}\": {{");
    let _ = writeln!(out, "    \"states\": {S},");
    let names: Vec<String> = actions.iter().map(|a| format!("\"{a}\"")).collect();
    let _ = writeln!(out, "    \"actions\": [{}],", names.join(", "));
    out.push_str("    \"rows\": [\n");
    for (i, r) in t.rows().iter().enumerate() {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:3}")).collect();
        let comma = if i + 1 < S { "," } else { "" };
        let _ = writeln!(out, "      [{}]{comma}", cells.join(", "));
    }
    out.push_str("    ]\n  },\n");
}

fn table_from<const S: usize, const A: usize>(
    t: &TableRepr,
    name: &str,
    actions: &[&str; A],
) -> Result<QTable<S, A>, (String, String)> {
    if t.states != S {
        return Err((
            format!("{name}.states"),
            format!("is {}, expected {S}", t.states),
        ));
    }
    if t.actions.len() != A || t.actions.iter().zip(actions).any(|(a, b)| a != b) {
        return Err((
            format!("{name}.actions"),
            format!("is {:?}, expected {:?}", t.actions, actions),
        ));
    }
    if t.rows.len() != S {
        return Err((
            format!("{name}.rows"),
            format!("has {} rows, expected {S}", t.rows.len()),
        ));
    }
    let mut q = QTable::<S, A>::zeroed();
    for (s, row) in t.rows.iter().enumerate() {
        if row.len() != A {
            return Err((
                format!("{name}.rows[{s}]"),
                format!("has {} values, expected {A}", row.len()),
            ));
        }
        for (a, &v) in row.iter().enumerate() {
            if v > u32::from(Q_MAX) {
                return Err((
                    format!("{name}.rows[{s}][{a}]"),
                    format!("is {v}, above the largest Q-value {Q_MAX}"),
                ));
            }
            q.set(s, a, v as u8)
                .map_err(|e| (format!("{name}.rows[{s}][{a}]"), e.to_string()))?;
        }
    }
    Ok(q)
}

/// Read and check a Q-table file.
pub fn load(path: &Path) -> Result<Tables, TableError> {
    let text = std::fs::read_to_string(path).map_err(|source| TableError::Io {
        path: path.to_owned(),
        source,
    })?;
    Tables::from_json(&text, path)
}

/// Write `contents` to `path` atomically: a temporary file in the same folder, synced, then
/// renamed over the target. A crash leaves either the old file or the new one, never half.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), TableError> {
    let io = |source| TableError::Io {
        path: path.to_owned(),
        source,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tables".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Write a Q-table file atomically.
pub fn save(path: &Path, tables: &Tables) -> Result<(), TableError> {
    write_atomic(path, tables.to_json().as_bytes())
}

fn c_rows<const S: usize, const A: usize>(out: &mut String, t: &QTable<S, A>) {
    for (i, r) in t.rows().iter().enumerate() {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:3}")).collect();
        let comma = if i + 1 < S { "," } else { "" };
        let _ = writeln!(out, "    {{{}}}{comma} /* state {i:2} */", cells.join(", "));
    }
}

/// A C header with the tables as `const uint8_t` arrays (in flash on AVR via `PROGMEM`).
pub fn to_c_header(t: &Tables) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "/* teachbots Q-tables, format {FORMAT} v{VERSION}, {} */",
        t.checksum_text()
    );
    if !t.note.is_empty() {
        let _ = writeln!(out, "/* {} */", t.note.replace("*/", "* /"));
    }
    out.push_str(
        "#ifndef TEACHBOTS_QTABLES_H\n#define TEACHBOTS_QTABLES_H\n\n#include <stdint.h>\n\n\
         #if defined(__AVR__)\n#include <avr/pgmspace.h>\n#define TEACHBOTS_FLASH PROGMEM\n\
         #else\n#define TEACHBOTS_FLASH\n#endif\n\n",
    );
    let _ = writeln!(out, "#define TEACHBOTS_Q_MAX {Q_MAX}u");
    let _ = writeln!(
        out,
        "#define TEACHBOTS_QTABLES_CRC32 0x{:08x}u\n",
        t.checksum()
    );
    if let Some(a) = &t.avoid {
        out.push_str(
            "/* Avoidance: 16 states (bit 0 front-left, 1 front-right, 2 left, 3 right),\n   \
             columns: turn right, turn left, forward. */\n",
        );
        out.push_str("static const uint8_t teachbots_avoid_q[16][3] TEACHBOTS_FLASH = {\n");
        c_rows(&mut out, a);
        out.push_str("};\n\n");
    }
    if let Some(f) = &t.follow {
        out.push_str(
            "/* Follow: 9 states, row = 3*(P_theta+1) + (P_d+1) (P_theta +1 = target left,\n   \
             P_d +1 = too far); columns: turn right, turn left, forward, stop. */\n",
        );
        out.push_str("static const uint8_t teachbots_follow_q[9][4] TEACHBOTS_FLASH = {\n");
        c_rows(&mut out, f);
        out.push_str("};\n\n");
    }
    out.push_str("#endif /* TEACHBOTS_QTABLES_H */\n");
    out
}

fn rust_rows<const S: usize, const A: usize>(out: &mut String, t: &QTable<S, A>) {
    for (i, r) in t.rows().iter().enumerate() {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:3}")).collect();
        let _ = writeln!(out, "    [{}], // state {i}", cells.join(", "));
    }
}

/// A Rust module with the rows as `const` arrays, for `QTable::from_rows` in a firmware build.
pub fn to_rust(t: &Tables) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "//! teachbots Q-tables, format {FORMAT} v{VERSION}, {}.",
        t.checksum_text()
    );
    if !t.note.is_empty() {
        let _ = writeln!(out, "//! {}", t.note.replace('\n', " "));
    }
    out.push_str("//! Use: `teachbots_brain::AvoidTable::from_rows(AVOID_ROWS)`.\n\n");
    let _ = writeln!(
        out,
        "/// CRC-32 of the tables, as in the JSON file.\npub const CRC32: u32 = 0x{:08x};",
        t.checksum()
    );
    if let Some(a) = &t.avoid {
        out.push_str("\n/// Avoidance rows (16 states × turn right, turn left, forward).\n");
        out.push_str("pub const AVOID_ROWS: [[u8; 3]; 16] = [\n");
        rust_rows(&mut out, a);
        out.push_str("];\n");
    }
    if let Some(f) = &t.follow {
        out.push_str("\n/// Follow rows (9 states × turn right, turn left, forward, stop).\n");
        out.push_str("pub const FOLLOW_ROWS: [[u8; 4]; 9] = [\n");
        rust_rows(&mut out, f);
        out.push_str("];\n");
    }
    out
}

/// The expert follow table: a strong value on the expert action of each state, so that the
/// greedy policy is the scripted teacher's. A yardstick, and a starting point for tests.
pub fn expert_follow_table() -> FollowTable {
    let mut t = FollowTable::zeroed();
    for s in 0..9 {
        let a = teachbots_brain::FollowState::from_index(s)
            .expert_action()
            .index();
        let _ = t.set(s, a, 200);
    }
    t
}
