//! The step report mailbox: what the brain decided in the latest control step, for a
//! debugger or the processor-in-the-loop harness to read.
//!
//! The wheels and lights are on pins and the IR payload is in its own mailbox
//! ([`crate::ir`]); what no pin shows — the mode, the behaviour, state and action, whether
//! the action was the teacher's, the reward and a capture — is the symbol `TEACHBOTS_REPORT`
//! ([`LEN`] bytes), written after every control step, together with where the brain keeps
//! its two tables (so that a harness reads them as they are, without the 9600-baud link):
//!
//! | byte | what |
//! |---|---|
//! | 0 | mode: bit 0 the avoidance table learns, bit 1 the follow table |
//! | 1 | behaviour: 0 avoid, 1 follow, 2 captured |
//! | 2, 3 | state, action |
//! | 4 | bit 0 advised, bit 1 a reward was given, bit 2 a target was captured, bit 3 the image senses the target with tone detectors (else the receiver pair) |
//! | 5 | the reward (`i8`), 0 when none |
//! | 6 | the target captured, `0xFF` none |
//! | 7, 8 | address of the avoidance table in SRAM (little-endian; 16 × 3 bytes, state-major) |
//! | 9, 10 | address of the follow table (9 × 4 bytes; a target's is all zero) |

use teachbots_brain::{Behaviour, Mode, NO_ID, Report};

/// Bytes of the mailbox.
pub const LEN: usize = 11;

/// The mailbox for a report, the mode and the tables' addresses.
pub fn encode(mode: Mode, r: &Report, avoid_at: u16, follow_at: u16) -> [u8; LEN] {
    let mut b = [0; LEN];
    encode_with(mode, r, avoid_at, follow_at, |i, v| {
        if let Some(x) = b.get_mut(i) {
            *x = v;
        }
    });
    b
}

/// [`encode`], byte `i` handed to `put(i, byte)` as it is made: the robot program writes
/// each straight into its mailbox (no 11-byte value built on the stack and copied).
#[inline(always)]
pub fn encode_with(
    mode: Mode,
    r: &Report,
    avoid_at: u16,
    follow_at: u16,
    mut put: impl FnMut(usize, u8),
) {
    let tones = matches!(crate::cal::MODEL, teachbots_brain::SensorModel::Tones(_));
    let [a0, a1] = avoid_at.to_le_bytes();
    let [f0, f1] = follow_at.to_le_bytes();
    put(
        0,
        u8::from(mode.learn_avoid) | u8::from(mode.learn_follow) << 1,
    );
    put(1, r.behaviour as u8);
    put(2, r.state);
    put(3, r.action);
    put(
        4,
        u8::from(r.advised)
            | u8::from(r.reward.is_some()) << 1
            | u8::from(r.captured.is_some()) << 2
            | u8::from(tones) << 3,
    );
    put(5, r.reward.unwrap_or(0) as u8);
    put(6, r.captured.unwrap_or(NO_ID));
    put(7, a0);
    put(8, a1);
    put(9, f0);
    put(10, f1);
}

/// A decoded mailbox.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decoded {
    /// Which tables learn.
    pub mode: Mode,
    /// The latest step's report.
    pub report: Report,
    /// Where the avoidance table is.
    pub avoid_at: u16,
    /// Where the follow table is.
    pub follow_at: u16,
    /// The image senses the target with tone detectors (else the receiver pair).
    pub tones: bool,
}

/// Decode a mailbox; None if a byte holds what [`encode`] never writes.
pub fn decode(b: &[u8; LEN]) -> Option<Decoded> {
    let behaviour = match b[1] {
        0 => Behaviour::Avoid,
        1 => Behaviour::Follow,
        2 => Behaviour::Captured,
        _ => return None,
    };
    if b[0] > 3 || b[4] > 15 {
        return None;
    }
    Some(Decoded {
        mode: Mode {
            learn_avoid: b[0] & 1 != 0,
            learn_follow: b[0] & 2 != 0,
        },
        report: Report {
            behaviour,
            state: b[2],
            action: b[3],
            advised: b[4] & 1 != 0,
            reward: (b[4] & 2 != 0).then_some(b[5] as i8),
            captured: (b[4] & 4 != 0).then_some(b[6]),
        },
        avoid_at: u16::from_le_bytes([b[7], b[8]]),
        follow_at: u16::from_le_bytes([b[9], b[10]]),
        tones: b[4] & 8 != 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_round_trips() {
        for (reward, captured) in [(None, None), (Some(-3), Some(4)), (Some(12), None)] {
            let r = Report {
                behaviour: Behaviour::Follow,
                state: 7,
                action: 2,
                advised: true,
                reward,
                captured,
            };
            let m = Mode {
                learn_avoid: false,
                learn_follow: true,
            };
            let d = decode(&encode(m, &r, 0x0123, 0x0456)).unwrap();
            assert_eq!(
                (d.mode, d.report, d.avoid_at, d.follow_at),
                (m, r, 0x0123, 0x0456)
            );
        }
        let mut bad = encode(Mode::TEST, &Report::default_for_test(), 0, 0);
        bad[1] = 9;
        assert_eq!(decode(&bad), None);
    }

    trait ForTest {
        fn default_for_test() -> Self;
    }
    impl ForTest for Report {
        fn default_for_test() -> Self {
            Report {
                behaviour: Behaviour::Avoid,
                state: 0,
                action: 0,
                advised: false,
                reward: None,
                captured: None,
            }
        }
    }
}
