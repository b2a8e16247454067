//! The checked parts of a scenario: arena, time stepping, wheel dynamics, body, sensors,
//! pens, placement, robots.

use serde::Deserialize;
use teachbots_brain::{AvoidTable, FollowTable, Mode};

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

/// Robot kind.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Follows and captures targets; carries the directional IR receivers.
    Chaser,
    /// Wanders by avoidance; stops when captured.
    Target,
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
