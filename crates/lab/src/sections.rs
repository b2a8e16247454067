//! The lab's sections of a scenario file: `[teacher]` (the simulated person) and `[training]`
//! (the training target). The simulator passes them through unread; they are parsed here
//! from the scenario's text and checked, and a mistake is refused with its file, line and
//! field, as the simulator does for its own sections. Both are optional: an absent section
//! (or field) takes the defaults written in `follow-training.toml`.

use serde::Deserialize;
use teachbots_sim::scenario::{field_at, line_col, locate};
use teachbots_sim::{Scenario, ScenarioError};

use crate::teacher::HumanParams;
use crate::trainer::TrainingTarget;

/// The file as far as the lab reads it (every other section is the simulator's).
#[derive(Deserialize)]
struct LabFile {
    #[serde(default)]
    teacher: HumanParams,
    #[serde(default)]
    training: TrainingTarget,
}

/// `[teacher]` and `[training]` of a scenario, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabSections {
    /// The simulated person who teaches in this scenario.
    pub teacher: HumanParams,
    /// The training target's behaviour while a chaser is taught.
    pub training: TrainingTarget,
}

impl LabSections {
    /// Read and check the lab's sections of `s` (from [`Scenario::text`]; errors name
    /// [`Scenario::origin`]).
    pub fn of(s: &Scenario) -> Result<Self, ScenarioError> {
        let (text, file) = (&*s.text, s.origin.as_str());
        let f: LabFile = toml::from_str(text).map_err(|e| {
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
        let err = |field: &str, message: &str| ScenarioError::Invalid {
            file: file.to_owned(),
            line: locate(text, field),
            field: field.to_owned(),
            message: message.to_owned(),
        };
        let t = &f.teacher;
        let share = |field: &str, v: f64, hi: f64| {
            if v.is_finite() && (0.0..=hi).contains(&v) {
                Ok(())
            } else {
                Err(err(field, &format!("{v} is outside 0..={hi}")))
            }
        };
        share("teacher.error_rate", t.error_rate, 1.0)?;
        share("teacher.lapses_per_min", t.lapses_per_min, 60.0)?;
        if t.reaction_ms > 10_000 {
            return Err(err("teacher.reaction_ms", "must be at most 10000 ms"));
        }
        let g = &f.training;
        for (name, v) in [
            ("training.drive_pct", g.drive_pct),
            ("training.sprint_pct", g.sprint_pct),
            ("training.turn_pct", g.turn_pct),
        ] {
            if !(-100..=100).contains(&v) {
                return Err(err(name, "must be in -100..=100"));
            }
        }
        for (name, [lo, hi]) in [
            ("training.drive_ms", g.drive_ms),
            ("training.stop_ms", g.stop_ms),
            ("training.turn_ms", g.turn_ms),
        ] {
            if lo > hi || hi > 600_000 {
                return Err(err(name, "must be [min, max] ms with min <= max <= 600000"));
            }
        }
        match g.relocate_ms {
            [0, 0] => {}
            [lo, hi] if (200..=hi).contains(&lo) && hi <= 600_000 => {}
            _ => {
                return Err(err(
                    "training.relocate_ms",
                    "must be [0, 0] (never) or [min, max] ms with 200 <= min <= max <= 600000",
                ));
            }
        }
        let [near, far] = g.relocate_cm;
        if near > far || far > 1000 {
            return Err(err(
                "training.relocate_cm",
                "must be [min, max] cm with min <= max <= 1000",
            ));
        }
        if g.relocate_bands.iter().all(|&b| b == 0) {
            return Err(err(
                "training.relocate_bands",
                "at least one weight must be positive",
            ));
        }
        if g.relocate_deg > 90 {
            return Err(err(
                "training.relocate_deg",
                "must be at most 90 (the receivers hear the front half-plane)",
            ));
        }
        Ok(Self {
            teacher: f.teacher,
            training: f.training,
        })
    }
}
