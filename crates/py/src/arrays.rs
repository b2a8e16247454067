//! What a world holds, written into flat buffers that become numpy arrays without a copy.
//!
//! Every reader here walks the robots of one world in index order and writes into a slice
//! laid out `[robot][field]`; a batch of worlds is the same slice `[world][robot][field]`,
//! filled world by world (in parallel for large batches). The buffers are `Vec`s handed to
//! numpy as they are (`into_pyarray` moves the allocation), or a caller's own array (`out=`).
//! Nothing is made per robot on the Python side.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{Element, IntoPyArray, PyArrayDyn};
use pyo3::prelude::*;
use teachbots_brain::sense::follow_view;
use teachbots_brain::trigger::TriggerBank;
use teachbots_brain::{Behaviour, FollowState, FollowTable, Level, NO_ID};
use teachbots_sim::{Kind, World};

use crate::errors;

/// IR carriers (= robot IDs) a reading is indexed by: IDs are 0..=15.
pub const CARRIERS: usize = 16;

/// A numpy array of `shape` that takes over `v` (no copy).
pub fn array<'py, T: Element>(
    py: Python<'py>,
    shape: &[usize],
    v: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), v).map_err(|e| errors::value(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// Poses `[x cm, y cm, heading rad]` per robot.
pub fn poses(w: &World, out: &mut [f64]) {
    for (r, o) in w.robots().iter().zip(out.chunks_exact_mut(3)) {
        let p = r.pose();
        o.copy_from_slice(&[p.x, p.y, p.heading]);
    }
}

/// Wheel ground speeds `[left, right]` cm/s per robot.
pub fn wheels(w: &World, out: &mut [f64]) {
    for (r, o) in w.robots().iter().zip(out.chunks_exact_mut(2)) {
        o.copy_from_slice(&r.wheel_speeds());
    }
}

/// The four distance sensors' ADC values (front-left, front-right, left, right) per robot.
pub fn distance(w: &World, out: &mut [u8]) {
    for (r, o) in w.robots().iter().zip(out.chunks_exact_mut(4)) {
        o.copy_from_slice(&r.raw().distance);
    }
}

/// IR heard per robot and carrier: the three receiver strengths (0: not heard), and the
/// payload `[from, captive]` (255: none).
pub fn ir(w: &World, strength: &mut [u32], payload: &mut [u8]) {
    strength.fill(0);
    payload.fill(NO_ID);
    let per = CARRIERS * 3;
    for (i, r) in w.robots().iter().enumerate() {
        for ch in r.raw().ir.channels() {
            let c = usize::from(ch.carrier);
            if c >= CARRIERS {
                continue;
            }
            let s = i * per + c * 3;
            strength[s..s + 3].copy_from_slice(&ch.strength);
            if let Some(p) = ch.payload {
                let q = (i * CARRIERS + c) * 2;
                payload[q..q + 2].copy_from_slice(&[p.from, p.captive]);
            }
        }
    }
}

/// The controllers' outputs of the last step, one column per field.
#[derive(Default)]
pub struct Outputs {
    /// Wheel commands `[left, right]`, % of max speed.
    pub motor: Vec<i8>,
    /// The light bits.
    pub lights: Vec<u8>,
    /// Which behaviour drove the wheels ([`NO_OUTPUT`] before the first step).
    pub behaviour: Vec<u8>,
    /// The behaviour's state (follow: 0..=8, avoid: 0..=15).
    pub state: Vec<u8>,
    /// The behaviour's action (a column of its table).
    pub action: Vec<u8>,
    /// Whether the action was the teacher's.
    pub advised: Vec<bool>,
    /// The reward the brain learned from (0 when none; see `rewarded`).
    pub reward: Vec<i8>,
    /// Whether the brain learned from a reward in the step.
    pub rewarded: Vec<bool>,
    /// The target captured in the step (255: none).
    pub captured: Vec<u8>,
}

/// `behaviour`: 0 avoid, 1 follow, 2 captured (a target standing still), 255 no output yet
/// (before the first step).
pub const NO_OUTPUT: u8 = 255;

impl Outputs {
    /// Empty columns for `n` robots.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            motor: Vec::with_capacity(2 * n),
            lights: Vec::with_capacity(n),
            behaviour: Vec::with_capacity(n),
            state: Vec::with_capacity(n),
            action: Vec::with_capacity(n),
            advised: Vec::with_capacity(n),
            reward: Vec::with_capacity(n),
            rewarded: Vec::with_capacity(n),
            captured: Vec::with_capacity(n),
        }
    }

    /// Append every robot of `w`.
    pub fn push(&mut self, w: &World) {
        for r in w.robots() {
            match r.output() {
                Some(o) => {
                    self.motor.extend([o.motor.left, o.motor.right]);
                    self.lights.push(o.lights.0);
                    self.behaviour.push(o.report.behaviour as u8);
                    self.state.push(o.report.state);
                    self.action.push(o.report.action);
                    self.advised.push(o.report.advised);
                    self.reward.push(o.report.reward.unwrap_or(0));
                    self.rewarded.push(o.report.reward.is_some());
                    self.captured.push(o.report.captured.unwrap_or(NO_ID));
                }
                None => {
                    self.motor.extend([0, 0]);
                    self.lights.push(0);
                    self.behaviour.push(NO_OUTPUT);
                    self.state.push(0);
                    self.action.push(0);
                    self.advised.push(false);
                    self.reward.push(0);
                    self.rewarded.push(false);
                    self.captured.push(NO_ID);
                }
            }
        }
    }

    /// As a dict of arrays, each of shape `lead + [field dims]`.
    pub fn into_dict<'py>(
        self,
        py: Python<'py>,
        lead: &[usize],
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        let mut two = lead.to_vec();
        two.push(2);
        d.set_item("motor", array(py, &two, self.motor)?)?;
        d.set_item("lights", array(py, lead, self.lights)?)?;
        d.set_item("behaviour", array(py, lead, self.behaviour)?)?;
        d.set_item("state", array(py, lead, self.state)?)?;
        d.set_item("action", array(py, lead, self.action)?)?;
        d.set_item("advised", array(py, lead, self.advised)?)?;
        d.set_item("reward", array(py, lead, self.reward)?)?;
        d.set_item("rewarded", array(py, lead, self.rewarded)?)?;
        d.set_item("captured", array(py, lead, self.captured)?)?;
        Ok(d)
    }
}

