//! Scenarios: the world, the bodies, the sensors and the brain configuration, read from TOML.
//!
//! Why TOML files and not code: SPEC §4 says every number the paper does not give is ours to
//! choose and must be written where a reader sees it. So a scenario file names every
//! parameter (no field has a default that hides a number), and the built-ins in `scenarios/`
//! at the workspace root are embedded in the binary with `include_str!`.
//!
//! A file with a mistake is refused with its file, line and field: syntax and type errors
//! come from `toml` (its error span gives the line; the field is read off that line),
//! unknown fields are refused by `deny_unknown_fields`, and the semantic checks below name
//! the field path (`dynamics.damping`, `robot[2].id`), whose line is looked up in the text.
//!
//! Where things are: [`spec`] (the checked types a [`Scenario`] is made of), [`file`] (the
//! file's own serde types), [`check`] (ranges and consistency, and the Q-table sources),
//! [`locate`] (the line of a field path and the field at a byte offset, for error messages).
//!
//! Sections the simulator does not read are passed through for the crates that do:
//! `[teacher]` and `[training]` (the simulated person and the training target) belong to
//! teachbots-lab, which parses and checks them from [`Scenario::text`].

use std::path::Path;
use std::sync::Arc;

use teachbots_brain::{Config, LocatorCal};

pub mod check;
pub mod file;
pub mod locate;
pub mod spec;

pub use locate::{field_at, line_col, locate};
pub use spec::{
    BodySpec, BoxSpec, CylinderSpec, DistanceSpec, DynamicsSpec, IrSpec, Kind, PenSpec,
    PhysicsSpec, PlacementSpec, RobotSpec, WallSpec, WorldSpec,
};

/// The built-in scenarios: `(name, TOML text)`.
pub const BUILTINS: [(&str, &str); 4] = [
    ("open", include_str!("../../../../scenarios/open.toml")),
    (
        "follow-training",
        include_str!("../../../../scenarios/follow-training.toml"),
    ),
    (
        "multi-target",
        include_str!("../../../../scenarios/multi-target.toml"),
    ),
    (
        "stand-in",
        include_str!("../../../../scenarios/stand-in.toml"),
    ),
];

/// What can go wrong with a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown or missing field, or a value of the wrong type.
    #[error("{file}:{line}:{column}: field `{field}`: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The field at that place (table path and key).
        field: String,
        /// What `toml` said.
        message: String,
    },
    /// A value out of range or inconsistent with another.
    #[error("{file}:{line}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// 1-based line (0 if the field is not written in the file).
        line: usize,
        /// The field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A Q-table file named by a robot could not be loaded.
    #[error("{file}:{line}: field `{field}`: {source}")]
    Tables {
        /// The scenario file.
        file: String,
        /// 1-based line.
        line: usize,
        /// The field path.
        field: String,
        /// The cause.
        source: Box<teachbots_tables::TableError>,
    },
    /// No built-in scenario has this name.
    #[error(
        "unknown scenario `{0}` (built-ins: open, follow-training, multi-target, stand-in; or give a file path)"
    )]
    Unknown(String),
}

/// A checked scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Where it came from (`builtin:NAME` or a path).
    pub origin: String,
    /// The seed of every random stream.
    pub seed: u64,
    /// Arena, walls, obstacles.
    pub world: WorldSpec,
    /// Time stepping.
    pub physics: PhysicsSpec,
    /// Drive dynamics.
    pub dynamics: DynamicsSpec,
    /// Body.
    pub body: BodySpec,
    /// Distance sensors.
    pub sensors: DistanceSpec,
    /// IR.
    pub ir: IrSpec,
    /// Pens.
    pub pen: PenSpec,
    /// Placement.
    pub placement: PlacementSpec,
    /// The brain configuration every robot runs with.
    pub brain: Config,
    /// `brain.sense.pair` of the file: the brain's locator calibration in the pair model, and
    /// in either model the transmitter law `S = K/L²` that the simulator delivers.
    pub pair_cal: LocatorCal,
    /// The TOML text the scenario was read from (teachbots-lab reads its own sections,
    /// `[teacher]` and `[training]`, from it; later changes to the fields above are not
    /// written back into it).
    pub text: Arc<str>,
    /// The robots, in index order.
    pub robots: Vec<RobotSpec>,
}

impl Scenario {
    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let (_, text) = BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| ScenarioError::Unknown(name.to_owned()))?;
        Self::from_toml(text, &format!("scenarios/{name}.toml"), None)
    }

    /// The TOML text of a built-in.
    pub fn builtin_text(name: &str) -> Option<&'static str> {
        BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
    }

    /// A built-in name, or else a file path.
    pub fn resolve(name_or_path: &str) -> Result<Self, ScenarioError> {
        if Self::builtin_text(name_or_path).is_some() {
            Self::builtin(name_or_path)
        } else if Path::new(name_or_path).exists() {
            Self::load(Path::new(name_or_path))
        } else {
            Err(ScenarioError::Unknown(name_or_path.to_owned()))
        }
    }

    /// Read a scenario file (table paths in it are relative to its folder).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml(&text, &file, path.parent())
    }

    /// Parse and check a scenario. `file` names it in errors; `dir` is where relative table
    /// paths are looked up (None: the current folder).
    pub fn from_toml(text: &str, file: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let f: file::FileScenario = toml::from_str(text).map_err(|e| {
            let offset = e.span().map(|s| s.start).unwrap_or(0);
            let (line, column) = line_col(text, offset);
            ScenarioError::Syntax {
                file: file.to_owned(),
                line,
                column,
                field: field_at(text, offset),
                message: e.message().trim().to_owned(),
            }
        })?;
        let check = check::Checker { text, file };
        check.scenario(f, dir)
    }
}
