//! The behaviours, the subsumption arbiter and capture: the `iface` half of the brain.
//!
//! A chaser follows while an uncaptured target is in view and avoids obstacles otherwise; a
//! target only avoids. Each control step:
//!
//! 1. sense: raw readings → [`Percept`] (triggers, locator, target lock, heard captures);
//! 2. learn and decide, at *decision points* only. Algorithm 1 and 2 say "execute `a` and
//!    transit to `s'`": an action is held until the state changes, and the transition
//!    `(s, a) → s'` is then rewarded once. So a decision point is a step where the state or
//!    the behaviour changed, the teacher changed the button, or the action has been held for
//!    `hold_steps` control steps (then `s' = s`: the reward for staying). At a decision point
//!    the segment that ended is rewarded and its table updated (only if the same behaviour is
//!    still active: a follow segment that lost its target is neither rewarded nor punished;
//!    nor is one that the teacher cut short by changing the button while the state stayed, as
//!    it made no transition), and the next action is picked: the teacher's advice, roulette-wheel exploration or the
//!    greedy action. Rewarding every 32 ms step instead would punish the right action for
//!    every step it takes to work (a turn towards the target takes several steps, all spent in
//!    the bad state).
//! 3. capture: holding the target in the goal state for `capture_hold_ms` captures it.
//!
//! Time (`now_ms`) and randomness (`rng`) are arguments; configuration is a `&Config` that
//! firmware keeps in flash, so the RAM state is only the tables and a few bytes.

use crate::qtable::QTable;
use crate::rng::XorShift32;
use crate::sense::{
    self, IrChannel, NO_ID, Payload, Percept, Raw, SenseConfig, TargetView, in_mask,
    loudness_parts, with_id,
};
use crate::state::{
    AvoidAction, AvoidReward, AvoidState, FollowAction, FollowReward, FollowState, avoid_reward,
    follow_reward,
};
use crate::trigger::TriggerBank;

mod in_place;
mod lights;
mod target;

pub use lights::Lights;
pub use target::TargetBrain;

/// The avoidance table: 16 states × 3 actions.
pub type AvoidTable = QTable<16, 3>;
/// The follow table: 9 states × 4 actions.
pub type FollowTable = QTable<9, 4>;

/// Wheel speeds in percent of the maximum, −100..=100.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MotorCommand {
    /// Left wheel.
    pub left: i8,
    /// Right wheel.
    pub right: i8,
}

/// Wheel speeds of the actions (percent of the maximum).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Drive {
    /// Both wheels when driving forward.
    pub forward: i8,
    /// Each wheel, in opposite directions, when avoidance turns on the spot.
    pub turn: i8,
    /// Each wheel, in opposite directions, when following turns on the spot. Following
    /// steers gently, so a turn towards the target stops inside the centre band (and a person
    /// holding the remote can let go in time); avoidance turns fast to get clear of a wall.
    pub follow_turn: i8,
}

impl Drive {
    fn command(self, t: i8, turn_right: bool, turn_left: bool, forward: bool) -> MotorCommand {
        let f = self.forward;
        let nt = t.saturating_neg();
        match (turn_right, turn_left, forward) {
            (true, _, _) => MotorCommand { left: t, right: nt },
            (_, true, _) => MotorCommand { left: nt, right: t },
            (_, _, true) => MotorCommand { left: f, right: f },
            _ => MotorCommand::default(),
        }
    }

    /// The wheels for a follow action.
    pub fn follow(self, a: FollowAction) -> MotorCommand {
        self.command(
            self.follow_turn,
            a == FollowAction::TurnRight,
            a == FollowAction::TurnLeft,
            a == FollowAction::Forward,
        )
    }

    /// The wheels for an avoidance action.
    pub fn avoid(self, a: AvoidAction) -> MotorCommand {
        self.command(
            self.turn,
            a == AvoidAction::TurnRight,
            a == AvoidAction::TurnLeft,
            a == AvoidAction::Forward,
        )
    }
}

/// Which rule updates the follow table while a teacher advises (the E5 switch).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FollowRule {
    /// Algorithm 2 with the excess-training rule.
    Excess,
    /// Algorithm 2 with a plain clamp at `Q_MAX`.
    PlainCap,
}

/// How a behaviour picks its action when it is not being taught.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// The highest Q-value (ties to the lowest index).
    Greedy,
    /// Roulette wheel `(Q+1)/Σ(Q+1)`.
    Roulette,
}