/// Follow tables per robot (zeros for a robot without one: a target).
pub fn follow_tables(w: &World, out: &mut [u8]) {
    for (r, o) in w.robots().iter().zip(out.chunks_exact_mut(36)) {
        let t = r
            .follow_table()
            .copied()
            .unwrap_or_else(FollowTable::zeroed);
        o.copy_from_slice(t.rows().as_flattened());
    }
}

/// Avoidance tables per robot.
pub fn avoid_tables(w: &World, out: &mut [u8]) {
    for (r, o) in w.robots().iter().zip(out.chunks_exact_mut(48)) {
        o.copy_from_slice(r.avoid_table().rows().as_flattened());
    }
}

/// Kinds per robot: 0 chaser, 1 target.
pub fn kind_code(k: Kind) -> u8 {
    match k {
        Kind::Chaser => 0,
        Kind::Target => 1,
    }
}

/// What a chaser perceives of the target it follows, as its brain computes it: the locked
/// target's `D` (cm) and `cos φ × 100` from the brain's view of its carrier in this step's
/// readings, and the follow state of the brain's report. None when it follows no target (or
/// is not a chaser).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Following {
    /// `D`, cm (0 with the tone model, which has no distance figure).
    pub distance_cm: u8,
    /// `cos φ × 100`, positive to the left (0 with the tone model).
    pub cos100: i8,
    /// The follow state.
    pub state: FollowState,
}

/// [`Following`] for robot `i` after a step.
///
/// The brain keeps no percept between steps, so `D` and `cos φ` are its view of the locked
/// carrier made again from the same readings: `sense::follow_view`, the function its
/// perception calls (the locator, per sensor model). Only the locator's figures are taken
/// from it; its follow state would need the brain's trigger history, so the bank here is a
/// fresh one and the state comes from the brain's report.
pub fn seen(w: &World, i: usize) -> Option<Following> {
    let r = w.robots().get(i)?;
    let o = r.output()?;
    if o.report.behaviour != Behaviour::Follow {
        return None;
    }
    let state = FollowState::from_index(usize::from(o.report.state));
    let lock = r.chaser().map(|b| b.locked()).unwrap_or(NO_ID);
    let view = r
        .raw()
        .ir
        .channels()
        .iter()
        .find(|c| c.carrier == lock)
        .and_then(|ch| follow_view(&mut TriggerBank::new(), ch, &w.config().sense));
    Some(Following {
        distance_cm: view.map_or(0, |v| v.distance),
        cos100: view.map_or(0, |v| v.cos100),
        state,
    })
}

/// The level as -1, 0, 1.
pub fn level(l: Level) -> f32 {
    f32::from(l.value())
}
