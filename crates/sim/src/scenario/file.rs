//! The scenario file as `serde` reads it: every field named, none with a hidden default.
//! [`super::check`] turns it into a [`super::Scenario`].

use serde::Deserialize;
use teachbots_brain::Levels;

use super::spec::{
    BodySpec, DistanceSpec, DynamicsSpec, IrSpec, Kind, PenSpec, PhysicsSpec, PlacementSpec,
    WorldSpec,
};

/// Enter/leave levels in the file.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileLevels {
    pub(crate) enter: i32,
    pub(crate) leave: i32,
}

impl From<FileLevels> for Levels {
    fn from(l: FileLevels) -> Self {
        Levels::new(l.enter, l.leave)
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileModel {
    Pair,
    Tones,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FilePair {
    pub(crate) k: u32,
    pub(crate) half_sep: u8,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileTones {
    pub(crate) detect: FileLevels,
    pub(crate) close: FileLevels,
    pub(crate) far: FileLevels,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileSense {
    pub(crate) proximity: FileLevels,
    pub(crate) angle: FileLevels,
    pub(crate) too_close: FileLevels,
    pub(crate) too_far: FileLevels,
    pub(crate) targets: Vec<u8>,
    pub(crate) model: FileModel,
    pub(crate) pair: FilePair,
    pub(crate) tones: FileTones,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileDrive {
    pub(crate) forward: i8,
    pub(crate) turn: i8,
    /// Defaults to `turn` (files written before the two were told apart).
    #[serde(default)]
    pub(crate) follow_turn: Option<i8>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileSelection {
    Greedy,
    Roulette,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileRule {
    Excess,
    PlainCap,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileReward {
    StateWeight,
    Plain,
}

#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileAvoidReward {
    #[default]
    Progress,
    Front,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileBrain {
    pub(crate) test_selection: FileSelection,
    pub(crate) follow_rule: FileRule,
    pub(crate) follow_reward: FileReward,
    /// Absent in files written before it existed: the built-in default.
    #[serde(default)]
    pub(crate) avoid_reward: FileAvoidReward,
    pub(crate) avoid_gain: u8,
    pub(crate) follow_gain: u8,
    pub(crate) capture_hold_ms: u16,
    /// Absent in files written before giving way existed: the built-in default.
    #[serde(default = "default_lock_limit_ms")]
    pub(crate) lock_limit_ms: u16,
    #[serde(default = "default_give_way_ms")]
    pub(crate) give_way_ms: u16,
    #[serde(default = "default_escape_ms")]
    pub(crate) escape_ms: u16,
    pub(crate) hold_steps: u8,
    pub(crate) advice_grace_steps: u8,
    pub(crate) drive: FileDrive,
    pub(crate) sense: FileSense,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum FileLearn {
    None,
    Avoid,
    Follow,
    Both,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileRobot {
    pub(crate) kind: Kind,
    pub(crate) id: u8,
    #[serde(default)]
    pub(crate) pose: Option<[f64; 3]>,
    pub(crate) avoid: String,
    #[serde(default)]
    pub(crate) follow: Option<String>,
    pub(crate) learn: FileLearn,
    #[serde(default)]
    pub(crate) max_speed: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileScenario {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) seed: u64,
    pub(crate) world: WorldSpec,
    pub(crate) physics: PhysicsSpec,
    pub(crate) dynamics: DynamicsSpec,
    pub(crate) body: BodySpec,
    pub(crate) distance_sensors: DistanceSpec,
    pub(crate) ir: IrSpec,
    pub(crate) pen: PenSpec,
    pub(crate) placement: PlacementSpec,
    pub(crate) brain: FileBrain,
    /// Read by teachbots-lab (the simulated person) from the text; here only accepted (it must
    /// be a table).
    #[allow(dead_code)]
    #[serde(default)]
    pub(crate) teacher: Option<toml::Table>,
    /// Read by teachbots-lab (the training target) from the text; here only accepted.
    #[allow(dead_code)]
    #[serde(default)]
    pub(crate) training: Option<toml::Table>,
    pub(crate) robot: Vec<FileRobot>,
}

fn default_lock_limit_ms() -> u16 {
    teachbots_brain::DEFAULT_CONFIG.lock_limit_ms
}

fn default_escape_ms() -> u16 {
    teachbots_brain::DEFAULT_CONFIG.escape_ms
}

fn default_give_way_ms() -> u16 {
    teachbots_brain::DEFAULT_CONFIG.give_way_ms
}
