//! The yardstick of E1 and E2, as E4 has one: the hand-written avoidance table
//! (`builtin:hand`: turn away from the blocked front side, else forward) in the same arena,
//! with the same seed, the same start poses and the same noise streams, beside the learned
//! tables; and what the reward of avoidance learning is made of.
//!
//! * **Contacts.** Both tables drive the report's test (trial 1 of the run's seed: E1's and
//!   E2's own figure for the learned tables) and [`TRIALS`] trials in all (the same fixed
//!   poses, other noise streams), so the comparison is not one minute's luck.
//! * **Punishments by cause.** An observer rides along on E1's and E2's one learning run, a
//!   hook after every step ([`Observer`], [`measured`]). Each `−2`
//!   is sorted by what caused it: a turn while the front stayed clear, or a front sensor on,
//!   and then whether the thing its rays see nearest (weighted by the sensor's response
//!   `max·(c/(x+c))²`) is a wall or obstacle or another robot. A robot that drove forward into
//!   clear space and is then punished because a neighbour came into its front did nothing
//!   wrong: those are counted apart ([`Punishments::front_robot_after_forward`]).
//! * **The reward a table earns.** The tests also add up the reward the avoidance design would
//!   give each segment (`teachbots_brain::state::avoid_reward`, segments cut as the brain cuts
//!   them: a new state, or `hold_steps` steps), so the learned and the hand-written tables'
//!   reward per minute can be compared although nothing learns in a test. The replay of the
//!   segments is checked against the brain's own rewards while it learns
//!   ([`AvoidYardstick::replica_mismatches`]).

use serde::{Deserialize, Serialize};
use teachbots_brain::{AvoidAction, AvoidState, AvoidTable, Behaviour, Mode};
use teachbots_sim::{Scenario, SimError, StepHooks, Until, World, tables};

use crate::avoidance::{self, AvoidResult, Segments, TestReward};

mod report;
pub use report::{figures, markdown};

/// Test trials per table: trial 1 (the report's test) and the next ones.
pub const TRIALS: u32 = 10;

/// Rewards given to one robot while it learned, the punishments (`−2`) by cause.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Punishments {
    /// Transitions rewarded.
    pub rewards: u32,
    /// Of them, `+1`.
    pub positive: u32,
    /// `−2` with the front clear at the end: turning while it stayed clear, or (the
    /// progress reward) an obstacle that came beside the robot.
    pub turn_in_open: u32,
    /// `0`: a turn with the front blocked that neither cleared it nor made it worse (the
    /// progress reward).
    #[serde(default)]
    pub neutral: u32,
    /// `−2` with a front sensor on, a wall or an obstacle nearest.
    pub front_static: u32,
    /// `−2` with a front sensor on, another robot nearest.
    pub front_robot: u32,
    /// Of `front_robot`, those after driving forward from a clear state: the neighbour came
    /// into the front; the robot did the right thing.
    pub front_robot_after_forward: u32,
    /// `−2` with a front sensor on and nothing within its range (sensor noise).
    pub front_unseen: u32,
    /// Of the `−2` with a front sensor on, those that ended a turn (the turn had not yet
    /// cleared the front); the others ended a forward segment.
    pub front_after_turn: u32,
    /// The sum of all rewards given (checks against the reward record).
    pub total: i64,
    /// Transitions whose action was not one the table valued highest when it was chosen
    /// (the roulette wheel exploring).
    pub explored: u32,
    /// Punishments (`−2`, any cause) of such explored actions.
    pub explored_punished: u32,
    /// Punishments of actions chosen in a state whose highest value two or more actions share
    /// (the roulette wheel picks among them at random; a greedy test takes the first).
    pub tied_punished: u32,
    /// Of the `−2` with a front sensor on after driving forward, those that drove forward
    /// from a state whose front was already blocked.
    pub front_after_forward_blocked: u32,
}

