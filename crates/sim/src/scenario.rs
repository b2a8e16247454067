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

use std::path::{Path, PathBuf};

use serde::Deserialize;
use teachbots_brain::{
    AvoidTable, Config, Drive, FollowReward, FollowRule, FollowTable, Levels, LocatorCal, Mode,
    SenseConfig, SensorModel, ToneCal,
};

use crate::tables;

/// The built-in scenarios: `(name, TOML text)`.
pub const BUILTINS: [(&str, &str); 3] = [
    ("open", include_str!("../../../scenarios/open.toml")),
    (
        "follow-training",
        include_str!("../../../scenarios/follow-training.toml"),
    ),
    (
        "multi-target",
        include_str!("../../../scenarios/multi-target.toml"),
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
        "unknown scenario `{0}` (built-ins: open, follow-training, multi-target; or give a file path)"
    )]
    Unknown(String),
}

/// A wall segment, in cm.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// One end `[x, y]`.
    pub from: [f64; 2],
    /// The other end.
    pub to: [f64; 2],
}

/// A box obstacle, in cm.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Centre `[x, y]`.
    pub center: [f64; 2],
    /// `[width, height]` before rotation.
    pub size: [f64; 2],
    /// Rotation, degrees counter-clockwise.
    pub angle_deg: f64,
}

/// A cylinder obstacle, in cm.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// Centre `[x, y]`.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// The arena: a walled rectangle `0..width × 0..height` plus walls and obstacles inside.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Width (x), cm.
    pub width: f64,
    /// Height (y), cm.
    pub height: f64,
    /// Extra wall segments.
    #[serde(default)]
    pub wall: Vec<WallSpec>,
    /// Box obstacles.
    #[serde(default, rename = "box")]
    pub boxes: Vec<BoxSpec>,
    /// Cylinder obstacles.
    #[serde(default)]
    pub cylinder: Vec<CylinderSpec>,
}

/// Time stepping.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// The control step (brain period), ms.
    pub control_step_ms: u32,
    /// Physics sub-steps per control step.
    pub substeps: u32,
}

/// Wheel drive dynamics (see `world` for the model).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DynamicsSpec {
    /// Wheel speed at a command of 100 %, cm/s.
    pub max_speed: f64,
    /// Natural frequency of the wheel-speed response, Hz.
    pub natural_hz: f64,
    /// Damping ratio (< 1: underdamped, overshoots).
    pub damping: f64,
    /// Torque limit as the largest wheel acceleration, cm/s².
    pub max_accel: f64,
    /// Wheel-speed noise: standard deviation relative to the speed.
    pub speed_noise: f64,
}

/// The robot body.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Radius, cm.
    pub radius: f64,
    /// Distance between the wheels, cm.
    pub wheel_base: f64,
}

/// Distance sensors (see `world::distance_response`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DistanceSpec {
    /// Directions of front-left, front-right, left, right, degrees from the heading.
    pub angles_deg: [f64; 4],
    /// Rays per sensor, spread evenly over the aperture.
    pub rays: u32,
    /// Full aperture, degrees.
    pub aperture_deg: f64,
    /// Range from the body surface, cm; nothing further is seen.
    pub range: f64,
    /// `c` of the response curve, cm.
    pub scale: f64,
    /// ADC value at contact.
    pub max_adc: f64,
    /// ADC noise, standard deviation in counts.
    pub noise: f64,
}

/// IR transmitters and receivers (see `world` for the model).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IrSpec {
    /// Half-angle of each receiver's aperture around its facing, degrees.
    pub aperture_deg: f64,
    /// The floor: a strength below this is not heard.
    pub floor: f64,
    /// Strength noise, standard deviation relative to the strength.
    pub noise: f64,
    /// Tone model: facings of the left, middle and right detectors, degrees.
    pub tone_angles_deg: [f64; 3],
    /// Tone model: distance of the detectors from the centre, cm.
    pub tone_radius: f64,
    /// Tone model: half-angle of each detector's aperture around its facing, degrees.
    pub tone_aperture_deg: f64,
}

/// Pens.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PenSpec {
    /// A trail point is kept once the robot has moved this far from the last one, cm.
    pub min_step: f64,
    /// At most this many points per robot; past it the trail is thinned to half.
    pub max_points: usize,
}

