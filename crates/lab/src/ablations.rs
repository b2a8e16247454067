//! E5: each fix of the paper switched off, one at a time (Schmitt triggers, the state-weight
//! reward, the special training environment, the excess-training rule, the teacher).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use teachbots_brain::{Behaviour, FollowReward, FollowRule, FollowState, MotorCommand};
use teachbots_sim::{Kind, Observe, Scenario, SimError, StepHooks, Until, World};

use crate::follow::{Arm, TeachResult, TeacherKind, teach};
use crate::settings::{Part, Settings, with_seed};
use crate::stats::{Summary, summarize};
use crate::teacher::HumanParams;

/// The paper's shaking case, controlled: the chaser drives at a standing target at full speed
/// until its lights say "too close", and the teacher holds stop at once (the right action).
/// Over `stops` repetitions (each from a slightly different start), counts follow-state flips
/// and punishments of the stop action in the two seconds after the stop, while the chaser
/// learns (Algorithm 2, the scenario's reward). Returns (flips per stop, punishments per stop).
pub fn stop_test(base: &Scenario, seed: u64, stops: u32) -> Result<(f64, f64), SimError> {
    use teachbots_brain::{FollowAction, Mode};
    let mut s = with_seed(base, seed);
    s.world.boxes.clear();
    s.world.cylinder.clear();
    s.world.wall.clear();
    s.world.width = s.world.width.max(160.0);
    s.world.height = s.world.height.max(100.0);
    s.placement.random = false;
    let y = s.world.height / 2.0;
    let chaser = s
        .robots
        .iter()
        .position(|r| r.kind == Kind::Chaser)
        .ok_or(SimError::NoChaser)?;
    let target = s
        .robots
        .iter()
        .position(|r| r.kind == Kind::Target)
        .ok_or(SimError::NoTarget)?;
    s.robots[target].pose = Some([110.0, y, 0.0]);
    s.robots[chaser].pose = Some([30.0, y, 0.0]);
    let mut w = World::new(&s)?;
    let (mut flips, mut punished) = (0_u32, 0_u32);
    for k in 0..stops {
        w.reset_trial(k)?;
        w.override_wheels(target, Some(MotorCommand::default()))?;
        w.place(
            chaser,
            teachbots_sim::Pose {
                x: 30.0 + f64::from(k % 7) * 0.61,
                y,
                heading: 0.0,
            },
        )?;
        w.set_mode(chaser, Mode::LEARN_FOLLOW)?;
        w.set_advice(chaser, Some(FollowAction::Forward))?;
        // Forward until the chaser is too close (at most 2,002 steps), then stop for 2 s.
        w.run(Until::Steps(2002), TooClose(chaser))?;
        w.set_advice(chaser, Some(FollowAction::Stop))?;
        let mut last = w.robots()[chaser].output().map(|o| o.report.state);
        w.run(
            Until::Seconds(2.0),
            Observe(|w: &World| {
                let Some(o) = w.robots()[chaser].output().copied() else {
                    return;
                };
                if Some(o.report.state) != last {
                    flips += 1;
                }
                last = Some(o.report.state);
                if o.report.reward.is_some_and(|r| r < 0) {
                    punished += 1;
                }
            }),
        )?;
    }
    let n = f64::from(stops.max(1));
    Ok((f64::from(flips) / n, f64::from(punished) / n))
}

/// Finished when the chaser reports its follow state too close.
struct TooClose(usize);

impl StepHooks for TooClose {
    fn finished(&self, w: &World) -> bool {
        w.robots()[self.0].output().is_some_and(|o| {
            o.report.behaviour == Behaviour::Follow
                && FollowState::from_index(o.report.state.into()).is_too_close()
        })
    }
}

/// One E5 comparison: a measure under the paper's fix and with the fix switched off.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ablation {
    /// The fix.
    pub fix: String,
    /// What is measured.
    pub measure: String,
    /// With the fix: per-seed values.
    pub with_fix: Vec<f64>,
    /// Without it.
    pub without: Vec<f64>,
    /// Summaries (mean, 95 % CI).
    pub with_summary: Option<Summary>,
    /// Summary without.
    pub without_summary: Option<Summary>,
}

fn ablation(fix: &str, measure: &str, with_fix: Vec<f64>, without: Vec<f64>) -> Ablation {
    Ablation {
        fix: fix.into(),
        measure: measure.into(),
        with_summary: summarize(&with_fix),
        without_summary: summarize(&without),
        with_fix,
        without,
    }
}

/// The wrong-button rate of the novice who teaches E5's excess-rule arms.
pub const CARELESS_ERROR_RATE: f64 = 0.4;

