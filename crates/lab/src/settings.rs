//! The knobs of a run ([`Settings`]), the tone-detector variant of `follow-training`, and the
//! seeds of the parts of a run ([`Part`], by the one seed scheme of
//! [`teachbots_sim::rng::seed_for`]).

use serde::{Deserialize, Serialize};
use teachbots_sim::Scenario;
use teachbots_sim::rng::{Stream, seed_for};

use crate::sections::LabSections;
use crate::teacher::HumanParams;
use crate::trainer::TrainingTarget;

/// The most E4 trials a run takes (`--trials`, and `settings.trials` of a shard file): a
/// million trials is hours of work on one machine, a larger count is a typing slip or an
/// edited file.
pub const MAX_TRIALS: u32 = 1_000_000;

/// The knobs of a run. `quick` shortens every phase (for CI and a first look).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Settings {
    /// The run's seed.
    pub seed: u64,
    /// E4 trials.
    pub trials: u32,
    /// E4 time limit per trial, s.
    pub limit_s: f64,
    /// E1 learning time, s.
    pub e1_learn_s: f64,
    /// E2 learning time, s.
    pub e2_learn_s: f64,
    /// E3 teaching time, s.
    pub e3_teach_s: f64,
    /// E3b (the real robot's tone-detector locator, paper Fig. 15) teaching time, s.
    #[serde(default = "default_e3_tones_teach_s")]
    pub e3_tones_teach_s: f64,
    /// E5 seeds per arm.
    pub e5_seeds: u32,
    /// E5 long-teaching time (excess rule vs plain cap, teacher vs none), s.
    pub e5_long_s: f64,
    /// The simulated human (`reproduce` takes it from follow-training's `[teacher]`).
    pub human: HumanParams,
    /// How the training target moves in follow-training (`reproduce` takes it from
    /// follow-training's `[training]`).
    /// Serialised as `training` (the name of the `[training]` section it comes from);
    /// summaries and shards written before read under the old key, `drive`.
    #[serde(alias = "drive")]
    pub training: TrainingTarget,
}

impl Settings {
    /// The full run: the paper's durations.
    pub fn full(seed: u64) -> Self {
        Self {
            seed,
            trials: 1000,
            limit_s: 300.0,
            e1_learn_s: 600.0,
            e2_learn_s: 960.0,
            e3_teach_s: 600.0,
            e3_tones_teach_s: 900.0,
            e5_seeds: 10,
            e5_long_s: 3600.0,
            human: HumanParams::default(),
            training: TrainingTarget::default(),
        }
    }

    /// These settings with the simulated person and the training target of a scenario's
    /// `[teacher]` and `[training]` (follow-training's, for `reproduce`).
    pub fn taught_in(self, s: &Scenario) -> Result<Self, teachbots_sim::ScenarioError> {
        let lab = LabSections::of(s)?;
        Ok(Self {
            human: lab.teacher,
            training: lab.training,
            ..self
        })
    }

    /// A quick run: shorter phases, 100 trials, 4 seeds per E5 arm.
    pub fn quick(seed: u64) -> Self {
        Self {
            trials: 100,
            e1_learn_s: 300.0,
            e2_learn_s: 300.0,
            e3_teach_s: 300.0,
            e3_tones_teach_s: 300.0,
            e5_seeds: 4,
            e5_long_s: 900.0,
            ..Self::full(seed)
        }
    }
}

fn default_e3_tones_teach_s() -> f64 {
    900.0
}

/// `follow-training` with the real robot's locator: three tone detectors and an averaged
/// magnitude (`model = "tones"`, the calibration in the file's `[brain.sense.tones]`).
pub fn follow_training_tones() -> Result<Scenario, teachbots_sim::ScenarioError> {
    let file = "follow-training-tones.toml";
    let s = Scenario::from_toml(&follow_training_tones_text(), file, None)?;
    match s.brain.sense.model {
        teachbots_brain::SensorModel::Tones(_) => Ok(s),
        teachbots_brain::SensorModel::Pair(_) => Err(teachbots_sim::ScenarioError::Invalid {
            file: file.into(),
            line: 0,
            field: "brain.sense.model".into(),
            message: "the built-in follow-training no longer has the line `model = \"pair\" ` to switch to the tone model".into(),
        }),
    }
}

/// The text of [`follow_training_tones`]: the built-in with the sensor model switched.
pub fn follow_training_tones_text() -> String {
    let base = Scenario::builtin_text("follow-training").unwrap_or_default();
    base.replacen("model = \"pair\" ", "model = \"tones\"", 1)
        .replacen(
            "name = \"follow-training\"",
            "name = \"follow-training-tones\"",
            1,
        )
}

/// A part of a `reproduce` run: each is a session (or a set of trials) of its own, with its own
/// root seed `seed_for(run seed, Stream::Session, part.index())`. That root is the scenario
/// seed of its world (placement, noise, brains) and the root of its initial tables, teacher
/// and training target (see [`teachbots_sim::rng`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// E1: avoidance, one robot.
    E1,
    /// E2: avoidance, four robots.
    E2,
    /// E3: following, taught by the teacher of this index in [`crate::follow::TeacherKind::ALL`].
    E3(u32),
    /// E3b: the tone-detector robot.
    E3Tones,
    /// E4: multi-target trials (the trials are streams of this one root: trial number).
    E4,
    /// E5: its seed number `k` (the same seeds for every arm, with and without each fix).
    E5(u32),
}

impl Part {
    /// The stream index of this part: 1, 2, 30 + teacher, 35, 4, and 5·2³² + k.
    pub fn index(self) -> u64 {
        match self {
            Self::E1 => 1,
            Self::E2 => 2,
            Self::E3(k) => 30 + u64::from(k),
            Self::E3Tones => 35,
            Self::E4 => 4,
            Self::E5(k) => 5 << 32 | u64::from(k),
        }
    }

    /// The root seed of this part of a run with seed `run_seed`.
    pub fn seed(self, run_seed: u64) -> u64 {
        seed_for(run_seed, Stream::Session, self.index())
    }
}

/// `s` with root seed `seed`.
pub(crate) fn with_seed(s: &Scenario, seed: u64) -> Scenario {
    let mut s = s.clone();
    s.seed = seed;
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Settings are written with the training target under `training`, and files written
    /// before, under `drive`, still read.
    #[test]
    fn the_training_target_is_written_as_training_and_read_under_its_old_name() {
        let set = Settings::full(1);
        let v = serde_json::to_value(&set).unwrap();
        assert!(
            v.get("training").is_some() && v.get("drive").is_none(),
            "{v}"
        );
        let mut old = v.as_object().unwrap().clone();
        let t = old.remove("training").unwrap();
        old.insert("drive".into(), t);
        let back: Settings = serde_json::from_value(serde_json::Value::Object(old)).unwrap();
        assert_eq!(back.training, set.training);
    }
}