/// The whole configuration; firmware keeps it in flash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// Sensing: triggers, locator, which carriers are targets.
    pub sense: SenseConfig,
    /// Action selection in test mode.
    pub test_selection: Selection,
    /// Update rule of the follow table when taught.
    pub follow_rule: FollowRule,
    /// Follow reward.
    pub follow_reward: FollowReward,
    /// The reward avoidance learns from.
    pub avoid_reward: AvoidReward,
    /// `m` of the compact update for avoidance.
    pub avoid_gain: u8,
    /// `m` of the compact update when the follow behaviour learns with no teacher.
    pub follow_gain: u8,
    /// How long the goal state must be held to capture, in ms; 0 never captures (training).
    pub capture_hold_ms: u16,
    /// Giving way: a chaser that has been locked on to one target for this long without
    /// capturing it lets it go, in ms; 0 never (and never while captures are off). Chasers
    /// that crowd one target (the target boxed in, each of them too close) would otherwise
    /// hold it for ever, none of them in the goal state.
    pub lock_limit_ms: u16,
    /// How long a chaser that gave way ignores that target, in ms.
    pub give_way_ms: u16,
    /// Escape: a robot whose avoidance state has not been clear for this long draws its
    /// avoidance actions by the roulette wheel, even in a greedy test, until it is clear
    /// again, in ms; 0 never.
    pub escape_ms: u16,
    /// The longest an action is held in an unchanged state before it is rewarded for staying
    /// and a new decision is made, in control steps.
    pub hold_steps: u8,
    /// A change of the teacher's button within this many control steps of entering a state
    /// is taken as the teacher's (late) answer to that state: the segment is re-labelled with
    /// the new button instead of being rewarded.
    pub advice_grace_steps: u8,
    /// Wheel speeds of the actions.
    pub drive: Drive,
}

/// Which tables learn. Both off is the test mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Mode {
    /// The avoidance table learns by itself (roulette + Algorithm 1).
    pub learn_avoid: bool,
    /// The follow table learns (teacher advice + Algorithm 2, or alone with Algorithm 1).
    pub learn_follow: bool,
}

impl Mode {
    /// Test mode: nothing learns.
    pub const TEST: Mode = Mode {
        learn_avoid: false,
        learn_follow: false,
    };
    /// Avoidance learns by itself (E1, E2, a target's learning mode); following does not.
    pub const LEARN_AVOID: Mode = Mode {
        learn_avoid: true,
        learn_follow: false,
    };
    /// Following learns, taught (the learn button; avoidance does not learn while taught).
    pub const LEARN_FOLLOW: Mode = Mode {
        learn_avoid: false,
        learn_follow: true,
    };
}

/// Which behaviour drove the wheels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Behaviour {
    /// Obstacle avoidance.
    Avoid = 0,
    /// Target following.
    Follow = 1,
    /// A captured target, standing still.
    Captured = 2,
}

/// What happened in a step, for logs, reward records and the teaching UI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Report {
    /// The behaviour that drove the wheels.
    pub behaviour: Behaviour,
    /// Its state index (avoidance 0..16, follow 0..9).
    pub state: u8,
    /// Its action index.
    pub action: u8,
    /// Whether the action was the teacher's.
    pub advised: bool,
    /// The reward given this step to the previous transition, if one was learned from.
    pub reward: Option<i8>,
    /// The target captured in this step.
    pub captured: Option<u8>,
}

/// The output of a control step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Output {
    /// Wheel speeds.
    pub motor: MotorCommand,
    /// The light system.
    pub lights: Lights,
    /// What the IR transmitter sends.
    pub payload: Payload,
    /// What happened.
    pub report: Report,
}

/// The segment in progress: one action held in one state, from the decision that chose it to
/// the next decision point (a new state, or `hold_steps` steps): `(behaviour, state, action,
/// advised)` and how long the action has been held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Segment {
    behaviour: Behaviour,
    state: u8,
    action: u8,
    advised: bool,
    /// Control steps the action has been held after the step that chose it.
    held_for: u8,
    /// Whether the action is an answer to this segment's state: false while a teacher's
    /// button carried over from the previous state is still held unchanged within the grace.
    fresh: bool,
}

