//! The robot's end of the link protocol (`crates/link/PROTOCOL.md`), written for the 8 KiB
//! chip: one 90-byte buffer holds each request as it arrives, is decoded in place (COBS, then
//! the length byte and the CRC), and then holds the reply, written and COBS-encoded in place.
//!
//! It answers byte for byte as the codec's robot side (`teachbots_link::wire::Receiver::
//! push_request`, `Request::parse` and `Receiver::encode`) does: the same replies, the same
//! errors for intact frames that cannot be obeyed, the same silence for corrupt ones. The
//! host tests in `robot.rs` run both on the same byte streams and compare every reply.
//! What it leaves out is the codec's generality: no `Frame`, no `Message`, no error values
//! with offsets for corrupt frames (which get no reply), only the requests a robot takes.

use teachbots_brain::Q_MAX;
use teachbots_link::wire::{
    CRC16_INIT, ErrorCode, HEADER_LEN, MAX_COBS, MAX_PAYLOAD, TABLE_IMAGE_LEN,
    cobs_encode_in_place, crc16_update, ty,
};

/// An intact frame received: its type, sequence number and payload length (the payload is
/// read with [`Link::arg`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Incoming {
    /// Message type.
    pub ty: u8,
    /// Sequence number (the reply's).
    pub seq: u8,
    /// Payload bytes.
    pub len: u8,
}

/// The link's receive-and-reply buffer.
#[derive(Clone, Debug)]
pub struct Link {
    buf: [u8; MAX_COBS],
    len: u8,
    overflow: bool,
}

impl Default for Link {
    fn default() -> Self {
        Self::new()
    }
}

/// The CRC-16 of the link over `bytes`.
fn crc(bytes: &[u8]) -> u16 {
    bytes.iter().fold(CRC16_INIT, |c, &b| crc16_update(c, b))
}

/// The payload length of each request type and reply type (as `wire::payload_len`), None
/// for an unknown type.
pub fn payload_len(t: u8) -> Option<u8> {
    Some(match t {
        ty::HELLO | ty::SET_MODE => 1,
        ty::ADVISE => 3,
        ty::GET_STATE | ty::READ_TABLES => 0,
        ty::WRITE_TABLES | ty::TABLES => TABLE_IMAGE_LEN as u8,
        ty::ACK => 5,
        ty::HELLO_REPLY => 7,
        ty::STATE => 14,
        ty::ERROR => 2,
        _ => return None,
    })
}

/// The error a robot answers an intact frame with when its type or length is wrong (None:
/// both fit). The fields are checked by whoever obeys it.
pub fn check_type(f: &Incoming) -> Option<(ErrorCode, u8)> {
    match payload_len(f.ty) {
        None => Some((ErrorCode::UnknownType, f.ty)),
        Some(n) if n != f.len => Some((ErrorCode::BadLength, f.ty)),
        Some(_) => None,
    }
}

