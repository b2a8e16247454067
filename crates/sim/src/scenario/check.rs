//! The checks that `serde` cannot make: ranges, consistency between fields, the brain
//! configuration, the robots and their Q-table sources. Each error names the field path and
//! the line it is written on.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use teachbots_brain::{
    AvoidReward, AvoidTable, Config, Drive, FollowReward, FollowRule, FollowTable, Levels,
    LocatorCal, Mode, SenseConfig, SensorModel, ToneCal,
};

use super::file::*;
use super::locate::locate;
use super::spec::{Kind, RobotSpec};
use super::{Scenario, ScenarioError};
use crate::tables;

pub(crate) struct Checker<'a> {
    pub(crate) text: &'a str,
    pub(crate) file: &'a str,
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

    pub(crate) fn scenario(
        &self,
        f: FileScenario,
        dir: Option<&Path>,
    ) -> Result<Scenario, ScenarioError> {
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
            text: Arc::from(self.text),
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
            avoid_reward: match b.avoid_reward {
                FileAvoidReward::Progress => AvoidReward::Progress,
                FileAvoidReward::Front => AvoidReward::Front,
            },
            avoid_gain: b.avoid_gain,
            follow_gain: b.follow_gain,
            capture_hold_ms: b.capture_hold_ms,
            lock_limit_ms: b.lock_limit_ms,
            give_way_ms: b.give_way_ms,
            escape_ms: b.escape_ms,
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
