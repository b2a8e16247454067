//! `teachbots.CompactQ`: the brain's compact Q-learning as an agent for any environment with
//! the brain's table sizes — the very `QTable` code the firmware runs (u8 values at most 240,
//! no α, no γ: the step bonus `f(max Q(s′))` in their place), with its roulette-wheel
//! selection and xorshift32 generator. A baseline beside float learners.

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use teachbots_brain::{AvoidTable, FollowTable, XorShift32};

use crate::arrays;
use crate::errors;
use crate::world::table;

/// The two table shapes of the brain.
#[derive(Clone, Copy)]
enum Table {
    Follow(FollowTable),
    Avoid(AvoidTable),
}

/// Which update rule `learn` applies.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Rule {
    /// Algorithm 1: `Q ← clamp(Q + m·r + f)`.
    Compact,
    /// Algorithm 2 with the excess-training rule (a teacher's update).
    Teacher,
    /// Algorithm 2 with the plain cap.
    PlainCap,
}

/// The brain's compact Q-learning.
///
/// `CompactQ(states=9, actions=4, seed=1, gain=1, rule="compact", init_max=9)`: the follow
/// table (9 × 4) or the avoidance table (16 × 3); `gain` is `m` of the compact update (the
/// brain learns following alone with 1, avoidance with 3); `rule` `"compact"` (Algorithm 1),
/// `"teacher"` (Algorithm 2, excess rule) or `"plain-cap"`; values start uniform in
/// `0..=init_max`, as the brain's do.
#[pyclass(module = "teachbots._core")]
pub struct CompactQ {
    table: Table,
    rng: XorShift32,
    gain: u8,
    rule: Rule,
}

fn index(v: i64, n: usize, what: &str) -> PyResult<usize> {
    usize::try_from(v)
        .ok()
        .filter(|&i| i < n)
        .ok_or_else(|| errors::value(format!("{what} {v} is outside 0..{n}")))
}

#[pymethods]
impl CompactQ {
    #[new]
    #[pyo3(signature = (states = 9, actions = 4, seed = 1, gain = 1, rule = "compact", init_max = 9))]
    fn new(
        states: usize,
        actions: usize,
        seed: u32,
        gain: u8,
        rule: &str,
        init_max: u8,
    ) -> PyResult<Self> {
        let mut rng = XorShift32::new(seed);
        if init_max > teachbots_brain::Q_MAX {
            return Err(errors::value(format!(
                "init_max {init_max} is above the largest Q-value {}",
                teachbots_brain::Q_MAX
            )));
        }
        let table = match (states, actions) {
            (9, 4) => Table::Follow(FollowTable::randomized(&mut rng, init_max)),
            (16, 3) => Table::Avoid(AvoidTable::randomized(&mut rng, init_max)),
            _ => {
                return Err(errors::value(format!(
                    "the brain's tables are 9 x 4 (follow) and 16 x 3 (avoid), not {states} x {actions}"
                )));
            }
        };
        let rule = match rule {
            "compact" => Rule::Compact,
            "teacher" => Rule::Teacher,
            "plain-cap" => Rule::PlainCap,
            other => {
                return Err(errors::value(format!(
                    "rule {other:?} is not one of \"compact\", \"teacher\", \"plain-cap\""
                )));
            }
        };
        Ok(Self {
            table,
            rng,
            gain,
            rule,
        })
    }

    /// `(states, actions)`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        match self.table {
            Table::Follow(_) => (9, 4),
            Table::Avoid(_) => (16, 3),
        }
    }

    /// An action for `state`: roulette-wheel (`P(a) ∝ Q(s,a) + 1`) when exploring, else
    /// greedy (ties to the lowest index), as the brain picks.
    #[pyo3(signature = (state, explore = true))]
    fn act(&mut self, state: i64, explore: bool) -> PyResult<usize> {
        let (n, _) = self.shape();
        let s = index(state, n, "state")?;
        Ok(match (&self.table, explore) {
            (Table::Follow(t), true) => t.roulette(s, &mut self.rng),
            (Table::Follow(t), false) => t.greedy(s),
            (Table::Avoid(t), true) => t.roulette(s, &mut self.rng),
            (Table::Avoid(t), false) => t.greedy(s),
        })
    }

    /// Learn from `(state, action, reward, next_state)` by the rule; returns the new
    /// `Q(state, action)`. The reward is an integer (-128..=127), as the brain's.
    fn learn(&mut self, state: i64, action: i64, reward: i64, next_state: i64) -> PyResult<u8> {
        let (n, k) = self.shape();
        let (s, a, s2) = (
            index(state, n, "state")?,
            index(action, k, "action")?,
            index(next_state, n, "next_state")?,
        );
        let r = i8::try_from(reward)
            .map_err(|_| errors::value(format!("reward {reward} is outside -128..=127")))?;
        let (m, rule) = (self.gain, self.rule);
        let out = match &mut self.table {
            Table::Follow(t) => match rule {
                Rule::Compact => t.update_compact(s, a, r, m, s2),
                Rule::Teacher => t.update_teacher(s, a, r, s2),
                Rule::PlainCap => t.update_plain_cap(s, a, r, s2),
            },
            Table::Avoid(t) => match rule {
                Rule::Compact => t.update_compact(s, a, r, m, s2),
                Rule::Teacher => t.update_teacher(s, a, r, s2),
                Rule::PlainCap => t.update_plain_cap(s, a, r, s2),
            },
        };
        out.map_err(|e| errors::value(e.to_string()))
    }

    /// The table, `(states, actions)` uint8 (a copy).
    #[getter]
    fn get_table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let (n, k) = self.shape();
        let v = match &self.table {
            Table::Follow(t) => t.rows().as_flattened().to_vec(),
            Table::Avoid(t) => t.rows().as_flattened().to_vec(),
        };
        arrays::array(py, &[n, k], v)
    }

    /// Replace the table (an integer array, values 0..=240).
    #[setter]
    fn set_table(&mut self, a: Bound<'_, PyAny>) -> PyResult<()> {
        self.table = match self.table {
            Table::Follow(_) => Table::Follow(table(&a, "follow")?),
            Table::Avoid(_) => Table::Avoid(table(&a, "avoid")?),
        };
        Ok(())
    }
}
