//! Raw readings in, checked percepts out (the `wire` half of the brain, as smoltcp splits it).
//!
//! The simulator or the firmware fills a [`Raw`] from its ADCs and IR receivers; the brain turns
//! it into a [`Percept`] once, through its Schmitt triggers and the locator, and the behaviours
//! see nothing else.

use crate::locator::{self, LocatorCal};
use crate::state::{AvoidState, FollowState, Level};
use crate::trigger::{Direction, Levels, TriggerBank};

/// How many IR carriers one reading can hold (fixed capacity, no heap).
pub const MAX_CHANNELS: usize = 8;
/// "No robot" in an ID field.
pub const NO_ID: u8 = 0xFF;
/// The largest robot ID (IDs index a 16-bit mask).
pub const MAX_ID: u8 = 15;

/// The IR payload every robot transmits: its own ID and the ID of its captive.
///
/// A chaser sends `captive = ID of the target it captured`; a captured target sends
/// `captive = its own ID`, so any chaser that sees it also learns it is taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Payload {
    /// The sender.
    pub from: u8,
    /// The captive, or [`NO_ID`].
    pub captive: u8,
}

impl Payload {
    /// A payload with no captive.
    pub const fn plain(from: u8) -> Self {
        Self {
            from,
            captive: NO_ID,
        }
    }
}

/// One IR carrier as the receivers heard it after the band-pass filters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IrChannel {
    /// The carrier (= the sender's ID).
    pub carrier: u8,
    /// Strengths. Receiver pair: `[left, right, 0]`; tone detectors: `[left, middle, right]`.
    pub strength: [u32; 3],
    /// The payload decoded from the carrier, if it came through.
    pub payload: Option<Payload>,
}

/// The IR carriers heard in one control step (at most [`MAX_CHANNELS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IrFrame {
    channels: [IrChannel; MAX_CHANNELS],
    len: u8,
}

impl Default for IrFrame {
    fn default() -> Self {
        Self::new()
    }
}

const EMPTY_CHANNEL: IrChannel = IrChannel {
    carrier: NO_ID,
    strength: [0; 3],
    payload: None,
};

impl IrFrame {
    /// An empty frame.
    pub const fn new() -> Self {
        Self {
            channels: [EMPTY_CHANNEL; MAX_CHANNELS],
            len: 0,
        }
    }

    /// Add a channel; a full frame hands the channel back.
    pub fn push(&mut self, ch: IrChannel) -> Result<(), IrChannel> {
        match self.channels.get_mut(usize::from(self.len)) {
            Some(slot) => {
                *slot = ch;
                self.len = self.len.saturating_add(1);
                Ok(())
            }
            None => Err(ch),
        }
    }

    /// The channels heard.
    pub fn channels(&self) -> &[IrChannel] {
        self.channels.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// Remove every channel.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

/// Everything a robot's sensors delivered in one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Raw {
    /// Distance sensors as 8-bit ADC values (higher = nearer): front-left, front-right, left,
    /// right.
    pub distance: [u8; 4],
    /// IR carriers heard.
    pub ir: IrFrame,
}

/// Tone-detector calibration (the paper's real-robot locator).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ToneCal {
    /// A tone detector fires when its receiver's magnitude passes this (rising).
    pub detect: Levels,
    /// Too close when the average magnitude of the three receivers passes this (rising).
    pub close: Levels,
    /// Too far when the average magnitude falls to this (falling).
    pub far: Levels,
}

/// Which target locator the chaser carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorModel {
    /// Two receivers and the integer locator of Eqs. 2–5.
    Pair(LocatorCal),
    /// Three tone detectors and an averaged magnitude (the real robot).
    Tones(ToneCal),
}

/// The sensing half of the configuration (lives in flash).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SenseConfig {
    /// Each distance sensor is on when its ADC value passes this (rising).
    pub proximity: Levels,
    /// The locator.
    pub model: SensorModel,
    /// Angle error: "left" when `cos×100` passes `enter`, "right" when `−cos×100` does.
    pub angle: Levels,
    /// Too close when `D` falls to this (falling; units of the locator).
    pub too_close: Levels,
    /// Too far when `D` rises to this (rising).
    pub too_far: Levels,
    /// The carriers that belong to targets (bit i = ID i).
    pub targets: u16,
}

