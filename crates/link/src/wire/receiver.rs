//! The receiving end of a serial line: bytes in, frames out (`PROTOCOL.md` §6).

use super::{
    DecodeError, Frame, MAX_COBS, Message, Reply, Request, cobs_decode_in_place,
    cobs_encode_in_place, request_from_raw, write_reply_raw,
};

/// Cuts the byte stream at the delimiters and decodes each frame; fixed memory
/// ([`MAX_COBS`] bytes), so a firmware can keep one per serial port.
///
/// Empty frames (two delimiters in a row) are skipped silently; a run longer than
/// [`MAX_COBS`] is discarded and reported once, as [`DecodeError::Oversized`], at its end.
#[derive(Clone, Debug)]
pub struct Receiver {
    buf: [u8; MAX_COBS],
    len: u8,
    overflow: bool,
    refused_seq: Option<u8>,
}

impl Default for Receiver {
    fn default() -> Self {
        Self::new()
    }
}

impl Receiver {
    /// An empty receiver.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_COBS],
            len: 0,
            overflow: false,
            refused_seq: None,
        }
    }

    /// Feed one byte; at a delimiter, the frame it ends (None for an empty one).
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, DecodeError>> {
        let mut f = Frame::new(0, Message::GetState);
        self.push_into(byte, &mut f).map(|r| r.map(|()| f))
    }

    /// [`push`](Self::push), decoding into `out` (it holds no meaningful frame after an
    /// error): `Some(Ok(()))` when a frame was decoded into it.
    pub fn push_into(&mut self, byte: u8, out: &mut Frame) -> Option<Result<(), DecodeError>> {
        let (raw, refused_seq) = match self.take(byte)? {
            Ok(taken) => taken,
            Err(e) => return Some(Err(e)),
        };
        let r = Frame::from_raw_into(raw, out);
        // Intact (its CRC matched) but refused: its seq can be trusted.
        *refused_seq = r.err().and_then(|e| e.reply()).and(raw.get(1).copied());
        Some(r)
    }

    /// Feed one byte; at a delimiter, the request it ends (None for an empty frame), read in
    /// place: a table write-in stays in the receiver's buffer until the next byte is pushed.
    /// This is a robot's receiver: reply types are refused as
    /// [`DecodeError::NotARequest`] (answer them as [`refused_seq`](Self::refused_seq)
    /// says), and no `Frame` is needed in RAM.
    pub fn push_request(&mut self, byte: u8) -> Option<Result<(u8, Request<'_>), DecodeError>> {
        let (raw, refused_seq) = match self.take(byte)? {
            Ok(taken) => taken,
            Err(e) => return Some(Err(e)),
        };
        let r = request_from_raw(raw);
        *refused_seq = match &r {
            Err(e) => e.reply().and(raw.get(1).copied()),
            Ok(_) => None,
        };
        Some(r)
    }

    /// Take a byte; at the end of a non-empty frame, its bytes before COBS (decoded in place:
    /// a firmware has no room for a second frame buffer, and the encoded bytes are not needed
    /// once decoded) and the refused sequence number to set. The receiver is empty again for
    /// the next frame either way.
    #[allow(clippy::type_complexity)]
    fn take(&mut self, byte: u8) -> Option<Result<(&[u8], &mut Option<u8>), DecodeError>> {
        if byte != 0 {
            if !self.overflow {
                match self.buf.get_mut(usize::from(self.len)) {
                    Some(slot) => {
                        *slot = byte;
                        self.len = self.len.saturating_add(1);
                    }
                    None => self.overflow = true,
                }
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        self.refused_seq = None;
        if overflow {
            return Some(Err(DecodeError::Oversized));
        }
        if len == 0 {
            return None;
        }
        let bytes = self.buf.get_mut(..usize::from(len)).unwrap_or(&mut []);
        Some(match cobs_decode_in_place(bytes) {
            Ok(n) => Ok((bytes.get(..n).unwrap_or(&[]), &mut self.refused_seq)),
            Err(e) => Err(e),
        })
    }

    /// Encode a reply into the receiver's own buffer and give its COBS bytes (the frame on
    /// the wire is `00`, these bytes, `00`). The buffer is free between frames, and the
    /// protocol has one reply per request, so a firmware can send its replies from here and
    /// keep no second frame-sized buffer: it must not push received bytes until the reply has
    /// gone out (they wait in the UART's own buffer or ring meanwhile).
    pub fn encode_reply(&mut self, frame: &Frame) -> &[u8] {
        self.len = 0;
        self.overflow = false;
        let n = frame.write_raw(self.buf.get_mut(1..).unwrap_or(&mut []));
        let cobs = cobs_encode_in_place(&mut self.buf, n).unwrap_or(0);
        self.buf.get(..cobs).unwrap_or(&[])
    }

    /// Encode a reply into the receiver's own buffer and give its COBS bytes, as
    /// [`encode_reply`](Self::encode_reply) does for a [`Frame`]: the same bytes as the
    /// frame of [`Reply::to_message`], from a reply that borrows its tables.
    pub fn encode(&mut self, seq: u8, reply: &Reply<'_>) -> &[u8] {
        self.len = 0;
        self.overflow = false;
        let n = write_reply_raw(self.buf.get_mut(1..).unwrap_or(&mut []), seq, reply);
        let cobs = cobs_encode_in_place(&mut self.buf, n).unwrap_or(0);
        self.buf.get(..cobs).unwrap_or(&[])
    }

    /// The sequence number of the last frame, if it arrived intact but was refused (a
    /// [`DecodeError`] with a [`reply`](DecodeError::reply)): the robot answers it with an
    /// error frame of that number.
    pub const fn refused_seq(&self) -> Option<u8> {
        self.refused_seq
    }

    /// Whether bytes of an unfinished frame are held.
    pub const fn busy(&self) -> bool {
        self.len > 0 || self.overflow
    }
}