impl Segment {
    /// Whether the segment goes on in this step (no decision point): the same behaviour and
    /// state, and held for fewer than `hold_steps` steps so far (so an action is held for at
    /// most `hold_steps` control steps).
    fn continues(&self, behaviour: Behaviour, state: u8, hold_steps: u8) -> bool {
        segment_continues(
            self.behaviour == behaviour && self.state == state,
            self.held_for,
            hold_steps,
        )
    }
}

/// The rule that cuts segments: a segment whose action has been held for `held_for` control
/// steps after the step that chose it goes on in a step where its behaviour and state are
/// unchanged (`same`) while it has been held fewer than `hold_steps` steps in all; otherwise
/// the step is a decision point. Exported so that a measure replaying a brain's segments from
/// its reports (the lab's test rewards) cuts them by this very rule.
#[inline]
pub fn segment_continues(same: bool, held_for: u8, hold_steps: u8) -> bool {
    same && held_for.saturating_add(1) < hold_steps
}

/// The avoidance half, shared by chasers and targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Avoider {
    table: AvoidTable,
    /// The last time the avoidance state was clear (or another behaviour drove), ms, the
    /// low 16 bits (held at most `escape_ms` behind the clock, so it never wraps).
    clear_at: u16,
}

impl Avoider {
    /// At a decision point, learn from the segment that ended (if it was an avoidance one) and
    /// choose the next action; otherwise hold the action. Returns the action, the reward
    /// given, and how long the new segment's action has been held.
    fn step(
        &mut self,
        now_ms: u32,
        segment: Option<Segment>,
        s: AvoidState,
        learn: bool,
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> (AvoidAction, Option<i8>, u8) {
        let state = s.index() as u8;
        let was_avoiding = segment.is_some_and(|p| p.behaviour == Behaviour::Avoid);
        let now = now_ms as u16;
        if s.clear() || !was_avoiding {
            self.clear_at = now;
        }
        if let Some(p) = segment.filter(|p| p.continues(Behaviour::Avoid, state, cfg.hold_steps)) {
            let a = AvoidAction::from_index(usize::from(p.action)).unwrap_or(AvoidAction::Forward);
            return (a, None, p.held_for.saturating_add(1));
        }
        let mut reward = None;
        if let Some(p) = segment.filter(|p| learn && p.behaviour == Behaviour::Avoid) {
            let from = AvoidState::from_index(p.state);
            if let Some(a) = AvoidAction::from_index(usize::from(p.action)) {
                let r = avoid_reward(cfg.avoid_reward, from, a, s);
                // Indices come from the state/action types, so this cannot fail.
                let _ = self.table.update_compact(
                    from.index(),
                    a.index(),
                    r,
                    cfg.avoid_gain,
                    s.index(),
                );
                reward = Some(r);
            }
        }
        // Escape: a greedy robot that has not been clear for `escape_ms` is caught in a
        // cycle of states (a corridor's ping-pong between two rows, a corner); it draws
        // its actions by the roulette wheel until it is clear again.
        let escaping = cfg.escape_ms != 0 && now.wrapping_sub(self.clear_at) >= cfg.escape_ms;
        if escaping {
            self.clear_at = now.wrapping_sub(cfg.escape_ms);
        }
        let pick = if learn || escaping || cfg.test_selection == Selection::Roulette {
            self.table.roulette(s.index(), rng)
        } else {
            self.table.greedy(s.index())
        };
        let a = AvoidAction::from_index(pick).unwrap_or(AvoidAction::Forward);
        (a, reward, 0)
    }
}

/// The chaser's brain: both tables, triggers, target lock and capture state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChaserBrain {
    avoider: Avoider,
    follow: FollowTable,
    triggers: TriggerBank,
    captured: u16,
    hold_since: u32,
    /// When the lock on `lock` began, ms, the low 16 bits (a lock ends at `lock_limit_ms`).
    lock_since: u16,
    /// When this chaser gave way on `shunned`, ms, the low 16 bits (it ends at
    /// `give_way_ms`).
    shunned_since: u16,
    segment: Option<Segment>,
    id: u8,
    lock: u8,
    /// The target this chaser gave way on, or [`NO_ID`].
    shunned: u8,
    captive: u8,
    holding: bool,
    /// Which tables learn.
    pub mode: Mode,
}