/// Run every E5 comparison over `seeds` seeds.
pub fn ablations(
    follow_training: &Scenario,
    open: &Scenario,
    set: &Settings,
) -> Result<Vec<Ablation>, SimError> {
    let seeds: Vec<u64> = (0..set.e5_seeds)
        .map(|k| Part::E5(k).seed(set.seed))
        .collect();
    let run_as = |human: HumanParams,
                  sc: &Scenario,
                  config: Option<teachbots_brain::Config>,
                  teacher: TeacherKind,
                  secs: f64,
                  stop: bool,
                  as_training_target: bool|
     -> Result<Vec<TeachResult>, SimError> {
        seeds
            .par_iter()
            .map(|&sd| {
                let arm = Arm {
                    scenario: sc,
                    teacher,
                    teach_s: secs,
                    stop_at_criterion: stop,
                    training: as_training_target.then_some(set.training),
                    config,
                };
                teach(&arm, human, sd, None).map(|r| r.0)
            })
            .collect()
    };
    let run =
        |sc: &Scenario, teacher: TeacherKind, secs: f64, stop: bool, as_training_target: bool| {
            run_as(set.human, sc, None, teacher, secs, stop, as_training_target)
        };
    // An E5 switch: the same scenario (world, training target), another brain configuration.
    let run_cfg = |cfg: teachbots_brain::Config, teacher: TeacherKind, secs: f64| {
        run_as(
            set.human,
            follow_training,
            Some(cfg),
            teacher,
            secs,
            false,
            true,
        )
    };
    let short = set.e3_teach_s;
    let col =
        |v: &[TeachResult], f: &dyn Fn(&TeachResult) -> f64| v.iter().map(f).collect::<Vec<f64>>();
    let mut out = Vec::new();

    // Schmitt trigger vs single threshold.
    let mut single = follow_training.clone();
    let sense = &mut single.brain.sense;
    sense.angle = sense.angle.without_hysteresis();
    sense.too_close = sense.too_close.without_hysteresis();
    sense.too_far = sense.too_far.without_hysteresis();
    sense.proximity = sense.proximity.without_hysteresis();
    let a = run(follow_training, TeacherKind::Scripted, short, false, true)?;
    let b = run_cfg(single.brain, TeacherKind::Scripted, short)?;
    let stops = |sc: &Scenario| -> Result<Vec<(f64, f64)>, SimError> {
        seeds.par_iter().map(|&sd| stop_test(sc, sd, 20)).collect()
    };
    let (sa, sb) = (stops(follow_training)?, stops(&single)?);
    out.push(ablation(
        "schmitt-trigger",
        "follow-state flips in the 2 s after a sudden stop (per stop)",
        sa.iter().map(|x| x.0).collect(),
        sb.iter().map(|x| x.0).collect(),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "punishments of the (right) stop action after a sudden stop (per stop)",
        sa.iter().map(|x| x.1).collect(),
        sb.iter().map(|x| x.1).collect(),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "follow-state changes per minute of following while taught",
        col(&a, &|r| r.state_flips_per_min),
        col(&b, &|r| r.state_flips_per_min),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "punishments of the expert's action per minute of following while taught",
        col(&a, &|r| r.false_punishments_per_min),
        col(&b, &|r| r.false_punishments_per_min),
    ));
    out.push(ablation(
        "schmitt-trigger",
        "states whose greedy action is the expert's (of 9)",
        col(&a, &|r| r.like_expert as f64),
        col(&b, &|r| r.like_expert as f64),
    ));

    // State-weight vs plain reward.
    let mut plain = follow_training.brain;
    plain.follow_reward = FollowReward::Plain;
    let b = run_cfg(plain, TeacherKind::Scripted, short)?;
    out.push(ablation(
        "state-weight-reward",
        "double-error states with the expert's greedy action (of 4)",
        col(&a, &|r| r.double_error_like_expert as f64),
        col(&b, &|r| r.double_error_like_expert as f64),
    ));

    // Special training environment vs the ordinary one.
    let mut ordinary = follow_training.clone();
    ordinary.world = open.world.clone();
    let b = run(&ordinary, TeacherKind::Scripted, short, false, false)?;
    out.push(ablation(
        "training-environment",
        "follow states met (of 9)",
        col(&a, &|r| r.states_met as f64),
        col(&b, &|r| r.states_met as f64),
    ));
    out.push(ablation(
        "training-environment",
        "seconds to meet all 9 (teaching time if never)",
        col(&a, &|r| r.all_met_s.unwrap_or(short)),
        col(&b, &|r| r.all_met_s.unwrap_or(short)),
    ));

    // Excess-training rule vs plain cap, after long teaching.
    let long = set.e5_long_s;
    let mut cap = follow_training.brain;
    cap.follow_rule = FollowRule::PlainCap;
    // A novice's teaching (a wrong button 40 % of the time): a script teaches only the
    // expert action, so no other action of a state could ever reach the cap and tie with it,
    // and the careful simulated human's slips (10 %) are mostly corrected before they make a
    // transition, so they teach nothing (measured: 0.0 vs 0.3 tied states at 25 %).
    let careless = HumanParams {
        error_rate: CARELESS_ERROR_RATE,
        ..set.human
    };
    let a_long = run_as(
        careless,
        follow_training,
        None,
        TeacherKind::SimulatedHuman,
        long,
        false,
        true,
    )?;
    let b_long = run_as(
        careless,
        follow_training,
        Some(cap),
        TeacherKind::SimulatedHuman,
        long,
        false,
        true,
    )?;
    out.push(ablation(
        "excess-training-rule",
        "tied states after long teaching (of 9)",
        col(&a_long, &|r| r.tied_states as f64),
        col(&b_long, &|r| r.tied_states as f64),
    ));

    // Teacher vs none: time to the criterion.
    let t_s = run(follow_training, TeacherKind::Scripted, long, true, true)?;
    let t_h = run(
        follow_training,
        TeacherKind::SimulatedHuman,
        long,
        true,
        true,
    )?;
    let t_n = run(follow_training, TeacherKind::None, long, true, true)?;
    let crit = |v: &[TeachResult]| col(v, &|r| r.criterion_s.unwrap_or(long));
    let m = format!("seconds to the criterion ({long:.0} s when not reached)");
    out.push(ablation("teacher-scripted", &m, crit(&t_s), crit(&t_n)));
    out.push(ablation(
        "teacher-simulated-human",
        &m,
        crit(&t_h),
        crit(&t_n),
    ));
    Ok(out)
}
