//! The robot's end of the link protocol (`crates/link/PROTOCOL.md`), written for the 8 KiB
//! chip: one 90-byte buffer holds each request as it arrives, is decoded in place (COBS, then
//! the length byte and the CRC), and then holds the reply, written and COBS-encoded in place.
//!
//! It answers byte for byte as the codec's robot side (`teachbots_link::wire::Receiver::
//! push_request`, `Request::parse` and `Receiver::encode`) does: the same replies, the same
//! errors for intact frames that cannot be obeyed, the same silence for corrupt ones. The
//! host tests in `robot/tests.rs` run both on the same byte streams and compare every reply.
//! What it leaves out is the codec's generality: no `Frame`, no `Message`, no error values
//! with offsets for corrupt frames (which get no reply), only the requests a robot takes.

use teachbots_brain::Q_MAX;
use teachbots_link::wire::{
    CRC16_INIT, ErrorCode, HEADER_LEN, MAX_COBS, MAX_PAYLOAD, TABLE_IMAGE_LEN, ty,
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
///
/// A frame is decoded as its bytes arrive: COBS undone and the CRC run one byte at a time,
/// so the delimiter that ends it leaves only the checks of its length and CRC to do (and
/// the answer): a control step that coincides with the end of a long frame stays short.
#[derive(Clone, Debug)]
pub struct Link {
    /// The decoded bytes (at most as many as were received).
    buf: [u8; MAX_COBS],
    /// Encoded bytes received since the last delimiter.
    len: u8,
    /// Decoded bytes in `buf`.
    out: u8,
    /// Data bytes still to come in the current COBS block (0: the next byte is a code).
    block_left: u8,
    /// The current block's code (0 before the first).
    code: u8,
    /// The CRC of the decoded bytes so far, XOR its initial value (so that an empty link is
    /// all zero and lives in `.bss`, not in flash-initialised `.data`).
    crc: u16,
    overflow: bool,
}

impl Default for Link {
    fn default() -> Self {
        Self::new()
    }
}

/// The CRC-16 of the link over `bytes` (0 over a message and its big-endian CRC).
pub fn crc(bytes: &[u8]) -> u16 {
    // One out-of-line copy of the update for every CRC of the program (a call per byte, about
    // 10 cycles: some 900 over a table reply, the longest piece of work a request adds to a
    // control step; measured against the 2 ms bar by `scripts/firmware report`).
    bytes.iter().fold(CRC16_INIT, |c, &b| crc16_update(c, b))
}

/// The link's CRC-16 (poly `0x1021`, no reflection: `teachbots_link::wire::crc16_update`)
/// after one more byte, a byte at a time instead of a bit at a time: the same values (tested
/// against the codec's on every CRC and byte), about a quarter of the cycles on an 8-bit
/// chip, so that checking and answering a whole table frame fits in a control step's 2 ms.
///
/// With `x = (crc >> 8) ^ byte` and then `x ^= x >> 4`, the eight shifts of the bitwise
/// form come to `(crc << 8) ^ (x << 12) ^ (x << 5) ^ x`.
// Out of line: the link's receiver, its replies and the EEPROM records share one copy.
#[inline(never)]
pub fn crc16_update(crc: u16, byte: u8) -> u16 {
    update(crc, byte)
}

#[inline(always)]
fn update(crc: u16, byte: u8) -> u16 {
    let mut x = (crc >> 8) as u8 ^ byte;
    x ^= x >> 4;
    let x = u16::from(x);
    (crc << 8) ^ (x << 12) ^ (x << 5) ^ x
}

/// The offset of the first byte above [`Q_MAX`] in `bytes`, if any: a table image's check,
/// one copy for the write-ins and the EEPROM records.
#[inline(never)]
pub fn first_above_q_max(bytes: &[u8]) -> Option<usize> {
    bytes.iter().position(|&v| v > Q_MAX)
}

/// The payload length of each request type and reply type (as `wire::payload_len`), None
/// for an unknown type.
pub fn payload_len(t: u8) -> Option<u8> {
    Some(match t {
        ty::HELLO | ty::SET_MODE => 1,
        ty::ADVISE => 3,
        ty::GET_STATE | ty::READ_TABLES | ty::JUMPED => 0,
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
            out: 0,
            block_left: 0,
            code: 0,
            crc: 0,
            overflow: false,
        }
    }

    /// Take a received byte; at the delimiter that ends an intact frame (its COBS, length
    /// byte and CRC good), the frame. Empty frames, runs longer than [`MAX_COBS`] and
    /// corrupt frames give None (no reply: the host retries). The buffer is empty again for
    /// the next frame either way; the frame's payload stays readable until the next byte.
    pub fn take(&mut self, byte: u8) -> Option<Incoming> {
        if byte != 0 {
            if self.len < MAX_COBS as u8 {
                self.len = self.len.wrapping_add(1);
                self.decode(byte);
            } else {
                self.overflow = true;
            }
            return None;
        }
        let (len, n, left, crc) = (self.len, self.out, self.block_left, self.crc);
        self.restart();
        // Nothing, too long, or the last block cut short (COBS broken): no frame.
        if self.overflow || len == 0 || left != 0 {
            self.overflow = false;
            return None;
        }
        // type, seq, len, payload, crc (2). The CRC of the bytes and their CRC (big-endian)
        // is 0 exactly when the CRC matches (this CRC has no final XOR); `crc` holds it XOR
        // the initial value.
        let plen = n.checked_sub(2 + HEADER_LEN as u8)?;
        let [t, seq, declared] = *self.buf.first_chunk::<HEADER_LEN>()?;
        if declared != plen || crc != CRC16_INIT {
            return None;
        }
        Some(Incoming {
            ty: t,
            seq,
            len: plen,
        })
    }

    /// Undo COBS on one encoded byte: a code byte starts a block (and, after a block of
    /// fewer than 254 bytes, stands for the zero that ended it); a data byte is kept.
    fn decode(&mut self, byte: u8) {
        if self.block_left == 0 {
            if self.code != 0 && self.code != 0xFF {
                self.keep(0);
            }
            self.code = byte;
            self.block_left = byte.wrapping_sub(1);
        } else {
            self.block_left = self.block_left.wrapping_sub(1);
            self.keep(byte);
        }
    }

    fn keep(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(usize::from(self.out)) {
            *slot = b;
            self.out = self.out.wrapping_add(1);
        }
        self.crc = crc16_update(self.crc ^ CRC16_INIT, b) ^ CRC16_INIT;
    }

    /// Ready for the next frame (the bytes decoded stay readable).
    fn restart(&mut self) {
        self.len = 0;
        self.out = 0;
        self.block_left = 0;
        self.code = 0;
        self.crc = 0;
    }

    /// COBS-encode the raw frame in `buf[1..=n]` in place into `buf[..=n]`, as
    /// `cobs_encode_in_place` does (frames are shorter than 254 bytes, so every byte stays
    /// where it is and only the code bytes are written, each where a zero was, or at 0); the
    /// encoded length `n + 1` (0 if `n` does not fit).
    fn encode_in_place(&mut self, n: usize) -> usize {
        let Some(data) = self.buf.get_mut(..=n) else {
            return 0;
        };
        let mut code_at = 0_usize;
        let mut code = 1_u8;
        for at in 1..data.len() {
            let b = data.get(at).copied().unwrap_or(1);
            if b == 0 {
                if let Some(c) = data.get_mut(code_at) {
                    *c = code;
                }
                (code_at, code) = (at, 1);
            } else {
                code = code.wrapping_add(1);
            }
        }
        if let Some(c) = data.get_mut(code_at) {
            *c = code;
        }
        data.len()
    }

    /// Payload byte `i` of the frame just taken (0 past the buffer).
    pub fn arg(&self, i: usize) -> u8 {
        self.buf
            .get(HEADER_LEN.wrapping_add(i))
            .copied()
            .unwrap_or(0)
    }

    /// The whole buffer, as scratch space before any frame arrives (the robot checks its
    /// EEPROM records in it at power-on).
    pub fn scratch(&mut self) -> &mut [u8] {
        &mut self.buf
    }

    /// Write payload bytes `0..n` as `value(i)` (where [`arg`](Self::arg) reads them), e.g. a
    /// table image read from EEPROM at power-on, before any frame arrives.
    pub fn fill_args(&mut self, n: usize, mut value: impl FnMut(usize) -> u8) {
        let args = self.buf.get_mut(HEADER_LEN..).unwrap_or(&mut []);
        for (i, b) in args.iter_mut().take(n).enumerate() {
            *b = value(i);
        }
    }

    /// The offset of the first payload byte above [`Q_MAX`] among the first `n`, if any
    /// (a table write-in's check).
    pub fn first_above_q_max(&self, n: usize) -> Option<u8> {
        // Past the buffer `arg` reads 0, which is never above Q_MAX.
        let args = self.buf.get(HEADER_LEN..).unwrap_or(&[]);
        first_above_q_max(args.get(..n).unwrap_or(args)).map(|i| i as u8)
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
        self.restart();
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
        let n = self.encode_in_place(end.wrapping_add(1));
        self.buf.get(..n).unwrap_or(&[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teachbots_brain::XorShift32;
    use teachbots_link::wire::{cobs_decode_in_place, cobs_encode_in_place};

    /// The in-place encoder gives what the codec's does, on frames of every length with
    /// zeros anywhere.
    #[test]
    fn cobs_encoding_is_the_codecs() {
        let mut rng = XorShift32::new(7);
        for _ in 0..100_000 {
            let n = (rng.next_u32() % MAX_COBS as u32) as usize;
            let mut link = Link::new();
            for b in link.buf[1..=n].iter_mut() {
                let r = rng.next_u32();
                *b = if r.is_multiple_of(4) {
                    0
                } else {
                    (r >> 8) as u8
                };
            }
            let mut want = link.buf;
            let w = cobs_encode_in_place(&mut want, n);
            let got = link.encode_in_place(n);
            assert_eq!(Some(got), w);
            assert_eq!(link.buf[..got], want[..got]);
        }
    }

    /// The byte-wise CRC is the codec's bitwise one, for every CRC value and every byte.
    #[test]
    fn the_crc_is_the_codecs() {
        for crc in 0..=u16::MAX {
            for b in 0..=u8::MAX {
                assert_eq!(
                    crc16_update(crc, b),
                    teachbots_link::wire::crc16_update(crc, b),
                    "{crc:#06x} {b:#04x}"
                );
            }
        }
    }

    /// The decoder gives what the codec's does on every run of non-zero bytes (a receiver
    /// sees no zero inside a frame): the same bytes, or a failure for both.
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
            for &b in &bytes {
                link.len += 1;
                link.decode(b);
            }
            let got = (link.block_left == 0).then(|| link.buf[..usize::from(link.out)].to_vec());
            let mut want = bytes.clone();
            let w = cobs_decode_in_place(&mut want)
                .ok()
                .map(|n| want[..n].to_vec());
            assert_eq!(got, w, "{bytes:02x?}");
        }
    }
}