impl ChaserBrain {
    /// A chaser with the given ID and tables, in test mode.
    pub const fn new(id: u8, avoid: AvoidTable, follow: FollowTable) -> Self {
        Self {
            avoider: Avoider {
                table: avoid,
                clear_at: 0,
            },
            follow,
            triggers: TriggerBank::new(),
            captured: 0,
            hold_since: 0,
            lock_since: 0,
            shunned_since: 0,
            segment: None,
            id,
            lock: NO_ID,
            shunned: NO_ID,
            captive: NO_ID,
            holding: false,
            mode: Mode::TEST,
        }
    }

    /// The robot ID (= its IR carrier).
    pub const fn id(&self) -> u8 {
        self.id
    }

    /// The avoidance table.
    pub const fn avoid_table(&self) -> &AvoidTable {
        &self.avoider.table
    }

    /// The follow table.
    pub const fn follow_table(&self) -> &FollowTable {
        &self.follow
    }

    /// Replace the tables (a Q-table write-in); the learning history is forgotten.
    pub fn load_tables(&mut self, avoid: AvoidTable, follow: FollowTable) {
        self.avoider.table = avoid;
        self.follow = follow;
        self.segment = None;
    }

    /// The targets this chaser knows to be captured (bit i = ID i).
    pub const fn known_captured(&self) -> u16 {
        self.captured
    }

    /// The target this chaser is locked on to, or [`NO_ID`].
    pub const fn locked(&self) -> u8 {
        self.lock
    }

    /// The target this chaser captured, or [`NO_ID`].
    pub const fn captive(&self) -> u8 {
        self.captive
    }

    /// The world jumped (a robot was picked up and set down elsewhere): the segment in
    /// progress made no transition of its own, so it ends unrewarded, and the button held now
    /// counts as carried over (not yet the teacher's answer to what the chaser sees next).
    pub fn interrupt(&mut self) {
        if let Some(p) = self.segment.as_mut() {
            p.fresh = false;
            p.held_for = 0;
        }
    }

    /// Forget capture knowledge and the target lock (a new trial with the same tables).
    pub fn reset_episode(&mut self) {
        self.captured = 0;
        self.captive = NO_ID;
        self.lock = NO_ID;
        self.shunned = NO_ID;
        self.holding = false;
        self.segment = None;
        self.triggers = TriggerBank::new();
    }

    /// Make a chaser whose bytes are all zero `ChaserBrain::new(0, zeroed, zeroed)`, writing
    /// only the fields that are not zero in it: a firmware keeps its brain in a static that
    /// starts all zero (in `.bss`, so no image of it takes flash) and calls this at power-on
    /// (the firmware's tests hold the result equal to `new`).
    pub fn init_from_zero(&mut self) {
        self.segment = None;
        self.lock = NO_ID;
        self.shunned = NO_ID;
        self.captive = NO_ID;
    }

    /// The target this chaser gave way on and ignores for now, or [`NO_ID`].
    pub const fn shunned(&self) -> u8 {
        self.shunned
    }

    /// Turn raw readings into a percept at time `now_ms`: triggers, captures heard, target
    /// lock (and giving way, [`Config::lock_limit_ms`]).
    pub fn perceive(&mut self, now_ms: u32, raw: &Raw, cfg: &Config) -> Percept {
        self.perceive_from(now_ms, &raw.distance, raw.ir.channels(), cfg)
    }

    /// [`perceive`](Self::perceive) from the parts of a [`Raw`]: the distance readings and
    /// the IR channels heard (a firmware that hears one carrier passes a one-channel slice
    /// instead of a whole 8-channel [`Raw`]).
    pub fn perceive_from(
        &mut self,
        now_ms: u32,
        distance: &[u8; 4],
        channels: &[IrChannel],
        config: &Config,
    ) -> Percept {
        let cfg = &config.sense;
        let avoid = sense::avoid_state(&mut self.triggers, distance, cfg.proximity);
        self.give_way(now_ms, config);
        for p in channels.iter().filter_map(|c| c.payload) {
            if p.captive != NO_ID {
                self.captured = with_id(self.captured, p.captive);
            }
        }
        // The mask by value: a closure that kept `cfg` would make a firmware keep its whole
        // configuration in SRAM to read one field through a pointer.
        let targets = cfg.targets;
        let shunned = self.shunned;
        let chasable = |c: &&IrChannel| {
            in_mask(targets, c.carrier)
                && !in_mask(self.captured, c.carrier)
                && c.carrier != shunned
        };
        // Keep the locked target while it stays in view; otherwise lock on to the loudest
        // (the last of equally loud ones, as `max_by_key` picks). One pass over the
        // channels: smaller code on an 8-bit chip than a search and then a maximum.
        let mut loudest: Option<(&IrChannel, (u8, u32))> = None;
        let mut locked = None;
        for c in channels.iter().filter(chasable) {
            if c.carrier == self.lock {
                locked = Some(c);
                break;
            }
            let l = loudness_parts(c);
            if loudest.is_none_or(|(_, m)| l >= m) {
                loudest = Some((c, l));
            }
        }
        let chosen = locked.or(loudest.map(|(c, _)| c));
        let target = match chosen {
            Some(c) => {
                if c.carrier != self.lock {
                    sense::reset_follow(&mut self.triggers);
                    self.lock = c.carrier;
                    self.lock_since = now_ms as u16;
                    self.holding = false;
                }
                sense::follow_view(&mut self.triggers, c, cfg)
            }
            None => {
                self.lock = NO_ID;
                self.holding = false;
                None
            }
        };
        Percept { avoid, target }
    }