/// The yardstick of one avoidance experiment (E1 or E2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AvoidYardstick {
    /// Robots.
    pub robots: usize,
    /// Seconds of each test.
    pub test_s: f64,
    /// Test trials per table.
    pub trials: u32,
    /// Contacts per minute in the report's test (trial 1), per robot: the learned tables (the
    /// experiment's own figure) and the hand-written one.
    pub learned_test_per_min: Vec<f64>,
    /// The hand-written table, the same test.
    pub hand_test_per_min: Vec<f64>,
    /// Contacts per minute over all trials, per robot: learned.
    pub learned_per_min: Vec<f64>,
    /// The hand-written table over all trials.
    pub hand_per_min: Vec<f64>,
    /// The reward the avoidance design gives the learned tables' segments in the tests, per
    /// minute and robot (mean over all trials; nothing learns in a test).
    pub learned_reward_per_min: Vec<f64>,
    /// The same for the hand-written table.
    pub hand_reward_per_min: Vec<f64>,
    /// Punishments while learning, per robot.
    pub punishments: Vec<Punishments>,
    /// Per minute of learning, all robots: punishments for `[turning in the open, a wall or
    /// obstacle in front, a robot in front]`.
    pub punishments_per_min: Vec<[u32; 3]>,
    /// Reward per minute of learning, per robot.
    pub reward_per_min: Vec<Vec<i64>>,
    /// Robot-steps of the learning run where the replayed segments' reward differed from the brain's
    /// (must be 0).
    pub replica_mismatches: u32,
    /// Per robot, of the 12 states with a front sensor on, those whose learned row ends with
    /// its highest value shared by two or more actions.
    pub front_rows_tied: Vec<u32>,
}

/// E1's and E2's yardsticks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Yardsticks {
    /// E1: one robot alone.
    pub e1: AvoidYardstick,
    /// E2: four robots.
    pub e2: AvoidYardstick,
}

/// What a front sensor's rays see nearest.
enum Cause {
    Static,
    Robot,
    Unseen,
}

/// The observer of a learning run: sorts each reward as it is given.
struct RewardSorter {
    per_robot: Vec<Punishments>,
    per_min: Vec<[u32; 3]>,
    reward_per_min: Vec<Vec<i64>>,
    /// Each robot's (state, action) in the last step: the segment a reward ends.
    last: Vec<Option<(u8, u8)>>,
    segments: Segments,
    mismatches: u32,
    /// Whether each robot's segment in progress was an explored action, and a tied one.
    explored: Vec<(bool, bool)>,
}

impl RewardSorter {
    fn new(s: &Scenario, robots: usize) -> Self {
        Self {
            per_robot: vec![Punishments::default(); robots],
            per_min: Vec::new(),
            reward_per_min: vec![Vec::new(); robots],
            last: vec![None; robots],
            segments: Segments::new(&s.brain, robots),
            mismatches: 0,
            explored: vec![(false, false); robots],
        }
    }

    /// What the front sensors that are on in `to` see nearest, by their summed response (the
    /// simulator's own rays: [`World::sightings`]).
    fn cause(&self, w: &World, k: usize, to: AvoidState) -> Cause {
        let Ok(seen) = w.sightings(k) else {
            return Cause::Unseen;
        };
        let (mut from_static, mut from_robot) = (0.0, 0.0);
        for (s, bit) in [AvoidState::FRONT_LEFT, AvoidState::FRONT_RIGHT]
            .into_iter()
            .enumerate()
        {
            if to.index() & usize::from(bit) != 0 {
                from_static += seen[s].statics;
                from_robot += seen[s].robots;
            }
        }
        if from_robot == 0.0 && from_static == 0.0 {
            Cause::Unseen
        } else if from_robot > from_static {
            Cause::Robot
        } else {
            Cause::Static
        }
    }

