//! Teaching a chaser to follow: a [`Teacher`] holds the remote while the chaser learns
//! (Algorithm 2), in `follow-training` or any scenario with a chaser and a target, and the
//! follow criterion (the greedy policy is the expert's in all 9 states).

use teachbots_brain::{FollowAction, FollowState, FollowTable, Lights, Mode, QTable, XorShift32};
use teachbots_sim::{Kind, SimError, World};

use crate::teacher::Teacher;
use crate::trainer::Trainer;

/// Whether the greedy follow policy is the expert's in all 9 states (the follow criterion).
pub fn meets_criterion(t: &FollowTable) -> bool {
    (0..9).all(|s| t.greedy(s) == FollowState::from_index(s).expert_action().index())
}

/// In how many of the 9 states the greedy follow policy is the expert's.
pub fn states_like_expert(t: &FollowTable) -> usize {
    (0..9)
        .filter(|&s| t.greedy(s) == FollowState::from_index(s).expert_action().index())
        .count()
}

/// Small random initial values 0..=9, as the compact method starts (seeded).
pub fn initial_follow(seed: u32) -> FollowTable {
    QTable::randomized(&mut XorShift32::new(seed ^ 0xF011_0000), 9)
}

/// The outcome of a teaching session.
#[derive(Clone, Debug)]
pub struct TeachRun {
    /// The follow table at the end.
    pub table: FollowTable,
    /// Simulated seconds until the greedy policy first equalled the expert's in all 9 states.
    pub criterion_s: Option<f64>,
    /// Which follow states the chaser met.
    pub met: [bool; 9],
    /// Simulated seconds until all 9 states had been met.
    pub all_met_s: Option<f64>,
    /// (seconds, states whose greedy action is the expert's), once a second.
    pub curve: Vec<(f64, usize)>,
    /// Rewards given, and how many of them were punishments of the expert action (false
    /// punishments: the right action blamed, e.g. for the rocking after a stop).
    pub rewards: u64,
    /// Punishments (reward < 0) of the expert action.
    pub false_punishments: u64,
    /// Steps with the target in view.
    pub follow_steps: u64,
    /// Follow-state changes while the target was in view.
    pub state_flips: u64,
    /// Stop commands (the action switching to stop while following).
    pub stops: u64,
    /// Follow-state changes in the second after each stop command.
    pub flips_after_stop: u64,
}

/// Teach the chaser at index `chaser` to follow for `seconds`, starting from `table`, with
/// `teacher` holding the remote. Stops early once the criterion is met if `stop_at_criterion`.
pub fn teach_follow(
    world: &mut World,
    chaser: usize,
    table: FollowTable,
    teacher: &mut dyn Teacher,
    seconds: f64,
    stop_at_criterion: bool,
    mut trainer: Option<(usize, Trainer)>,
) -> Result<TeachRun, SimError> {
    let avoid = *world.robots()[chaser].avoid_table();
    world.set_tables(chaser, avoid, Some(table))?;
    world.set_mode(
        chaser,
        Mode {
            learn_avoid: false,
            learn_follow: true,
        },
    )?;
    let step_ms = u64::from(world.step_ms());
    let steps = (seconds * 1000.0 / step_ms as f64).round() as u64;
    let per_second = (1000 / step_ms).max(1);
    let mut run = TeachRun {
        table,
        criterion_s: None,
        met: [false; 9],
        all_met_s: None,
        curve: vec![(0.0, states_like_expert(&table))],
        rewards: 0,
        false_punishments: 0,
        follow_steps: 0,
        state_flips: 0,
        stops: 0,
        flips_after_stop: 0,
    };
    let stop = FollowAction::Stop.index() as u8;
    let window = (1000 / step_ms).max(1);
    let mut since_stop: Option<u64> = None;
    let mut last_state: Option<u8> = None;
    let mut prev_followed: Option<(u8, u8)> = None;
    for n in 1..=steps {
        let lights = world.robots()[chaser]
            .output()
            .map(|o| o.lights)
            .unwrap_or(Lights(0));
        let advice = teacher.advise(world.time_ms() as u32, lights);
        world.set_advice(chaser, advice)?;
        if let Some((i, d)) = trainer.as_mut() {
            d.before_step(world, *i, chaser)?;
        }
        world.step();
        let r = &world.robots()[chaser];
        if let Some(o) = r.output() {
            if let Some(rw) = o.report.reward {
                run.rewards += 1;
                if let Some((s, a)) = prev_followed {
                    let expert = FollowState::from_index(s.into()).expert_action().index() as u8;
                    if rw < 0 && a == expert {
                        run.false_punishments += 1;
                    }
                }
            }
            if o.report.behaviour == teachbots_brain::Behaviour::Follow {
                run.follow_steps += 1;
                run.met[usize::from(o.report.state).min(8)] = true;
                let flipped = last_state.is_some_and(|s| s != o.report.state);
                if flipped {
                    run.state_flips += 1;
                }
                if o.report.action == stop && prev_followed.is_some_and(|(_, a)| a != stop) {
                    run.stops += 1;
                    since_stop = Some(0);
                } else if let Some(k) = since_stop {
                    if flipped {
                        run.flips_after_stop += 1;
                    }
                    since_stop = (k + 1 < window).then_some(k + 1);
                }
                last_state = Some(o.report.state);
                prev_followed = Some((o.report.state, o.report.action));
            } else {
                last_state = None;
                prev_followed = None;
            }
        }
        let t = world.time_ms() as f64 / 1000.0;
        if run.all_met_s.is_none() && run.met.iter().all(|&m| m) {
            run.all_met_s = Some(t);
        }
        if n % per_second == 0 {
            let table = *chaser_table(world, chaser);
            let k = states_like_expert(&table);
            run.curve.push((t, k));
            if k == 9 && run.criterion_s.is_none() {
                run.criterion_s = Some(t);
                if stop_at_criterion {
                    break;
                }
            }
        }
    }
    world.set_advice(chaser, None)?;
    world.set_mode(chaser, Mode::TEST)?;
    run.table = *chaser_table(world, chaser);
    Ok(run)
}

fn chaser_table(world: &World, i: usize) -> &FollowTable {
    world.robots()[i]
        .chaser()
        .map(|c| c.follow_table())
        .expect("index is a chaser")
}

/// The index of the first robot of `kind`.
pub fn first_of(world: &World, kind: Kind) -> Option<usize> {
    world.robots().iter().position(|r| r.kind() == kind)
}
