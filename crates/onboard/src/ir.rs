//! The IR payload: what the robot transmits and what it heard, in a mailbox in SRAM.
//!
//! Every robot transmits its payload (its own ID and its captive's, `teachbots_brain::Payload`)
//! on its carrier; a chaser that hears a captured target (captive = the target itself) or
//! another chaser's captive knows that target is taken, and a target that hears a chaser name
//! it as its captive stops. The robot program modulates nothing itself yet: it keeps a
//! mailbox, the symbol `TEACHBOTS_IR` (5 bytes, [`LEN`]), that a transmitter driver, a receiver
//! driver or a simulator harness reads and writes:
//!
//! | byte | written by | what |
//! |---|---|---|
//! | 0 [`TX_FROM`] | the program, after every control step | the payload to transmit: own ID |
//! | 1 [`TX_CAPTIVE`] | the program, after every control step | its captive's ID, `0xFF` none |
//! | 2 [`RX_FLAG`] | the receiver, then the program | 1: a payload was heard; the next control step takes it and writes 0 |
//! | 3 [`RX_FROM`] | the receiver | the sender's ID (= its carrier) |
//! | 4 [`RX_CAPTIVE`] | the receiver | the sender's captive, `0xFF` none |
//!
//! The receiver writes bytes 3 and 4 before it sets byte 2 (an interrupt or a simulator
//! between two instructions); the program reads them with interrupts off. One payload per
//! control step: the receivers' filters pass one carrier ([`crate::inputs::heard`] attaches it
//! to the target channel, or hands it to the brain alone).

use teachbots_brain::sense::MAX_ID;
use teachbots_brain::{NO_ID, Payload};

/// Bytes of the mailbox.
pub const LEN: usize = 5;
/// Offset of the transmitted payload's sender (own ID).
pub const TX_FROM: usize = 0;
/// Offset of the transmitted payload's captive.
pub const TX_CAPTIVE: usize = 1;
/// Offset of the "payload heard" flag.
pub const RX_FLAG: usize = 2;
/// Offset of the heard payload's sender.
pub const RX_FROM: usize = 3;
/// Offset of the heard payload's captive.
pub const RX_CAPTIVE: usize = 4;

/// The payload heard, if the flag is set and the IDs are valid (a sender ID up to 15, a
/// captive up to 15 or none): anything else is line noise and ignored.
pub fn heard(rx: [u8; 3]) -> Option<Payload> {
    let [flag, from, captive] = rx;
    (flag == 1 && from <= MAX_ID && (captive <= MAX_ID || captive == NO_ID))
        .then_some(Payload { from, captive })
}

/// The transmit bytes of a payload.
pub const fn tx(p: Payload) -> [u8; 2] {
    [p.from, p.captive]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heard_payloads_are_checked() {
        assert_eq!(
            heard([1, 5, 0]),
            Some(Payload {
                from: 5,
                captive: 0
            })
        );
        assert_eq!(heard([1, 0, NO_ID]), Some(Payload::plain(0)));
        assert_eq!(heard([0, 5, 0]), None, "no flag");
        assert_eq!(heard([1, 16, 0]), None, "no such sender");
        assert_eq!(heard([1, 5, 20]), None, "no such captive");
        assert_eq!(tx(Payload::plain(3)), [3, NO_ID]);
    }
}
