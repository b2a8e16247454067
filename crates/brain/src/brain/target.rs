//! The target's brain: avoidance only (the avoider shared with the chaser), and standing
//! still once a chaser's payload names it as its captive.

use super::{Avoider, Behaviour, Config, Lights, Mode, MotorCommand, Output, Report, Segment};
use crate::AvoidTable;
use crate::rng::XorShift32;
use crate::sense::{self, IrChannel, NO_ID, Payload, Raw};
use crate::state::AvoidAction;
use crate::trigger::TriggerBank;

/// A target's brain: avoidance only; it stops once a chaser announces it as its captive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetBrain {
    // Seen by the rest of `brain` (the in-place loader).
    pub(super) avoider: Avoider,
    triggers: TriggerBank,
    pub(super) segment: Option<Segment>,
    id: u8,
    captured_by: u8,
    /// Which tables learn (`learn_follow` is ignored).
    pub mode: Mode,
}

impl TargetBrain {
    /// A target with the given ID and avoidance table, in test mode.
    pub const fn new(id: u8, avoid: AvoidTable) -> Self {
        Self {
            avoider: Avoider {
                table: avoid,
                clear_at: 0,
            },
            triggers: TriggerBank::new(),
            segment: None,
            id,
            captured_by: NO_ID,
            mode: Mode::TEST,
        }
    }

    /// The robot ID.
    pub const fn id(&self) -> u8 {
        self.id
    }

    /// The avoidance table.
    pub const fn avoid_table(&self) -> &AvoidTable {
        &self.avoider.table
    }

    /// Replace the avoidance table.
    pub fn load_table(&mut self, avoid: AvoidTable) {
        self.avoider.table = avoid;
        self.segment = None;
    }

    /// The chaser that captured this target, or [`NO_ID`].
    pub const fn captured_by(&self) -> u8 {
        self.captured_by
    }

    /// Free the target again (a new trial).
    pub fn reset_episode(&mut self) {
        self.captured_by = NO_ID;
        self.segment = None;
        self.triggers = TriggerBank::new();
    }

    /// One control step.
    pub fn step(&mut self, now_ms: u32, raw: &Raw, cfg: &Config, rng: &mut XorShift32) -> Output {
        self.step_from(now_ms, &raw.distance, raw.ir.channels(), cfg, rng)
    }

    /// [`step`](Self::step) from the parts of a [`Raw`]: the distance readings and the IR
    /// channels heard (a firmware passes the few it heard, not a whole 8-channel `Raw`).
    pub fn step_from(
        &mut self,
        now_ms: u32,
        distance: &[u8; 4],
        channels: &[IrChannel],
        cfg: &Config,
        rng: &mut XorShift32,
    ) -> Output {
        if self.captured_by == NO_ID {
            if let Some(p) = channels
                .iter()
                .filter_map(|c| c.payload)
                .find(|p| p.captive == self.id && p.from != self.id)
            {
                self.captured_by = p.from;
            }
        }
        let s = sense::avoid_state(&mut self.triggers, distance, cfg.sense.proximity);
        let captured = self.captured_by != NO_ID;
        let (behaviour, action, reward, held_for, motor) = if captured {
            (
                Behaviour::Captured,
                AvoidAction::Forward,
                None,
                0,
                MotorCommand::default(),
            )
        } else {
            let (a, r, held_for) =
                self.avoider
                    .step(now_ms, self.segment, s, self.mode.learn_avoid, cfg, rng);
            (Behaviour::Avoid, a, r, held_for, cfg.drive.avoid(a))
        };
        self.segment = Some(Segment {
            behaviour,
            state: s.index() as u8,
            action: action.index() as u8,
            advised: false,
            held_for,
            fresh: true,
        });
        Output {
            motor,
            lights: Lights::of(None, captured),
            payload: Payload {
                from: self.id,
                captive: if captured { self.id } else { NO_ID },
            },
            report: Report {
                behaviour,
                state: s.index() as u8,
                action: action.index() as u8,
                advised: false,
                reward,
                captured: None,
            },
        }
    }
}
