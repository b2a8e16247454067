//! What the board reads each control step, and how it becomes the brain's [`Raw`] and the
//! remote's buttons.

use teachbots_brain::{FollowAction, IrChannel, Payload, Raw, SensorModel};

use crate::cal;

/// The board's readings in one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Readings {
    /// Distance sensors, 8-bit ADC (higher = nearer): front-left, front-right, left, right.
    pub distance: [u8; 4],
    /// Target magnitudes, 10-bit ADC. Receiver pair: `[left, right]`; tone detectors:
    /// `[averaged magnitude, unused]`.
    pub magnitude: [u16; 2],
    /// Tone detectors that fired: bit 0 left, bit 1 middle, bit 2 right.
    pub tones: u8,
    /// Buttons held (after the board's inversion of active-low inputs), see [`button`].
    pub buttons: u8,
}

/// Button bits of [`Readings::buttons`].
pub mod button {
    /// The remote's "turn right" button.
    pub const RIGHT: u8 = 1 << 0;
    /// "Turn left".
    pub const LEFT: u8 = 1 << 1;
    /// "Forward".
    pub const FORWARD: u8 = 1 << 2;
    /// "Stop".
    pub const STOP: u8 = 1 << 3;
    /// Learning mode (the follow table learns from the teacher).
    pub const LEARN: u8 = 1 << 4;
    /// Test mode (nothing learns).
    pub const TEST: u8 = 1 << 5;
}

/// The target as the brain hears it: at most one IR channel, on [`cal::TARGET_CARRIER`]
/// (the receivers' filters pass only that carrier; the real robot decodes no payload).
pub fn target_channel(r: &Readings, model: &SensorModel) -> Option<IrChannel> {
    Some(IrChannel {
        carrier: cal::TARGET_CARRIER,
        strength: target_strengths(r, model)?,
        payload: None,
    })
}

/// The strengths of [`target_channel`], if the receivers hear the target.
pub fn target_strengths(r: &Readings, model: &SensorModel) -> Option<[u32; 3]> {
    let mut s = [0; 3];
    target_strengths_into(r, model, &mut s).then_some(s)
}

/// [`target_strengths`] written into `s` (left as it was when the target is not heard): no
/// strengths passed by value, smaller code on an 8-bit chip. Whether the target is heard.
pub fn target_strengths_into(r: &Readings, model: &SensorModel, s: &mut [u32; 3]) -> bool {
    match model {
        SensorModel::Pair(_) => {
            let floor = |m: u16| if m < cal::PAIR_FLOOR { 0 } else { u32::from(m) };
            let (a, b) = (floor(r.magnitude[0]), floor(r.magnitude[1]));
            if a == 0 && b == 0 {
                return false;
            }
            *s = [a, b, 0];
            true
        }
        SensorModel::Tones(_) => tone_strengths_into(r.tones, r.magnitude[0], s),
    }
}

/// [`heard`] written into `ch` in place (no channel passed by value: smaller code on an
/// 8-bit chip): `ch` must come in as an empty channel (carrier [`NO_ID`](teachbots_brain::NO_ID),
/// zero strengths, no payload) and `hears` writes the target's strengths into it if the
/// receivers hear the target (as [`target_strengths_into`]); the number of channels, 0 or 1.
pub fn hear(
    ch: &mut IrChannel,
    hears: impl FnOnce(&mut [u32; 3]) -> bool,
    payload: Option<Payload>,
) -> usize {
    if hears(&mut ch.strength) {
        ch.carrier = cal::TARGET_CARRIER;
        ch.payload = payload.filter(|p| p.from == cal::TARGET_CARRIER);
    } else if let Some(p) = payload {
        ch.carrier = p.from;
        ch.payload = Some(p);
    } else {
        return 0;
    }
    1
}