/// The target a chaser has locked on to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetView {
    /// Its carrier/ID.
    pub id: u8,
    /// The follow state.
    pub state: FollowState,
    /// `D` in locator units (0 with the tone model, which has no distance figure).
    pub distance: u8,
    /// `cos φ × 100` (0 with the tone model).
    pub cos100: i8,
}

/// What the behaviours see.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Percept {
    /// Avoidance state.
    pub avoid: AvoidState,
    /// The locked target, if an uncaptured one is in view.
    pub target: Option<TargetView>,
}

// Trigger bits in the bank.
const BIT_PROX: u8 = 0; // 0..=3
const BIT_LEFT: u8 = 4;
const BIT_RIGHT: u8 = 5;
const BIT_CLOSE: u8 = 6;
const BIT_FAR: u8 = 7;
const BIT_TONE: u8 = 8; // 8..=10
const FOLLOW_MASK: u16 = 0b111_1111_0000;

/// The avoidance state from the four proximity readings through their triggers.
pub fn avoid_state(bank: &mut TriggerBank, distance: &[u8; 4], levels: Levels) -> AvoidState {
    let mut on = [false; 4];
    for ((o, &v), bit) in on.iter_mut().zip(distance.iter()).zip(BIT_PROX..) {
        *o = bank.feed(bit, i32::from(v), levels, Direction::Rising);
    }
    let [fl, fr, l, r] = on;
    AvoidState::from_sensors(fl, fr, l, r)
}

/// Forget the follow triggers (on a change of target).
pub fn reset_follow(bank: &mut TriggerBank) {
    bank.clear_mask(FOLLOW_MASK);
}

fn level(low: bool, high: bool) -> Level {
    match (low, high) {
        (true, false) => Level::Low,
        (false, true) => Level::High,
        _ => Level::Ok,
    }
}

/// The follow view of one channel through the triggers; None if it does not locate.
pub fn follow_view(
    bank: &mut TriggerBank,
    ch: &IrChannel,
    cfg: &SenseConfig,
) -> Option<TargetView> {
    let [a, b, c] = ch.strength;
    match cfg.model {
        SensorModel::Pair(cal) => {
            let fix = locator::locate(a, b, &cal)?;
            let cos = i32::from(fix.cos100);
            let left = bank.feed(BIT_LEFT, cos, cfg.angle, Direction::Rising);
            let right = bank.feed(
                BIT_RIGHT,
                cos.saturating_neg(),
                cfg.angle,
                Direction::Rising,
            );
            let d = i32::from(fix.distance);
            let close = bank.feed(BIT_CLOSE, d, cfg.too_close, Direction::Falling);
            let far = bank.feed(BIT_FAR, d, cfg.too_far, Direction::Rising);
            Some(TargetView {
                id: ch.carrier,
                state: FollowState::new(level(right, left), level(close, far)),
                distance: fix.distance,
                cos100: fix.cos100,
            })
        }
        SensorModel::Tones(t) => {
            let mut fired = [false; 3];
            for ((f, &s), bit) in fired.iter_mut().zip(ch.strength.iter()).zip(BIT_TONE..) {
                *f = bank.feed(bit, clamp_i32(s), t.detect, Direction::Rising);
            }
            let angle = match fired {
                [false, false, false] => return None,
                [true, _, false] => Level::High,
                [false, _, true] => Level::Low,
                _ => Level::Ok,
            };
            let avg = clamp_i32(average3(a, b, c));
            let close = bank.feed(BIT_CLOSE, avg, t.close, Direction::Rising);
            let far = bank.feed(BIT_FAR, avg, t.far, Direction::Falling);
            Some(TargetView {
                id: ch.carrier,
                state: FollowState::new(angle, level(close, far)),
                distance: 0,
                cos100: 0,
            })
        }
    }
}