    /// Let go of a target held for `lock_limit_ms` without a capture, and ignore it for
    /// `give_way_ms`; forget a target given way on once that time is over.
    fn give_way(&mut self, now_ms: u32, cfg: &Config) {
        // Both spans are checked every step and end within 65.5 s, so 16 bits of the clock
        // are enough.
        let now = now_ms as u16;
        if self.shunned != NO_ID && now.wrapping_sub(self.shunned_since) >= cfg.give_way_ms {
            self.shunned = NO_ID;
        }
        let on = cfg.lock_limit_ms != 0 && cfg.capture_hold_ms != 0;
        if on && self.lock != NO_ID && now.wrapping_sub(self.lock_since) >= cfg.lock_limit_ms {
            self.shunned = self.lock;
            self.shunned_since = now;
            self.lock = NO_ID;
            self.holding = false;
        }
    }

    /// One control step. `advice` is the teacher's current action (used in learning mode).
    pub fn step(
        &mut self,
        now_ms: u32,
        raw: &Raw,
        advice: Option<FollowAction>,
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> Output {
        let percept = self.perceive(now_ms, raw, cfg);
        self.decide(now_ms, &percept, advice, cfg, rng)
    }

    /// [`step`](Self::step) from the parts of a [`Raw`] (see [`perceive_from`](Self::perceive_from)).
    pub fn step_from(
        &mut self,
        now_ms: u32,
        distance: &[u8; 4],
        channels: &[IrChannel],
        advice: Option<FollowAction>,
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> Output {
        let percept = self.perceive_from(now_ms, distance, channels, cfg);
        self.decide(now_ms, &percept, advice, cfg, rng)
    }

    /// The deciding half of [`step`](Self::step), from a percept.
    pub fn decide(
        &mut self,
        now_ms: u32,
        percept: &Percept,
        advice: Option<FollowAction>,
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> Output {
        let mut captured_now = None;
        let (behaviour, state, action, advised, reward, held_for, fresh, motor) = match percept
            .target
        {
            Some(view) => {
                let s = view.state;
                let state = s.index() as u8;
                let advice = if self.mode.learn_follow { advice } else { None };
                let same = self
                    .segment
                    .filter(|p| p.continues(Behaviour::Follow, state, cfg.hold_steps));
                let held = same.filter(|p| match advice {
                    Some(a) => p.advised && p.action == a.index() as u8,
                    None => !p.advised,
                });
                // The teacher answers a new state late (a person's reaction time; even a script
                // sees the lights one step late). A button change early in a segment is that
                // answer: the segment is re-labelled with it and nothing is learned from the
                // stale part.
                let relabel = match (same, advice) {
                    (Some(p), Some(a)) if held.is_none() && p.held_for < cfg.advice_grace_steps => {
                        Some((a, p.held_for.saturating_add(1)))
                    }
                    _ => None,
                };
                let (a, advised, reward, held_for) = match (held, relabel) {
                    (Some(p), _) => (
                        FollowAction::from_index(usize::from(p.action))
                            .unwrap_or(FollowAction::Stop),
                        p.advised,
                        None,
                        p.held_for.saturating_add(1),
                    ),
                    (None, Some((a, held_for))) => (a, true, None, held_for),
                    (None, None) => {
                        // The teacher changed the button while the state stayed: the action
                        // was cut short before it made a transition, so it teaches nothing
                        // (a late answer replacing a stale button, or a corrected slip).
                        let interrupted = same.is_some();
                        let reward = if interrupted {
                            None
                        } else {
                            self.learn_follow(s, cfg)
                        };
                        // One pick for both modes (one copy of its code on an 8-bit chip):
                        // learning explores by the roulette wheel, a test selects as
                        // configured.
                        let (a, advised) = match (self.mode.learn_follow, advice) {
                            (true, Some(a)) => (a, true),
                            (learn, _) => {
                                let sel = if learn {
                                    Selection::Roulette
                                } else {
                                    cfg.test_selection
                                };
                                (self.pick_follow(s, sel, rng), false)
                            }
                        };
                        (a, advised, reward, 0)
                    }
                };
                // A button carried over unchanged from the previous segment is not yet the
                // teacher's answer to this state.
                let fresh = match (held, relabel) {
                    (Some(p), _) => {
                        p.fresh || p.held_for.saturating_add(1) >= cfg.advice_grace_steps
                    }
                    (None, Some(_)) => true,
                    (None, None) => {
                        !(advised
                            && self
                                .segment
                                .is_some_and(|p| p.advised && p.action == a.index() as u8))
                    }
                };
                captured_now = self.hold(now_ms, &view, cfg);
                let motor = cfg.drive.follow(a);
                (
                    Behaviour::Follow,
                    state,
                    a.index() as u8,
                    advised,
                    reward,
                    held_for,
                    fresh,
                    motor,
                )
            }
            None => {
                self.holding = false;
                let (a, reward, held_for) = self.avoider.step(
                    now_ms,
                    self.segment,
                    percept.avoid,
                    self.mode.learn_avoid,
                    cfg,
                    rng,
                );
                let motor = cfg.drive.avoid(a);
                let state = percept.avoid.index() as u8;
                (
                    Behaviour::Avoid,
                    state,
                    a.index() as u8,
                    false,
                    reward,
                    held_for,
                    true,
                    motor,
                )
            }
        };
        self.segment = Some(Segment {
            behaviour,
            state,
            action,
            advised,
            held_for,
            fresh,
        });
        Output {
            motor,
            lights: Lights::of(percept.target.as_ref(), self.captive != NO_ID),
            payload: Payload {
                from: self.id,
                captive: self.captive,
            },
            report: Report {
                behaviour,
                state,
                action,
                advised,
                reward,
                captured: captured_now,
            },
        }
    }

    fn pick_follow(&self, s: FollowState, sel: Selection, rng: &mut XorShift32) -> FollowAction {
        let i = match sel {
            Selection::Greedy => self.follow.greedy(s.index()),
            Selection::Roulette => self.follow.roulette(s.index(), rng),
        };
        FollowAction::from_index(i).unwrap_or(FollowAction::Stop)
    }

    /// Reward the previous follow transition with the state reached and update the table.
    fn learn_follow(&mut self, s: FollowState, cfg: &Config) -> Option<i8> {
        let p = self.segment.filter(|p| p.behaviour == Behaviour::Follow)?;
        if !self.mode.learn_follow || !p.fresh {
            // A segment that ended before the teacher answered its state teaches nothing.
            return None;
        }
        let r = follow_reward(cfg.follow_reward, s);
        let (from, a, to) = (usize::from(p.state), usize::from(p.action), s.index());
        // Indices come from the state/action types, so these cannot fail.
        let _ = match (p.advised, cfg.follow_rule) {
            (true, FollowRule::Excess) => self.follow.update_teacher(from, a, r, to),
            (true, FollowRule::PlainCap) => self.follow.update_plain_cap(from, a, r, to),
            (false, _) => self.follow.update_compact(from, a, r, cfg.follow_gain, to),
        };
        Some(r)
    }

    /// Count the time in the goal state; capture when it reaches the hold time.
    fn hold(&mut self, now_ms: u32, view: &TargetView, cfg: &Config) -> Option<u8> {
        if !view.state.is_goal() || cfg.capture_hold_ms == 0 {
            self.holding = false;
            return None;
        }
        if !self.holding {
            self.holding = true;
            self.hold_since = now_ms;
            return None;
        }
        if now_ms.wrapping_sub(self.hold_since) < u32::from(cfg.capture_hold_ms) {
            return None;
        }
        self.holding = false;
        self.captive = view.id;
        self.captured = with_id(self.captured, view.id);
        self.lock = NO_ID;
        Some(view.id)
    }
}