/// The channel the brain hears: the target channel (if the receivers hear one) with the
/// payload decoded on its carrier, or a payload heard alone as a channel of zero strength
/// (which no locator places: the brain takes only its payload, a capture heard). The
/// receivers' filters pass one carrier, so a payload from another carrier than the target
/// channel's cannot have come through them and is dropped.
pub fn heard(target: Option<IrChannel>, payload: Option<Payload>) -> Option<IrChannel> {
    match (target, payload) {
        (Some(ch), Some(p)) if p.from == ch.carrier => Some(IrChannel {
            payload: Some(p),
            ..ch
        }),
        (Some(ch), _) => Some(ch),
        (None, Some(p)) => Some(IrChannel {
            carrier: p.from,
            strength: [0; 3],
            payload: Some(p),
        }),
        (None, None) => None,
    }
}

/// The three detectors' strengths for the brain's tone model: the brain fires a detector
/// whose strength passes `detect` and averages the three strengths for the distance. The
/// hardware gives each detector's decision and one averaged magnitude `m`, so `3·max(m, 1)`
/// is shared out over the detectors that fired (the first ones get the remainder): each fired
/// one gets at least 1, the others 0, and the average is `max(m, 1)` exactly. None when no
/// detector fired.
pub fn tone_strengths(fired: u8, m: u16) -> Option<[u32; 3]> {
    let mut s = [0; 3];
    tone_strengths_into(fired, m, &mut s).then_some(s)
}

/// [`tone_strengths`] written into `s`, which must come in as zeros (left so when no
/// detector fired); whether one fired.
pub fn tone_strengths_into(fired: u8, m: u16, s: &mut [u32; 3]) -> bool {
    let n = (fired & 7).count_ones();
    if n == 0 {
        return false;
    }
    let m = u32::from(m.max(1));
    // 3·m shared by n = 1, 2 or 3 detectors, without a division (an 8-bit chip has none).
    let (share, mut extra) = match n {
        1 => (3 * m, 0),
        2 => ((3 * m) >> 1, m & 1),
        _ => (m, 0),
    };
    for (i, v) in s.iter_mut().enumerate() {
        if fired & (1 << i) != 0 {
            *v = share + u32::from(extra > 0);
            extra = extra.saturating_sub(1);
        }
    }
    true
}

/// The brain's raw input (the four distances and the target channel, if any).
pub fn raw(r: &Readings, model: &SensorModel) -> Raw {
    let mut raw = Raw {
        distance: r.distance,
        ..Raw::default()
    };
    if let Some(ch) = target_channel(r, model) {
        // One channel in an empty frame always fits.
        let _ = raw.ir.push(ch);
    }
    raw
}

/// Debounced buttons: a bit changes only after it read the same in two consecutive samples
/// (32–64 ms; `cal::DEBOUNCE_STEPS` is 2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Debounce {
    stable: u8,
    last: u8,
}

const _: () = assert!(cal::DEBOUNCE_STEPS == 2);

impl Debounce {
    /// Released buttons.
    pub const fn new() -> Self {
        Self { stable: 0, last: 0 }
    }

    /// Feed one sample; the debounced state and the buttons that became pressed in it.
    pub fn feed(&mut self, sample: u8) -> (u8, u8) {
        let before = self.stable;
        // Where the sample agrees with the previous one, it is the new state.
        let agree = !(sample ^ self.last);
        self.stable = (self.stable & !agree) | (sample & agree);
        self.last = sample;
        (self.stable, self.stable & !before)
    }

    /// The debounced state.
    pub const fn state(&self) -> u8 {
        self.stable
    }
}