/// `⌊(a + b + c) / 3⌋`, exact for every input, in `u32` arithmetic: an 8-bit chip has no
/// 64-bit divider, and a software one costs kilobytes of flash and thousands of cycles. The
/// sum is `h·2^32 + l` with `h` the carries (0..=2); as `2^32 = 3·Q + 1` (`Q = ⌊2^32 / 3⌋`)
/// and `l = 3·⌊l / 3⌋ + l mod 3`, the sum is `3·(h·Q + ⌊l / 3⌋) + h + l mod 3`, whose last
/// two terms (at most 4) add one more third when they reach 3: one division, of `l` by 3.
pub fn average3(a: u32, b: u32, c: u32) -> u32 {
    const Q: u32 = u32::MAX / 3;
    let (l, c1) = a.overflowing_add(b);
    let (l, c2) = l.overflowing_add(c);
    let h = u32::from(c1).wrapping_add(u32::from(c2));
    let (q, r) = (l.wrapping_div(3), l.wrapping_rem(3));
    // h ≤ 2 and r ≤ 2, and h·Q + ⌊l / 3⌋ is the average of three u32 values or one less:
    // nothing wraps.
    h.wrapping_mul(Q)
        .wrapping_add(q)
        .wrapping_add(u32::from(h.wrapping_add(r) >= 3))
}

fn clamp_i32(v: u32) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

/// Whether `id` is set in a 16-bit ID mask (IDs above 15 never are).
pub const fn in_mask(mask: u16, id: u8) -> bool {
    match 1_u16.checked_shl(id as u32) {
        Some(m) => mask & m != 0,
        None => false,
    }
}

/// `mask` with `id` set (IDs above 15 are ignored).
pub const fn with_id(mask: u16, id: u8) -> u16 {
    match 1_u16.checked_shl(id as u32) {
        Some(m) => mask | m,
        None => mask,
    }
}

/// The total strength of a channel, for picking the nearest target.
pub fn loudness(ch: &IrChannel) -> u64 {
    // Three u32 values never overflow a u64, so the sum wraps nowhere (and needs no
    // saturation code on an 8-bit chip).
    let [a, b, c] = ch.strength;
    u64::from(a)
        .wrapping_add(u64::from(b))
        .wrapping_add(u64::from(c))
}

/// [`loudness`] as (carries, low 32 bits): ordered as the `u64` sum is (the carries are its
/// high part, 0..=2), in 5 bytes instead of 8 for an 8-bit chip to add and compare.
pub fn loudness_parts(ch: &IrChannel) -> (u8, u32) {
    let [a, b, c] = ch.strength;
    let (s, c1) = a.overflowing_add(b);
    let (s, c2) = s.overflowing_add(c);
    (u8::from(c1).wrapping_add(u8::from(c2)), s)
}

#[cfg(test)]
mod tests {
    use super::average3;

    /// The 64-bit average the tone model used before (`average3` avoids 64-bit division).
    fn wide(a: u32, b: u32, c: u32) -> u32 {
        ((u64::from(a) + u64::from(b) + u64::from(c)) / 3) as u32
    }

    #[test]
    fn loudness_parts_is_loudness() {
        let mut rng = crate::XorShift32::new(11);
        let edges = [0, 1, u32::MAX / 2, u32::MAX - 1, u32::MAX];
        let mut cases: Vec<[u32; 3]> = Vec::new();
        for a in edges {
            for b in edges {
                for c in edges {
                    cases.push([a, b, c]);
                }
            }
        }
        for _ in 0..10_000 {
            cases.push([
                rng.next_u32(),
                rng.next_u32(),
                rng.next_u32() >> (rng.next_u32() % 32),
            ]);
        }
        let ch = |strength| super::IrChannel {
            carrier: 4,
            strength,
            payload: None,
        };
        for s in &cases {
            let (hi, lo) = super::loudness_parts(&ch(*s));
            assert_eq!(
                (u64::from(hi) << 32) | u64::from(lo),
                super::loudness(&ch(*s))
            );
        }
    }

    #[test]
    fn average3_is_the_exact_average() {
        let edges = [
            0,
            1,
            2,
            3,
            4,
            1 << 30,
            u32::MAX / 3,
            u32::MAX - 2,
            u32::MAX - 1,
            u32::MAX,
        ];
        for a in edges {
            for b in edges {
                for c in edges {
                    assert_eq!(average3(a, b, c), wide(a, b, c), "{a} {b} {c}");
                }
            }
        }
        let mut rng = crate::XorShift32::new(7);
        for _ in 0..200_000 {
            let (a, b, c) = (
                rng.next_u32(),
                rng.next_u32(),
                rng.next_u32() >> (rng.next_u32() % 32),
            );
            assert_eq!(average3(a, b, c), wide(a, b, c), "{a} {b} {c}");
        }
    }
}
