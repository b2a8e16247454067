//! Teachers: who holds the remote while the follow behaviour is taught.
//!
//! A teacher sees what a person sees — the chaser's light system ([`Lights`]) — and holds one
//! button of the remote, or none. Like the paper's RF remote, the action held stays in force
//! until the teacher changes it. Every teacher implements [`Teacher`]; the teaching page and
//! the robot link drive the same interface through [`Remote`].
//!
//! * [`Scripted`]: the expert — the ideal action for each light state, at once, every time.
//! * [`SimulatedHuman`]: a person with a reaction delay, a rate of wrong choices and attention
//!   lapses (parameters in the scenario's `[teacher]` section).
//! * [`Nobody`]: no advice; the brain explores by roulette wheel with the compact update.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use teachbots_brain::{FollowAction, FollowState, Level, Lights, XorShift32};
use teachbots_sim::rng::{Stream, seed32_for};

/// Anything that can hold the remote.
pub trait Teacher {
    /// Called every control step with the lights the teacher sees; returns the button held.
    fn advise(&mut self, now_ms: u32, lights: Lights) -> Option<FollowAction>;
    /// A short name for reports.
    fn name(&self) -> &'static str;
}

/// The follow state the lights show, or None when the target light is off.
pub fn state_from_lights(l: Lights) -> Option<FollowState> {
    if !l.is_on(Lights::TARGET) {
        return None;
    }
    let angle = match (l.is_on(Lights::LEFT), l.is_on(Lights::RIGHT)) {
        (true, false) => Level::High,
        (false, true) => Level::Low,
        _ => Level::Ok,
    };
    let distance = match (l.is_on(Lights::FAR), l.is_on(Lights::CLOSE)) {
        (true, false) => Level::High,
        (false, true) => Level::Low,
        _ => Level::Ok,
    };
    Some(FollowState::new(angle, distance))
}

/// The expert: the ideal action for the state the lights show (`FollowState::expert_action`).
#[derive(Clone, Debug, Default)]
pub struct Scripted;

impl Teacher for Scripted {
    fn advise(&mut self, _now_ms: u32, lights: Lights) -> Option<FollowAction> {
        state_from_lights(lights).map(FollowState::expert_action)
    }
    fn name(&self) -> &'static str {
        "scripted"
    }
}

/// No teacher: the brain learns alone.
#[derive(Clone, Debug, Default)]
pub struct Nobody;

impl Teacher for Nobody {
    fn advise(&mut self, _now_ms: u32, _lights: Lights) -> Option<FollowAction> {
        None
    }
    fn name(&self) -> &'static str {
        "none"
    }
}

/// How a simulated person teaches (`[teacher]` of a scenario, read by
/// [`crate::sections`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HumanParams {
    /// Time from a change of the lights to the person's response, ms.
    pub reaction_ms: u32,
    /// Chance that a response is a wrong button (uniform over the other three), 0..1.
    pub error_rate: f64,
    /// Attention lapses per minute (the person looks away and keeps holding the button).
    pub lapses_per_min: f64,
    /// How long a lapse lasts, ms.
    pub lapse_ms: u32,
}

impl Default for HumanParams {
    /// A person watching closely: 400 ms to react, 10 % wrong buttons, a 2 s lapse twice a
    /// minute. (Our numbers: the paper does not measure its teachers.)
    fn default() -> Self {
        Self {
            reaction_ms: 400,
            error_rate: 0.10,
            lapses_per_min: 2.0,
            lapse_ms: 2000,
        }
    }
}

/// A simulated person: sees the lights `reaction_ms` late, presses a wrong button at
/// `error_rate`, notices a wrong button after another reaction time and corrects it, and looks
/// away now and then (holding whatever was held). Deterministic for a seed.
#[derive(Clone, Debug)]
pub struct SimulatedHuman {
    p: HumanParams,
    rng: XorShift32,
    /// Light changes not yet perceived: (time, lights).
    history: VecDeque<(u32, Lights)>,
    perceived: Lights,
    answered: Option<Lights>,
    answered_at: u32,
    held: Option<FollowAction>,
    lapse_until: u32,
    last_ms: u32,
}

impl SimulatedHuman {
    /// A person with these habits, teaching in a session of root seed `root` (its choices draw
    /// from stream [`Stream::Teacher`]).
    pub fn new(p: HumanParams, root: u64) -> Self {
        Self {
            p,
            rng: XorShift32::new(seed32_for(root, Stream::Teacher, 0)),
            history: VecDeque::new(),
            perceived: Lights(0),
            answered: None,
            answered_at: 0,
            held: None,
            lapse_until: 0,
            last_ms: 0,
        }
    }

    fn chance(&mut self, p: f64) -> bool {
        f64::from(self.rng.next_u32()) < p * 4_294_967_296.0
    }

    fn respond(&mut self, now_ms: u32, lights: Lights) {
        self.answered = Some(lights);
        self.answered_at = now_ms;
        self.held = state_from_lights(lights).map(|s| {
            let right = s.expert_action();
            if self.chance(self.p.error_rate) {
                let wrong: Vec<_> = FollowAction::ALL
                    .into_iter()
                    .filter(|&a| a != right)
                    .collect();
                wrong[usize::from(self.rng.below(wrong.len() as u16))]
            } else {
                right
            }
        });
    }
}

impl Teacher for SimulatedHuman {
    fn advise(&mut self, now_ms: u32, lights: Lights) -> Option<FollowAction> {
        let dt = now_ms.saturating_sub(self.last_ms);
        self.last_ms = now_ms;
        if self.history.back().map(|&(_, l)| l) != Some(lights) {
            self.history.push_back((now_ms, lights));
        }
        // What the person has taken in by now: the newest light state older than the delay.
        while let Some(&(t, l)) = self.history.front() {
            if now_ms.saturating_sub(t) < self.p.reaction_ms {
                break;
            }
            self.perceived = l;
            self.history.pop_front();
        }
        if now_ms >= self.lapse_until {
            // A lapse starts with probability rate·dt (a Poisson process).
            let p = self.p.lapses_per_min * f64::from(dt) / 60_000.0;
            if self.chance(p) {
                self.lapse_until = now_ms.saturating_add(self.p.lapse_ms);
            }
        }
        if now_ms < self.lapse_until {
            return self.held; // looking away: the button stays as it was
        }
        let seen = self.perceived;
        let wrong_button = self.held != state_from_lights(seen).map(FollowState::expert_action);
        if self.answered != Some(seen)
            || (wrong_button && now_ms.saturating_sub(self.answered_at) >= self.p.reaction_ms)
        {
            self.respond(now_ms, seen);
        }
        self.held
    }
    fn name(&self) -> &'static str {
        "simulated_human"
    }
}

/// A remote control whose button is pressed from elsewhere (the teaching page, the serial
/// remote, a test): clone it, hand one clone to the training loop and press on the other.
#[derive(Clone, Debug, Default)]
pub struct Remote {
    held: Arc<Mutex<Option<FollowAction>>>,
}

impl Remote {
    /// A remote with no button held.
    pub fn new() -> Self {
        Self::default()
    }

    /// Hold a button (or release with None).
    pub fn press(&self, action: Option<FollowAction>) {
        if let Ok(mut h) = self.held.lock() {
            *h = action;
        }
    }

    /// The button held now.
    pub fn held(&self) -> Option<FollowAction> {
        self.held.lock().map(|h| *h).unwrap_or(None)
    }
}

impl Teacher for Remote {
    fn advise(&mut self, _now_ms: u32, _lights: Lights) -> Option<FollowAction> {
        self.held()
    }
    fn name(&self) -> &'static str {
        "remote"
    }
}