    fn observe(&mut self, w: &World) {
        let minute = (w.time_ms().saturating_sub(1) / 60_000) as usize;
        if self.per_min.len() <= minute {
            self.per_min.resize(minute + 1, [0; 3]);
        }
        for k in 0..self.per_robot.len() {
            let Some(out) = w.robots()[k].output() else {
                continue;
            };
            let rep = out.report;
            let (was_explored, was_tied) = self.explored[k];
            if self.segments.step(k, &rep) != rep.reward {
                self.mismatches += 1;
            }
            if self.segments.segs[k].is_some_and(|sg| sg.held_for == 0) {
                let t = w.robots()[k].avoid_table();
                let (st, a) = (usize::from(rep.state), usize::from(rep.action));
                let v = t.get(st, a).unwrap_or(0);
                self.explored[k] = (v < t.max(st), v == t.max(st) && t.ties_at_max(st) > 1);
            }
            if rep.behaviour != Behaviour::Avoid {
                self.last[k] = None;
                continue;
            }
            if let Some(r) = rep.reward {
                let rm = &mut self.reward_per_min[k];
                if rm.len() <= minute {
                    rm.resize(minute + 1, 0);
                }
                rm[minute] += i64::from(r);
                let to = AvoidState::from_index(rep.state);
                let cause = (r < 0 && to.front_blocked()).then(|| self.cause(w, k, to));
                let p = &mut self.per_robot[k];
                let turned =
                    self.last[k].is_some_and(|(_, a)| a != AvoidAction::Forward.index() as u8);
                if cause.is_some() && turned {
                    p.front_after_turn += 1;
                }
                p.rewards += 1;
                p.total += i64::from(r);
                p.explored += u32::from(was_explored);
                p.explored_punished += u32::from(was_explored && r < 0);
                p.tied_punished += u32::from(was_tied && r < 0);
                if cause.is_some()
                    && !turned
                    && self.last[k].is_some_and(|(s, _)| AvoidState::from_index(s).front_blocked())
                {
                    p.front_after_forward_blocked += 1;
                }
                if r > 0 {
                    p.positive += 1;
                } else if r == 0 {
                    p.neutral += 1;
                } else {
                    match cause {
                        None => {
                            p.turn_in_open += 1;
                            self.per_min[minute][0] += 1;
                        }
                        Some(Cause::Static) => {
                            p.front_static += 1;
                            self.per_min[minute][1] += 1;
                        }
                        Some(Cause::Robot) => {
                            p.front_robot += 1;
                            self.per_min[minute][2] += 1;
                            let forward = AvoidAction::Forward.index() as u8;
                            if self.last[k].is_some_and(|(s, a)| {
                                a == forward && !AvoidState::from_index(s).front_blocked()
                            }) {
                                p.front_robot_after_forward += 1;
                            }
                        }
                        Some(Cause::Unseen) => p.front_unseen += 1,
                    }
                }
            }
            self.last[k] = Some((rep.state, rep.action));
        }
    }
}

/// One test: per robot, contacts per minute and the avoidance design's reward per minute.
struct Test {
    contacts: Vec<f64>,
    reward: Vec<f64>,
}

/// Each robot driving `tables` (test mode) in trial `trial` for `test_s`.
fn test(s: &Scenario, tables: &[AvoidTable], trial: u32, test_s: f64) -> Result<Test, SimError> {
    let mut w = World::new(s)?;
    for (i, t) in tables.iter().enumerate() {
        w.set_tables(i, *t, None)?;
        w.set_mode(i, Mode::TEST)?;
    }
    w.reset_trial(trial)?;
    let robots: Vec<usize> = (0..tables.len()).collect();
    let mut reward = TestReward::new(&s.brain, &robots);
    w.run(Until::Seconds(test_s), &mut reward)?;
    let per_min = 60.0 / test_s.max(1e-9);
    Ok(Test {
        contacts: (0..tables.len())
            .map(|i| f64::from(w.robots()[i].contacts()) * per_min)
            .collect(),
        reward: reward.sums.iter().map(|&r| r as f64 * per_min).collect(),
    })
}

/// The observer of a learning run, the yardstick's hook on E1's or E2's one learning run
/// ([`avoidance::avoidance_observed`]): it sorts each reward as it is given.
pub struct Observer(RewardSorter);

impl Observer {
    /// The observer of `robots` robots learning in `open`.
    pub fn new(open: &Scenario, robots: usize) -> Self {
        Self(RewardSorter::new(open, robots.min(open.robots.len())))
    }
}

impl StepHooks for Observer {
    fn post_step(&mut self, w: &mut World) -> Result<(), SimError> {
        self.0.observe(w);
        Ok(())
    }
}

/// An avoidance experiment (E1: `robots = 1`, E2: 4) run in `open` with root seed `seed`, as
/// [`avoidance::avoidance`] runs it, with its yardstick measured on the same run: the
/// punishments by cause observed while it learns, then both tables' tests over `trials` trials.
pub fn measured(
    open: &Scenario,
    robots: usize,
    learn_s: f64,
    test_s: f64,
    seed: u64,
    trials: u32,
) -> Result<(AvoidResult, World, AvoidYardstick), SimError> {
    let mut observer = Observer::new(open, robots);
    let (learned, world) =
        avoidance::avoidance_observed(open, robots, learn_s, test_s, seed, &mut observer)?;
    let y = avoidance(open, &learned, observer, seed, trials)?;
    Ok((learned, world, y))
}