/// The teacher's action held on the remote: the first of right, left, forward, stop held.
pub fn held_action(buttons: u8) -> Option<FollowAction> {
    // The four action buttons are bits 0..=3 in the order of the actions' indices, so the
    // lowest one held is the action (8 trailing zeros, no button: no action).
    const _: () = assert!(button::RIGHT == 1 << FollowAction::TurnRight as u8);
    const _: () = assert!(button::LEFT == 1 << FollowAction::TurnLeft as u8);
    const _: () = assert!(button::FORWARD == 1 << FollowAction::Forward as u8);
    const _: () = assert!(button::STOP == 1 << FollowAction::Stop as u8);
    // Tested bit by bit: a bit test and a branch each on an 8-bit chip, against a count of
    // trailing zeros that compiles to a population count (44 B).
    let i = if buttons & button::RIGHT != 0 {
        0
    } else if buttons & button::LEFT != 0 {
        1
    } else if buttons & button::FORWARD != 0 {
        2
    } else if buttons & button::STOP != 0 {
        3
    } else {
        4
    };
    FollowAction::from_index(i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use teachbots_brain::{FollowAction, NO_ID};

    #[test]
    fn tone_strengths_average_to_the_magnitude() {
        for fired in 1..8_u8 {
            for m in [0_u16, 1, 2, 5, 100, 1023] {
                let s = tone_strengths(fired, m).unwrap();
                assert_eq!(
                    s.iter().sum::<u32>() / 3,
                    u32::from(m.max(1)),
                    "{fired} {m}"
                );
                for (i, v) in s.iter().enumerate() {
                    assert_eq!(*v > 0, fired & (1 << i) != 0, "{fired} {m}");
                }
            }
        }
        assert_eq!(tone_strengths(0, 500), None);
    }

    #[test]
    fn pair_channel_ignores_noise() {
        let model = SensorModel::Pair(cal::PAIR);
        let mut r = Readings {
            magnitude: [cal::PAIR_FLOOR - 1, 3],
            ..Readings::default()
        };
        assert_eq!(target_channel(&r, &model), None);
        r.magnitude = [900, cal::PAIR_FLOOR - 1];
        let ch = target_channel(&r, &model).unwrap();
        assert_eq!(
            (ch.carrier, ch.strength),
            (cal::TARGET_CARRIER, [900, 0, 0])
        );
        assert_eq!(raw(&r, &model).ir.channels(), &[ch]);
    }

    /// The in-place channel is the one `heard` gives, for every case of strengths and
    /// payload.
    #[test]
    fn hear_in_place_is_heard() {
        let mut rng = teachbots_brain::XorShift32::new(5);
        for model in [SensorModel::Pair(cal::PAIR), SensorModel::Tones(cal::TONES)] {
            for _ in 0..20_000 {
                let r = Readings {
                    magnitude: [rng.below(20) * 50, rng.below(12)],
                    tones: rng.below(8) as u8,
                    ..Readings::default()
                };
                let payload = (rng.below(3) > 0).then(|| Payload {
                    from: rng.below(8) as u8,
                    captive: rng.below(20) as u8,
                });
                let want = heard(target_channel(&r, &model), payload);
                let mut ch = IrChannel {
                    carrier: NO_ID,
                    strength: [0; 3],
                    payload: None,
                };
                let n = hear(&mut ch, |s| target_strengths_into(&r, &model, s), payload);
                assert_eq!(want, (n == 1).then_some(ch), "{r:?} {payload:?}");
            }
        }
    }

    #[test]
    fn debounce_needs_two_equal_samples() {
        let mut d = Debounce::default();
        assert_eq!(d.feed(button::LEARN), (0, 0));
        assert_eq!(d.feed(0), (0, 0), "a one-sample glitch is ignored");
        assert_eq!(d.feed(button::LEARN), (0, 0));
        assert_eq!(d.feed(button::LEARN), (button::LEARN, button::LEARN));
        assert_eq!(d.feed(button::LEARN), (button::LEARN, 0));
        assert_eq!(d.feed(0), (button::LEARN, 0));
        assert_eq!(d.feed(0), (0, 0));
    }

    #[test]
    fn the_first_held_button_is_the_advice() {
        assert_eq!(held_action(0), None);
        assert_eq!(
            held_action(button::STOP | button::LEFT),
            Some(FollowAction::TurnLeft)
        );
        assert_eq!(held_action(button::LEARN), None);
        // Every byte: the lowest action button held, as the count of trailing zeros gave it.
        for b in 0..=255_u8 {
            let by_zeros = FollowAction::from_index((b & 0x0F).trailing_zeros() as usize);
            assert_eq!(held_action(b), by_zeros, "{b:#04x}");
        }
    }
}