/// Where robots start.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    /// Random poses each trial (poses in the file are then ignored).
    pub random: bool,
    /// Smallest free gap around a randomly placed robot, cm.
    pub margin: f64,
}

/// Enter/leave levels in the file.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct FileLevels {
    enter: i32,
    leave: i32,
}

impl From<FileLevels> for Levels {
    fn from(l: FileLevels) -> Self {
        Levels::new(l.enter, l.leave)
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum FileModel {
    Pair,
    Tones,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePair {
    k: u32,
    half_sep: u8,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTones {
    detect: FileLevels,
    close: FileLevels,
    far: FileLevels,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSense {
    proximity: FileLevels,
    angle: FileLevels,
    too_close: FileLevels,
    too_far: FileLevels,
    targets: Vec<u8>,
    model: FileModel,
    pair: FilePair,
    tones: FileTones,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDrive {
    forward: i8,
    turn: i8,
    /// Defaults to `turn` (files written before the two were told apart).
    #[serde(default)]
    follow_turn: Option<i8>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FileSelection {
    Greedy,
    Roulette,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FileRule {
    Excess,
    PlainCap,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FileReward {
    StateWeight,
    Plain,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileBrain {
    test_selection: FileSelection,
    follow_rule: FileRule,
    follow_reward: FileReward,
    avoid_gain: u8,
    follow_gain: u8,
    capture_hold_ms: u16,
    hold_steps: u8,
    advice_grace_steps: u8,
    drive: FileDrive,
    sense: FileSense,
}

/// Robot kind.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Follows and captures targets; carries the directional IR receivers.
    Chaser,
    /// Wanders by avoidance; stops when captured.
    Target,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum FileLearn {
    None,
    Avoid,
    Follow,
    Both,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRobot {
    kind: Kind,
    id: u8,
    #[serde(default)]
    pose: Option<[f64; 3]>,
    avoid: String,
    #[serde(default)]
    follow: Option<String>,
    learn: FileLearn,
    #[serde(default)]
    max_speed: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    name: String,
    description: String,
    seed: u64,
    world: WorldSpec,
    physics: PhysicsSpec,
    dynamics: DynamicsSpec,
    body: BodySpec,
    distance_sensors: DistanceSpec,
    ir: IrSpec,
    pen: PenSpec,
    placement: PlacementSpec,
    brain: FileBrain,
    #[serde(default)]
    teacher: HumanParams,
    #[serde(default)]
    training: TargetDrive,
    robot: Vec<FileRobot>,
}

/// One robot of a scenario, with its tables loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSpec {
    /// Kind.
    pub kind: Kind,
    /// ID = IR carrier, 0..=15.
    pub id: u8,
    /// Start pose `[x cm, y cm, heading degrees]` (used when placement is not random).
    pub pose: Option<[f64; 3]>,
    /// Avoidance table.
    pub avoid: AvoidTable,
    /// Follow table (chasers).
    pub follow: FollowTable,
    /// Which tables learn.
    pub mode: Mode,
    /// Max wheel speed of this robot, cm/s (None: `dynamics.max_speed`).
    pub max_speed: Option<f64>,
}

/// How a simulated person teaches (`[teacher]` of a scenario; the lab's `SimulatedHuman`
/// reads it, the simulator itself does not).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HumanParams {
    /// Time from a change of the lights to the person's response, ms.
    pub reaction_ms: u32,
    /// Chance that a response is a wrong button (uniform over the other three), 0..1.
    pub error_rate: f64,
    /// Attention lapses per minute (the person looks away and keeps holding the button).
    pub lapses_per_min: f64,
    /// How long a lapse lasts, ms.
    pub lapse_ms: u32,
}

impl Default for HumanParams {
    /// A person watching closely: 400 ms to react, 10 % wrong buttons, a 2 s lapse twice a
    /// minute. (Our numbers: the paper does not measure its teachers.)
    fn default() -> Self {
        Self {
            reaction_ms: 400,
            error_rate: 0.10,
            lapses_per_min: 2.0,
            lapse_ms: 2000,
        }
    }
}

/// How the training target moves while a chaser is taught (`[training]` of a scenario; the
/// lab's `TargetDriver` runs it, the simulator itself does not). The "special training
/// environment" of the paper, as the target's behaviour rather than walls: it alternates
/// drives, stops and turns on the spot — too close when it stops, left and right when it turns
/// and drives off — and is set down anew in front of the chaser every few seconds, in one of
/// the nine (distance band × side) classes (bands weighted by `relocate_bands`, sides
/// uniform), which also brings the "too far" states that a target slower than the chaser never
/// opens up by driving. Its own avoidance
/// takes over whenever a distance sensor sees something.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetDrive {
    /// Drive phases last this long, ms (min, max).
    pub drive_ms: [u32; 2],
    /// Stop phases, ms (min, max).
    pub stop_ms: [u32; 2],
    /// Turn phases, ms (min, max).
    pub turn_ms: [u32; 2],
    /// Wheel speed while cruising, % of the target's max speed.
    pub drive_pct: i8,
    /// Wheel speed in a sprint (one drive phase in three), % of the target's max speed.
    pub sprint_pct: i8,
    /// Wheel speed while turning, %.
    pub turn_pct: i8,
    /// Time between relocations of the target, ms (min, max); `[0, 0]` never relocates.
    /// A relocation puts the target down somewhere in front of the chaser, the way a person
    /// picks up the target robot and sets it down elsewhere (a Webots supervisor does the
    /// same): the chaser then meets the state of a target that appears at that distance and
    /// bearing, as after a capture in multi-target tracking, including "too far" states that a
    /// target no faster than the chaser can never open up by driving.
    pub relocate_ms: [u32; 2],
    /// Distance of a relocated target from the chaser, centre to centre, cm (min, max).
    pub relocate_cm: [u32; 2],
    /// Largest bearing of a relocated target off the chaser's heading, degrees (either side).
    pub relocate_deg: u32,
    /// How often a relocation sets the target down too close, in the band and too far
    /// (weights). Following by itself already keeps the chaser in the near and in-band states
    /// much of the time, so the far ones get more weight.
    pub relocate_bands: [u8; 3],
}

impl TargetDrive {
    /// The training target of the built-in `follow-training` (see the field docs).
    pub const DEFAULT: Self = Self {
        drive_ms: [1000, 3000],
        stop_ms: [500, 2000],
        turn_ms: [300, 900],
        drive_pct: 50,
        sprint_pct: 100,
        turn_pct: 40,
        relocate_ms: [1500, 3000],
        relocate_cm: [8, 55],
        relocate_deg: 50,
        relocate_bands: [1, 1, 2],
    };
}

impl Default for TargetDrive {
    fn default() -> Self {
        Self::DEFAULT
    }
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
    /// The simulated person who teaches in this scenario (`[teacher]`, optional).
    pub teacher: HumanParams,
    /// The training target's behaviour while a chaser is taught (`[training]`, optional).
    pub training: TargetDrive,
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
        let f: FileScenario = toml::from_str(text).map_err(|e| {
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
        let check = Checker { text, file };
        check.scenario(f, dir)
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    (line, col)
}

/// The field at a byte offset: the enclosing `[table]` header and the key of that line.
fn field_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[offset..]
        .find('\n')
        .map(|i| offset + i)
        .unwrap_or(text.len());
    let line = text[line_start..line_end].trim();
    let mut table = String::new();
    for l in text[..line_start].lines() {
        let l = l.trim();
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').trim().to_owned();
        }
    }
    if line.starts_with('[') {
        return line
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_owned();
    }
    let key = line.split('=').next().unwrap_or("").trim();
    match (table.is_empty(), key.is_empty()) {
        (true, _) => key.to_owned(),
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}

/// Split `a.b[2].c` into `[("a", None), ("b", Some(2)), ("c", None)]`.
fn split_path(path: &str) -> Vec<(&str, Option<usize>)> {
    path.split('.')
        .map(|seg| match seg.find('[') {
            Some(i) => (
                &seg[..i],
                seg[i + 1..].trim_end_matches(']').parse::<usize>().ok(),
            ),
            None => (seg, None),
        })
        .collect()
}

/// The 1-based line where a field path such as `world.cylinder[1].radius` is written (0 if
/// it cannot be found). Looks for the longest table header that the path starts with, then the
/// next segment as a key in that table (so a field of an inline table gives its key's line).
pub fn locate(text: &str, path: &str) -> usize {
    let segs = split_path(path);
    for k in (0..segs.len()).rev() {
        let names: Vec<&str> = segs[..k].iter().map(|(n, _)| *n).collect();
        let header = names.join(".");
        let want = if k > 0 { segs[k - 1].1 } else { None };
        let key = segs[k].0;
        let sub = if header.is_empty() {
            key.to_owned()
        } else {
            format!("{header}.{key}")
        };
        let mut in_section = header.is_empty();
        let mut count = 0usize;
        for (no, l) in text.lines().enumerate() {
            let t = l.split('#').next().unwrap_or("").trim();
            if t.starts_with('[') {
                let name = t.trim_matches(|c| c == '[' || c == ']').trim();
                if name == header {
                    in_section = want.is_none_or(|w| w == count);
                    count += 1;
                } else {
                    if name == sub && (in_section || want.is_none()) {
                        return no + 1;
                    }
                    in_section = false;
                }
                continue;
            }
            if in_section && t.contains('=') && t.split('=').next().unwrap_or("").trim() == key {
                return no + 1;
            }
        }
    }
    0
}

struct Checker<'a> {
    text: &'a str,
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_owned(),
            line: locate(self.text, field),
            field: field.to_owned(),
            message: message.into(),
        }
    }

    fn range(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            // `{v:e}` for a value whose digits would fill a line (1e300 has 301).
            let shown = format!("{v}");
            let shown = if shown.len() > 24 {
                format!("{v:e}")
            } else {
                shown
            };
            Err(self.err(field, format!("{shown} is outside {lo}..={hi}")))
        }
    }

    fn levels(&self, field: &str, l: FileLevels, rising: bool) -> Result<Levels, ScenarioError> {
        let ok = if rising {
            l.leave <= l.enter
        } else {
            l.leave >= l.enter
        };
        if !ok {
            let want = if rising { "at most" } else { "at least" };
            return Err(self.err(
                &format!("{field}.leave"),
                format!("leave ({}) must be {want} enter ({})", l.leave, l.enter),
            ));
        }
        Ok(l.into())
    }

    fn scenario(&self, f: FileScenario, dir: Option<&Path>) -> Result<Scenario, ScenarioError> {
        let w = &f.world;
        self.range("world.width", w.width, 10.0, 100_000.0)?;
        self.range("world.height", w.height, 10.0, 100_000.0)?;
        for (i, c) in w.cylinder.iter().enumerate() {
            self.range(&format!("world.cylinder[{i}].radius"), c.radius, 0.1, 1e5)?;
        }
        for (i, b) in w.boxes.iter().enumerate() {
            self.range(
                &format!("world.box[{i}].size"),
                b.size[0].min(b.size[1]),
                0.1,
                1e5,
            )?;
        }
        if f.physics.control_step_ms == 0 || f.physics.control_step_ms > 1000 {
            return Err(self.err("physics.control_step_ms", "must be in 1..=1000"));
        }
        if f.physics.substeps == 0 || f.physics.substeps > 64 {
            return Err(self.err("physics.substeps", "must be in 1..=64"));
        }
        let d = &f.dynamics;
        self.range("dynamics.max_speed", d.max_speed, 0.1, 1000.0)?;
        self.range("dynamics.natural_hz", d.natural_hz, 0.1, 100.0)?;
        self.range("dynamics.damping", d.damping, 0.01, 2.0)?;
        self.range("dynamics.max_accel", d.max_accel, 1.0, 1e5)?;
        self.range("dynamics.speed_noise", d.speed_noise, 0.0, 0.5)?;
        self.range("body.radius", f.body.radius, 0.5, 100.0)?;
        self.range("body.wheel_base", f.body.wheel_base, 0.5, 200.0)?;
        // No tunnelling: a sub-step may move a robot (with 2x overshoot headroom) by at most a
        // quarter of its radius, so collision push-out always finds the right side of a wall.
        let dt = f64::from(f.physics.control_step_ms) / 1000.0 / f64::from(f.physics.substeps);
        let fastest = f
            .robot
            .iter()
            .filter_map(|r| r.max_speed)
            .fold(d.max_speed, f64::max);
        if 2.0 * fastest * dt > f.body.radius / 4.0 {
            return Err(self.err(
                "physics.substeps",
                format!(
                    "too few: a sub-step of {:.4} s moves a robot up to {:.2} cm, more than a quarter of its radius",
                    dt,
                    2.0 * fastest * dt
                ),
            ));
        }
        let s = &f.distance_sensors;
        for (i, a) in s.angles_deg.iter().enumerate() {
            self.range(
                &format!("distance_sensors.angles_deg[{i}]"),
                *a,
                -180.0,
                180.0,
            )?;
        }
        if s.rays == 0 || s.rays > 16 {
            return Err(self.err("distance_sensors.rays", "must be in 1..=16"));
        }
        self.range("distance_sensors.aperture_deg", s.aperture_deg, 0.0, 180.0)?;
        self.range("distance_sensors.range", s.range, 0.1, 1000.0)?;
        self.range("distance_sensors.scale", s.scale, 0.01, 1000.0)?;
        self.range("distance_sensors.max_adc", s.max_adc, 1.0, 255.0)?;
        self.range("distance_sensors.noise", s.noise, 0.0, 100.0)?;
        let ir = &f.ir;
        self.range("ir.aperture_deg", ir.aperture_deg, 1.0, 180.0)?;
        self.range("ir.floor", ir.floor, 1.0, 4e9)?;
        self.range("ir.noise", ir.noise, 0.0, 0.5)?;
        self.range("ir.tone_radius", ir.tone_radius, 0.0, f.body.radius)?;
        self.range("ir.tone_aperture_deg", ir.tone_aperture_deg, 1.0, 180.0)?;
        self.range("pen.min_step", f.pen.min_step, 0.01, 1000.0)?;
        if f.pen.max_points < 16 {
            return Err(self.err("pen.max_points", "must be at least 16"));
        }
        self.range("placement.margin", f.placement.margin, 0.0, 1000.0)?;

        let t = &f.teacher;
        self.range("teacher.error_rate", t.error_rate, 0.0, 1.0)?;
        self.range("teacher.lapses_per_min", t.lapses_per_min, 0.0, 60.0)?;
        if t.reaction_ms > 10_000 {
            return Err(self.err("teacher.reaction_ms", "must be at most 10000 ms"));
        }
        let g = &f.training;
        for (name, v) in [
            ("training.drive_pct", g.drive_pct),
            ("training.sprint_pct", g.sprint_pct),
            ("training.turn_pct", g.turn_pct),
        ] {
            if !(-100..=100).contains(&v) {
                return Err(self.err(name, "must be in -100..=100"));
            }
        }
        for (name, [lo, hi]) in [
            ("training.drive_ms", g.drive_ms),
            ("training.stop_ms", g.stop_ms),
            ("training.turn_ms", g.turn_ms),
        ] {
            if lo > hi || hi > 600_000 {
                return Err(self.err(name, "must be [min, max] ms with min <= max <= 600000"));
            }
        }
        match g.relocate_ms {
            [0, 0] => {}
            [lo, hi] if (200..=hi).contains(&lo) && hi <= 600_000 => {}
            _ => {
                return Err(self.err(
                    "training.relocate_ms",
                    "must be [0, 0] (never) or [min, max] ms with 200 <= min <= max <= 600000",
                ));
            }
        }
        let [near, far] = g.relocate_cm;
        if near > far || far > 1000 {
            return Err(self.err(
                "training.relocate_cm",
                "must be [min, max] cm with min <= max <= 1000",
            ));
        }
        if g.relocate_bands.iter().all(|&b| b == 0) {
            return Err(self.err(
                "training.relocate_bands",
                "at least one weight must be positive",
            ));
        }
        if g.relocate_deg > 90 {
            return Err(self.err(
                "training.relocate_deg",
                "must be at most 90 (the receivers hear the front half-plane)",
            ));
        }
        let brain = self.brain(&f.brain, f.body.radius)?;
        let pair_cal = LocatorCal {
            k: f.brain.sense.pair.k,
            half_sep: f.brain.sense.pair.half_sep,
        };
        let robots = self.robots(&f, dir)?;
        Ok(Scenario {
            name: f.name,
            description: f.description,
            origin: self.file.to_owned(),
            seed: f.seed,
            world: f.world,
            physics: f.physics,
            dynamics: f.dynamics,
            body: f.body,
            sensors: f.distance_sensors,
            ir: f.ir,
            pen: f.pen,
            placement: f.placement,
            brain,
            pair_cal,
            teacher: f.teacher,
            training: f.training,
            robots,
        })
    }

    fn brain(&self, b: &FileBrain, radius: f64) -> Result<Config, ScenarioError> {
        let s = &b.sense;
        let mut targets = 0u16;
        for (i, &t) in s.targets.iter().enumerate() {
            if t > teachbots_brain::sense::MAX_ID {
                return Err(self.err(
                    &format!("brain.sense.targets[{i}]"),
                    format!("ID {t} is above 15"),
                ));
            }
            targets |= 1 << t;
        }
        if s.pair.k == 0 || s.pair.k > teachbots_brain::locator::K_MAX {
            return Err(self.err(
                "brain.sense.pair.k",
                format!("must be in 1..={}", teachbots_brain::locator::K_MAX),
            ));
        }
        if s.pair.half_sep == 0 || f64::from(s.pair.half_sep) > radius {
            return Err(self.err(
                "brain.sense.pair.half_sep",
                "the receivers must sit on the body: 1..=body.radius",
            ));
        }
        let follow_turn = b.drive.follow_turn.unwrap_or(b.drive.turn);
        for (name, v) in [
            ("forward", b.drive.forward),
            ("turn", b.drive.turn),
            ("follow_turn", follow_turn),
        ] {
            if !(-100..=100).contains(&v) {
                return Err(self.err(&format!("brain.drive.{name}"), "must be in -100..=100"));
            }
        }
        let cal = LocatorCal {
            k: s.pair.k,
            half_sep: s.pair.half_sep,
        };
        let tones = ToneCal {
            detect: self.levels("brain.sense.tones.detect", s.tones.detect, true)?,
            close: self.levels("brain.sense.tones.close", s.tones.close, true)?,
            far: self.levels("brain.sense.tones.far", s.tones.far, false)?,
        };
        Ok(Config {
            sense: SenseConfig {
                proximity: self.levels("brain.sense.proximity", s.proximity, true)?,
                model: match s.model {
                    FileModel::Pair => SensorModel::Pair(cal),
                    FileModel::Tones => SensorModel::Tones(tones),
                },
                angle: self.levels("brain.sense.angle", s.angle, true)?,
                too_close: self.levels("brain.sense.too_close", s.too_close, false)?,
                too_far: self.levels("brain.sense.too_far", s.too_far, true)?,
                targets,
            },
            test_selection: match b.test_selection {
                FileSelection::Greedy => teachbots_brain::Selection::Greedy,
                FileSelection::Roulette => teachbots_brain::Selection::Roulette,
            },
            follow_rule: match b.follow_rule {
                FileRule::Excess => FollowRule::Excess,
                FileRule::PlainCap => FollowRule::PlainCap,
            },
            follow_reward: match b.follow_reward {
                FileReward::StateWeight => FollowReward::StateWeight,
                FileReward::Plain => FollowReward::Plain,
            },
            avoid_gain: b.avoid_gain,
            follow_gain: b.follow_gain,
            capture_hold_ms: b.capture_hold_ms,
            hold_steps: b.hold_steps,
            advice_grace_steps: b.advice_grace_steps,
            drive: Drive {
                forward: b.drive.forward,
                turn: b.drive.turn,
                follow_turn,
            },
        })
    }

    fn robots(
        &self,
        f: &FileScenario,
        dir: Option<&Path>,
    ) -> Result<Vec<RobotSpec>, ScenarioError> {
        if f.robot.is_empty() {
            return Err(self.err("robot", "a scenario needs at least one [[robot]]"));
        }
        let mut seen = 0u16;
        let mut out = Vec::new();
        for (i, r) in f.robot.iter().enumerate() {
            let at = |k: &str| format!("robot[{i}].{k}");
            if r.id > teachbots_brain::sense::MAX_ID {
                return Err(self.err(&at("id"), format!("ID {} is above 15", r.id)));
            }
            if seen & (1 << r.id) != 0 {
                return Err(self.err(&at("id"), format!("ID {} is used twice", r.id)));
            }
            seen |= 1 << r.id;
            match r.pose {
                Some([x, y, h]) => {
                    let rad = f.body.radius;
                    let inside = (rad..=f.world.width - rad).contains(&x)
                        && (rad..=f.world.height - rad).contains(&y);
                    if !inside || !h.is_finite() {
                        return Err(self.err(
                            &at("pose"),
                            format!(
                                "[{x}, {y}] is not inside the arena (keep a radius from the walls)"
                            ),
                        ));
                    }
                }
                None if !f.placement.random => {
                    return Err(self.err(
                        &at("pose"),
                        "missing: give a pose or set placement.random = true",
                    ));
                }
                None => {}
            }
            if let Some(v) = r.max_speed {
                self.range(&at("max_speed"), v, 0.1, 1000.0)?;
            }
            let avoid = self.avoid_table(&r.avoid, &at("avoid"), dir)?;
            let follow = match (&r.follow, r.kind) {
                (Some(src), _) => self.follow_table(src, &at("follow"), dir)?,
                (None, Kind::Target) => FollowTable::zeroed(),
                (None, Kind::Chaser) => {
                    return Err(self.err(&at("follow"), "a chaser needs a follow table"));
                }
            };
            let mode = match r.learn {
                FileLearn::None => Mode::TEST,
                FileLearn::Avoid => Mode {
                    learn_avoid: true,
                    learn_follow: false,
                },
                FileLearn::Follow => Mode {
                    learn_avoid: false,
                    learn_follow: true,
                },
                FileLearn::Both => Mode {
                    learn_avoid: true,
                    learn_follow: true,
                },
            };
            out.push(RobotSpec {
                kind: r.kind,
                id: r.id,
                pose: r.pose,
                avoid,
                follow,
                mode,
                max_speed: r.max_speed,
            });
        }
        Ok(out)
    }

    fn table_file(
        &self,
        src: &str,
        field: &str,
        dir: Option<&Path>,
    ) -> Result<teachbots_tables::Tables, ScenarioError> {
        let p = PathBuf::from(src);
        let p = match dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p,
        };
        teachbots_tables::load(&p).map_err(|source| ScenarioError::Tables {
            file: self.file.to_owned(),
            line: locate(self.text, field),
            field: field.to_owned(),
            source: Box::new(source),
        })
    }

    fn avoid_table(
        &self,
        src: &str,
        field: &str,
        dir: Option<&Path>,
    ) -> Result<AvoidTable, ScenarioError> {
        match src {
            "builtin:hand" => Ok(tables::hand_avoid_table()),
            "builtin:zero" => Ok(AvoidTable::zeroed()),
            s if s.starts_with("builtin:") => Err(self.err(
                field,
                format!(
                    "unknown built-in avoidance table `{s}` (builtin:hand, builtin:zero, or a file)"
                ),
            )),
            s => self
                .table_file(s, field, dir)?
                .avoid
                .ok_or_else(|| self.err(field, format!("`{s}` has no avoidance table"))),
        }
    }

    fn follow_table(
        &self,
        src: &str,
        field: &str,
        dir: Option<&Path>,
    ) -> Result<FollowTable, ScenarioError> {
        match src {
            "builtin:expert" => Ok(tables::expert_follow_table()),
            "builtin:zero" => Ok(FollowTable::zeroed()),
            s if s.starts_with("builtin:") => Err(self.err(
                field,
                format!(
                    "unknown built-in follow table `{s}` (builtin:expert, builtin:zero, or a file)"
                ),
            )),
            s => self
                .table_file(s, field, dir)?
                .follow
                .ok_or_else(|| self.err(field, format!("`{s}` has no follow table"))),
        }
    }
}