/// The yardstick of an avoidance experiment run in `open` with root seed `seed`, given its
/// result and the observer that rode along on its learning.
pub fn avoidance(
    open: &Scenario,
    learned: &AvoidResult,
    observed: Observer,
    seed: u64,
    trials: u32,
) -> Result<AvoidYardstick, SimError> {
    let mut s = open.clone();
    s.seed = seed;
    s.robots.truncate(learned.robots);
    let robots = s.robots.len();
    let tally = observed.0;
    let hand = vec![tables::hand_avoid_table(); robots];
    let mut runs = [Vec::new(), Vec::new()];
    for (run, t) in runs.iter_mut().zip([&learned.tables, &hand]) {
        for trial in 1..=trials.max(1) {
            run.push(test(&s, t, trial, learned.test_s)?);
        }
    }
    let mean = |v: &[Test], f: fn(&Test) -> &Vec<f64>| -> Vec<f64> {
        (0..robots)
            .map(|i| v.iter().map(|t| f(t)[i]).sum::<f64>() / v.len() as f64)
            .collect()
    };
    Ok(AvoidYardstick {
        robots,
        test_s: learned.test_s,
        trials: trials.max(1),
        learned_test_per_min: runs[0][0].contacts.clone(),
        hand_test_per_min: runs[1][0].contacts.clone(),
        learned_per_min: mean(&runs[0], |t| &t.contacts),
        hand_per_min: mean(&runs[1], |t| &t.contacts),
        learned_reward_per_min: mean(&runs[0], |t| &t.reward),
        hand_reward_per_min: mean(&runs[1], |t| &t.reward),
        punishments: tally.per_robot,
        punishments_per_min: tally.per_min,
        reward_per_min: tally.reward_per_min,
        replica_mismatches: tally.mismatches,
        front_rows_tied: learned
            .tables
            .iter()
            .map(|t| {
                (0..16_u8)
                    .filter(|&st| AvoidState::from_index(st).front_blocked())
                    .filter(|&st| t.ties_at_max(usize::from(st)) > 1)
                    .count() as u32
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use teachbots_sim::Pose;

    /// Two robots in an empty `open`: robot 0 at (40, 75) heading east, robot 1 at `other`.
    fn two(other: (f64, f64)) -> (Scenario, World) {
        let mut s = Scenario::builtin("open").unwrap();
        s.world.boxes.clear();
        s.world.cylinder.clear();
        s.robots.truncate(2);
        let mut w = World::new(&s).unwrap();
        w.place(
            0,
            Pose {
                x: 40.0,
                y: 75.0,
                heading: 0.0,
            },
        )
        .unwrap();
        w.place(
            1,
            Pose {
                x: other.0,
                y: other.1,
                heading: 3.0,
            },
        )
        .unwrap();
        (s, w)
    }

    #[test]
    fn a_punishment_is_put_down_to_what_the_front_sensors_see() {
        let front = AvoidState::from_sensors(true, true, false, false);
        // A neighbour 3 cm beyond the front of the body.
        let (s, w) = two((40.0 + 2.0 * 3.7 + 3.0, 75.0));
        assert!(matches!(
            RewardSorter::new(&s, 2).cause(&w, 0, front),
            Cause::Robot
        ));
        // The same robot, pushed against the east wall (x = 150) with the neighbour far away.
        let (s, mut w) = two((40.0, 20.0));
        w.place(
            0,
            Pose {
                x: 150.0 - 3.7 - 3.0,
                y: 75.0,
                heading: 0.0,
            },
        )
        .unwrap();
        assert!(matches!(
            RewardSorter::new(&s, 2).cause(&w, 0, front),
            Cause::Static
        ));
        // Nothing within the sensors' range.
        let (s, w) = two((40.0, 20.0));
        assert!(matches!(
            RewardSorter::new(&s, 2).cause(&w, 0, front),
            Cause::Unseen
        ));
    }
}