impl Link {
    /// An empty buffer.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_COBS],
            len: 0,
            overflow: false,
        }
    }

    /// Take a received byte; at the delimiter that ends an intact frame (its COBS, length
    /// byte and CRC good), the frame. Empty frames, runs longer than [`MAX_COBS`] and
    /// corrupt frames give None (no reply: the host retries). The buffer is empty again for
    /// the next frame either way; the frame's payload stays readable until the next byte.
    pub fn take(&mut self, byte: u8) -> Option<Incoming> {
        if byte != 0 {
            match self.buf.get_mut(usize::from(self.len)) {
                Some(slot) if !self.overflow => {
                    *slot = byte;
                    self.len = self.len.wrapping_add(1);
                }
                _ => self.overflow = true,
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        if overflow || len == 0 {
            return None;
        }
        let n = self.decode_in_place(usize::from(len))?;
        // type, seq, len, payload, crc (2).
        let body_len = n.checked_sub(2)?;
        let plen = body_len.checked_sub(HEADER_LEN)?;
        let (body, stored) = self.buf.get(..n)?.split_at_checked(body_len)?;
        let [t, seq, declared] = *body.get(..HEADER_LEN)? else {
            return None;
        };
        let [c0, c1] = *stored else {
            return None;
        };
        let plen = u8::try_from(plen).ok()?;
        if declared != plen || crc(body) != u16::from_be_bytes([c0, c1]) {
            return None;
        }
        Some(Incoming {
            ty: t,
            seq,
            len: plen,
        })
    }

    /// COBS-decode the first `len` bytes in place (`cobs_decode_in_place`'s result for
    /// bytes with no zero among them, as the receiver holds them: the one way such bytes
    /// fail is a block that runs past the end); the decoded length.
    fn decode_in_place(&mut self, len: usize) -> Option<usize> {
        let (mut at, mut out) = (0_usize, 0_usize);
        while at < len {
            let code = usize::from(*self.buf.get(at)?);
            let end = at.wrapping_add(code);
            if end > len {
                return None;
            }
            at = at.wrapping_add(1);
            // The write position never passes the read position.
            while at < end {
                let b = *self.buf.get(at)?;
                *self.buf.get_mut(out)? = b;
                (at, out) = (at.wrapping_add(1), out.wrapping_add(1));
            }
            if code != 0xFF && at < len {
                *self.buf.get_mut(out)? = 0;
                out = out.wrapping_add(1);
            }
        }
        Some(out)
    }

    /// Payload byte `i` of the frame just taken (0 past the buffer).
    pub fn arg(&self, i: usize) -> u8 {
        self.buf
            .get(HEADER_LEN.wrapping_add(i))
            .copied()
            .unwrap_or(0)
    }

    /// The offset of the first payload byte above [`Q_MAX`] among the first `n`, if any
    /// (a table write-in's check).
    pub fn first_above_q_max(&self, n: usize) -> Option<u8> {
        (0..n).find(|&i| self.arg(i) > Q_MAX).map(|i| i as u8)
    }

    /// Where a reply's payload goes: write it here (after reading what the frame taken
    /// holds: the two overlap), then [`send`](Self::send) it.
    pub fn payload_mut(&mut self) -> Option<&mut [u8; MAX_PAYLOAD]> {
        // Always there: the buffer holds a header, the largest payload and a CRC (the
        // lengths are constants, so no check is left in the code).
        let (_, rest) = self.buf.split_first_chunk_mut::<{ 1 + HEADER_LEN }>()?;
        rest.first_chunk_mut::<MAX_PAYLOAD>()
    }

    /// Finish a reply of type `t` and sequence number `seq` whose `len` payload bytes were
    /// written with [`payload_mut`](Self::payload_mut): the header and CRC around them, COBS
    /// in place; its bytes (to send between two delimiters).
    // Not kept out of line: one caller, and on the AVR a call costs its own prologue.
    pub fn send(&mut self, t: u8, seq: u8, len: u8) -> &[u8] {
        self.len = 0;
        self.overflow = false;
        // The raw frame at buf[1..]: type, seq, len, payload, CRC; then COBS in place.
        let len = len.min(MAX_PAYLOAD as u8);
        if let Some([_, a, b, c]) = self.buf.first_chunk_mut::<4>() {
            (*a, *b, *c) = (t, seq, len);
        }
        let end = usize::from(len).wrapping_add(1 + HEADER_LEN);
        let c = crc(self.buf.get(1..end).unwrap_or(&[]));
        if let Some([hi, lo]) = self.buf.get_mut(end..end.wrapping_add(2)) {
            [*hi, *lo] = c.to_be_bytes();
        }
        let n = cobs_encode_in_place(&mut self.buf, end.wrapping_add(1)).unwrap_or(0);
        self.buf.get(..n).unwrap_or(&[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teachbots_brain::XorShift32;
    use teachbots_link::wire::cobs_decode_in_place;

    /// The in-place decoder gives what the codec's does, on every run of non-zero bytes (a
    /// receiver holds no zero): the same bytes, or a failure for both.
    #[test]
    fn cobs_decoding_is_the_codecs() {
        let mut rng = XorShift32::new(99);
        for _ in 0..200_000 {
            let len = (rng.next_u32() % (MAX_COBS as u32 + 1)) as usize;
            let small = rng.next_u32().is_multiple_of(2);
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    let r = rng.next_u32();
                    if small {
                        1 + (r % 12) as u8
                    } else {
                        1 + (r % 255) as u8
                    }
                })
                .collect();
            let mut link = Link::new();
            link.buf[..len].copy_from_slice(&bytes);
            let mut want = bytes.clone();
            let w = cobs_decode_in_place(&mut want).ok();
            let got = link.decode_in_place(len);
            assert_eq!(got, w, "{bytes:02x?}");
            if let Some(n) = got {
                assert_eq!(link.buf[..n], want[..n]);
            }
        }
    }
}
