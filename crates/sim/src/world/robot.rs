//! One robot of the world: its body state (pose, wheels), its controller, its readings and what
//! it did, its contacts and its pen's trail.

use teachbots_brain::{
    AvoidTable, ChaserBrain, FollowAction, FollowTable, Mode, MotorCommand, Output, Payload, Raw,
    TargetBrain, XorShift32,
};

use super::controller::{Brain, Controller};

use crate::geom::Vec2;
use crate::pen::Trail;
use crate::scenario::Kind;

/// A robot pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// x, cm.
    pub x: f64,
    /// y, cm.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

/// A capture event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capture {
    /// Simulated time, ms.
    pub time_ms: u64,
    /// Index of the chaser.
    pub chaser_index: usize,
    /// Chaser ID.
    pub chaser: u8,
    /// Target ID.
    pub target: u8,
    /// Where the chaser was.
    pub at: Vec2,
}

#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Wheel {
    pub(crate) v: f64,
    pub(crate) a: f64,
}

/// One robot of the world.
#[derive(Clone, Debug)]
pub struct Robot {
    pub(crate) kind: Kind,
    pub(crate) id: u8,
    pub(crate) pos: Vec2,
    pub(crate) dir: Vec2,
    pub(crate) wheels: [Wheel; 2],
    pub(crate) max_speed: f64,
    pub(crate) controller: Controller,
    pub(crate) rng: XorShift32,
    pub(crate) advice: Option<FollowAction>,
    pub(crate) manual: Option<MotorCommand>,
    pub(crate) command: MotorCommand,
    pub(crate) output: Option<Output>,
    pub(crate) raw: Raw,
    pub(crate) payload: Payload,
    pub(crate) contacts: u32,
    pub(crate) contact_steps: u32,
    pub(crate) touching: bool,
    pub(crate) touched: bool,
    pub(crate) trail: Trail,
}

impl Robot {
    /// Kind.
    pub fn kind(&self) -> Kind {
        self.kind
    }
    /// ID (= IR carrier).
    pub fn id(&self) -> u8 {
        self.id
    }
    /// Position, cm.
    pub fn position(&self) -> Vec2 {
        self.pos
    }
    /// Heading as a unit vector.
    pub fn heading_vec(&self) -> Vec2 {
        self.dir
    }
    /// Pose (heading through `libm::atan2`).
    pub fn pose(&self) -> Pose {
        Pose {
            x: self.pos.x,
            y: self.pos.y,
            heading: libm::atan2(self.dir.y, self.dir.x),
        }
    }
    /// Wheel ground speeds `[left, right]` before slip, cm/s.
    pub fn wheel_speeds(&self) -> [f64; 2] {
        [self.wheels[0].v, self.wheels[1].v]
    }
    /// Forward speed (mean of the wheels), cm/s.
    pub fn speed(&self) -> f64 {
        (self.wheels[0].v + self.wheels[1].v) * 0.5
    }
    /// Its controller: its own brain, or an external one.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
    /// Its own brain (None when an external controller has the robot).
    pub fn brain(&self) -> Option<&Brain> {
        match &self.controller {
            Controller::Onboard(b) => Some(b),
            Controller::External(_) => None,
        }
    }
    /// The chaser brain, if its own brain is a chaser's.
    pub fn chaser(&self) -> Option<&ChaserBrain> {
        match self.brain() {
            Some(Brain::Chaser(b)) => Some(b),
            _ => None,
        }
    }
    /// The target brain, if its own brain is a target's.
    pub fn target(&self) -> Option<&TargetBrain> {
        match self.brain() {
            Some(Brain::Target(b)) => Some(b),
            _ => None,
        }
    }
    /// Learning mode.
    pub fn mode(&self) -> Mode {
        self.controller.mode()
    }
    /// The avoidance table.
    pub fn avoid_table(&self) -> &AvoidTable {
        self.controller.avoid_table()
    }
    /// The follow table (None for a target).
    pub fn follow_table(&self) -> Option<&FollowTable> {
        self.controller.follow_table()
    }
    /// Its controller's output of the last control step (None before the first).
    pub fn output(&self) -> Option<&Output> {
        self.output.as_ref()
    }
    /// The raw readings given to the brain in the last control step.
    pub fn raw(&self) -> &Raw {
        &self.raw
    }
    /// The teacher's current advice.
    pub fn advice(&self) -> Option<FollowAction> {
        self.advice
    }
    /// Contacts started (steps at which the robot began touching something).
    pub fn contacts(&self) -> u32 {
        self.contacts
    }
    /// Steps spent touching something.
    pub fn contact_steps(&self) -> u32 {
        self.contact_steps
    }
    /// Whether it touched something in the last step.
    pub fn touching(&self) -> bool {
        self.touching
    }
    /// Its pen's trail.
    pub fn trail(&self) -> &Trail {
        &self.trail
    }
}
