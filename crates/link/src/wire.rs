//! The bytes on the wire: frames ↔ checked messages (`core` only, no allocation, no panics).
//!
//! This is the half a firmware build links (smoltcp's `wire`): it turns a [`Frame`] into bytes
//! and bytes into a checked [`Frame`] or a small [`DecodeError`], and decides nothing. The
//! layout is specified in `PROTOCOL.md`; in short, on the wire a frame is
//!
//! ```text
//! 00 | COBS( type · seq · len · payload[len] · crc16_be ) | 00
//! ```
//!
//! * COBS, so that `00` only ever appears as a delimiter: a receiver that lost its place (line
//!   noise, a reset mid-frame) is back in step at the next `00`, with no escape sequences and
//!   no searching for a start byte that may also occur inside the data.
//! * A delimiter before *and* after each frame, so that garbage on the line before a frame is
//!   cut off by the frame's own leading `00` and never glued to it.
//! * CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) over
//!   `type · seq · len · payload`: all 1-, 2- and 3-bit errors of a frame are caught.
//! * Every length is fixed by the message type and checked, and every field's range is
//!   checked, so a decoded [`Frame`] is valid through and through.
//!
//! Decoding never panics on any input: the module denies indexing, unchecked arithmetic,
//! `unwrap` and `panic!` (clippy), and `checks/nostd` links it into a program whose panic
//! handler does not exist.
#![deny(
    clippy::indexing_slicing,
    clippy::arithmetic_side_effects,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented
)]

use core::fmt;

use teachbots_brain::{AvoidTable, Behaviour, FollowAction, FollowTable, Lights, Mode};
use teachbots_brain::{MotorCommand, QTable};

mod cobs;
mod payload;
mod receiver;
mod request;

use payload::{Writer, read_payload, write_payload, write_reply};

pub use cobs::{cobs_decode, cobs_decode_in_place, cobs_encode, cobs_encode_in_place};
pub use receiver::Receiver;
pub use request::{Reply, Request, TableBytes};

/// The protocol version this codec speaks (sent in [`Message::Hello`]).
pub const PROTOCOL_VERSION: u8 = 1;
/// Header bytes: type, sequence number, payload length.
pub const HEADER_LEN: usize = 3;
/// CRC bytes at the end of a frame.
pub const CRC_LEN: usize = 2;
/// The largest payload (a table image: 16×3 + 9×4 bytes).
pub const MAX_PAYLOAD: usize = TABLE_IMAGE_LEN;
/// The largest frame before COBS: header, payload, CRC.
pub const MAX_RAW: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// The largest COBS-encoded frame (one code byte per 254 data bytes; frames are shorter).
pub const MAX_COBS: usize = MAX_RAW + 1;
/// The largest frame on the wire, both delimiters included.
pub const MAX_WIRE: usize = MAX_COBS + 2;

/// The CRC of every frame: CRC-16/CCITT-FALSE (a.k.a. CRC-16/IBM-3740: poly 0x1021, init
/// 0xFFFF, no reflection, no final xor), bitwise.
///
/// Written out here rather than taken from the `crc` crate (which the tests check it
/// against): on a Harvard-machine microcontroller a lookup table, and even the crate's
/// algorithm descriptor that its code reads through a pointer, would be copied into SRAM
/// (the ATmega8535 has 512 B in all), and its generic code costs over half a kilobyte of
/// flash; at 9600 baud speed does not matter.
pub fn crc16(bytes: &[u8]) -> u16 {
    bytes.iter().fold(CRC16_INIT, |c, &b| crc16_update(c, b))
}

/// The CRC's initial value.
pub const CRC16_INIT: u16 = 0xFFFF;

/// The running CRC after one more byte (no final step: the running value is the CRC).
pub fn crc16_update(crc: u16, byte: u8) -> u16 {
    let mut c = crc ^ u16::from(byte).wrapping_shl(8);
    for _ in 0..8 {
        let top = c & 0x8000 != 0;
        c = c.wrapping_shl(1);
        if top {
            c ^= 0x1021;
        }
    }
    c
}

/// Bytes in a [`TableImage`].
pub const TABLE_IMAGE_LEN: usize = 16 * 3 + 9 * 4;
/// Bytes in a [`StateReport`].
pub const STATE_LEN: usize = 14;
/// Bytes in a [`RobotInfo`].
pub const INFO_LEN: usize = 7;

/// "No action" / "no robot" in a one-byte field.
pub const NONE: u8 = 0xFF;

/// Message type codes. Requests (host → robot) are below 0x80, replies have the top bit set.
pub mod ty {
    /// Hello: protocol version.
    pub const HELLO: u8 = 0x01;
    /// Set the mode.
    pub const SET_MODE: u8 = 0x02;
    /// Teacher advice.
    pub const ADVISE: u8 = 0x03;
    /// Ask for a state report.
    pub const GET_STATE: u8 = 0x04;
    /// Ask for the tables.
    pub const READ_TABLES: u8 = 0x05;
    /// Write the tables.
    pub const WRITE_TABLES: u8 = 0x06;
    /// The world jumped (a robot was picked up and set down elsewhere).
    pub const JUMPED: u8 = 0x07;
    /// Acknowledgement.
    pub const ACK: u8 = 0x80;
    /// Reply to hello.
    pub const HELLO_REPLY: u8 = 0x81;
    /// State and lights report.
    pub const STATE: u8 = 0x84;
    /// The tables.
    pub const TABLES: u8 = 0x85;
    /// Error.
    pub const ERROR: u8 = 0xFF;
}

/// Both Q-tables as they travel: avoid 16 × 3 then follow 9 × 4, state-major, each ≤ 240.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableImage {
    /// Avoidance rows.
    pub avoid: [[u8; 3]; 16],
    /// Follow rows.
    pub follow: [[u8; 4]; 9],
}

impl TableImage {
    /// All zero.
    pub const EMPTY: Self = Self {
        avoid: [[0; 3]; 16],
        follow: [[0; 4]; 9],
    };

    /// The image of two tables.
    pub fn of(avoid: &AvoidTable, follow: &FollowTable) -> Self {
        Self {
            avoid: *avoid.rows(),
            follow: *follow.rows(),
        }
    }

    /// The tables of the image.
    pub fn tables(&self) -> (AvoidTable, FollowTable) {
        (
            QTable::from_rows(self.avoid),
            QTable::from_rows(self.follow),
        )
    }
}

/// What a robot says about itself in [`Message::HelloReply`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RobotInfo {
    /// Its protocol version.
    pub version: u8,
    /// Its ID (= IR carrier).
    pub robot_id: u8,
    /// Its mode now.
    pub mode: Mode,
    /// Where its tables came from when it started.
    pub tables: TableSource,
}

/// Where a robot's tables came from when it started (hello-reply, payload offset 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum TableSource {
    /// Restored from its non-volatile memory (the record was intact).
    Restored = 0,
    /// Its non-volatile memory held no tables: it started with its built-in defaults.
    Blank = 1,
    /// Its non-volatile memory held a record of another version or with a bad CRC: it
    /// started with its built-in defaults (and keeps the bad record until it saves).
    Corrupt = 2,
    /// It keeps no tables across a reset (a robot with no non-volatile memory): the tables it
    /// was started with.
    NotStored = 3,
}

impl TableSource {
    /// The source of a byte.
    pub const fn from_u8(b: u8) -> Option<Self> {
        match b {
            0 => Some(Self::Restored),
            1 => Some(Self::Blank),
            2 => Some(Self::Corrupt),
            3 => Some(Self::NotStored),
            _ => None,
        }
    }

    /// Whether the robot fell back to its defaults because its stored tables were missing or
    /// damaged.
    pub const fn fell_back(self) -> bool {
        matches!(self, Self::Blank | Self::Corrupt)
    }

    /// A short description.
    pub const fn describe(self) -> &'static str {
        match self {
            Self::Restored => "tables restored from EEPROM",
            Self::Blank => "EEPROM blank: default tables loaded",
            Self::Corrupt => "EEPROM record corrupt (version or CRC): default tables loaded",
            Self::NotStored => "tables not stored across resets",
        }
    }
}

/// A state and lights report: what one control step did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateReport {
    /// The control step this report is of (counted from power-on, one per 32 ms).
    pub step: u32,
    /// Which tables learn.
    pub mode: Mode,
    /// The behaviour that drove the wheels.
    pub behaviour: Behaviour,
    /// Its state index (avoidance < 16, follow < 9).
    pub state: u8,
    /// Its action index (avoidance < 3, follow < 4).
    pub action: u8,
    /// Whether the action was the teacher's.
    pub advised: bool,
    /// The reward of the previous transition, if one was learned from.
    pub reward: Option<i8>,
    /// A target captured in this step.
    pub captured: Option<u8>,
    /// The light system.
    pub lights: Lights,
    /// Wheel speeds, −100..=100.
    pub motor: MotorCommand,
}

/// Error codes a robot sends back in [`Message::Error`] (for frames that arrived intact but
/// cannot be obeyed; corrupt frames are dropped without a reply and the host retries).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ErrorCode {
    /// Unknown message type (detail: the type).
    UnknownType = 1,
    /// Wrong payload length for the type (detail: the type).
    BadLength = 2,
    /// A field out of range (detail: its byte offset in the payload).
    BadValue = 3,
    /// Protocol version not spoken (detail: the robot's version).
    BadVersion = 4,
    /// A reply type sent to the robot (detail: the type).
    NotARequest = 5,
}

impl ErrorCode {
    /// The code of a byte.
    pub const fn from_u8(b: u8) -> Option<Self> {
        match b {
            1 => Some(Self::UnknownType),
            2 => Some(Self::BadLength),
            3 => Some(Self::BadValue),
            4 => Some(Self::BadVersion),
            5 => Some(Self::NotARequest),
            _ => None,
        }
    }

    /// A short description.
    pub const fn describe(self) -> &'static str {
        match self {
            Self::UnknownType => "unknown message type",
            Self::BadLength => "wrong payload length",
            Self::BadValue => "field out of range",
            Self::BadVersion => "protocol version not supported",
            Self::NotARequest => "not a request",
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// A message, checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Message {
    /// Host → robot: who are you? (the host's protocol version)
    Hello {
        /// The host's protocol version.
        version: u8,
    },
    /// Host → robot: learning or test mode.
    SetMode(Mode),
    /// Host → robot: the teacher's action (None withdraws advice).
    Advise {
        /// The action, or none.
        action: Option<FollowAction>,
        /// How long the advice holds in ms; 0 = until the next advice.
        hold_ms: u16,
    },
    /// Host → robot: send a state report.
    GetState,
    /// Host → robot: send both tables.
    ReadTables,
    /// Host → robot: replace both tables.
    WriteTables(TableImage),
    /// Host → robot: the world jumped (a robot was picked up and set down elsewhere), so the
    /// segment in progress ends unrewarded (`ChaserBrain::interrupt`): what a simulator tells
    /// a robot program it hosts when it moves something by hand, as it tells its own brains.
    Jumped,
    /// Robot → host: request `of` done, at control step `step`.
    Ack {
        /// The type of the request acknowledged.
        of: u8,
        /// The robot's control step when it was done.
        step: u32,
    },
    /// Robot → host: reply to hello.
    HelloReply(RobotInfo),
    /// Robot → host: the last control step.
    State(StateReport),
    /// Robot → host: both tables.
    Tables(TableImage),
    /// Robot → host: the request could not be obeyed.
    Error {
        /// What is wrong.
        code: ErrorCode,
        /// Which byte or type (see [`ErrorCode`]).
        detail: u8,
    },
}

impl Message {
    /// The type code.
    pub const fn ty(&self) -> u8 {
        match self {
            Self::Hello { .. } => ty::HELLO,
            Self::SetMode(_) => ty::SET_MODE,
            Self::Advise { .. } => ty::ADVISE,
            Self::GetState => ty::GET_STATE,
            Self::ReadTables => ty::READ_TABLES,
            Self::WriteTables(_) => ty::WRITE_TABLES,
            Self::Jumped => ty::JUMPED,
            Self::Ack { .. } => ty::ACK,
            Self::HelloReply(_) => ty::HELLO_REPLY,
            Self::State(_) => ty::STATE,
            Self::Tables(_) => ty::TABLES,
            Self::Error { .. } => ty::ERROR,
        }
    }

    /// Whether this is a request (host → robot).
    pub const fn is_request(&self) -> bool {
        self.ty() < 0x80
    }
}

/// The name of a message type, for errors and logs.
pub const fn type_name(t: u8) -> &'static str {
    match t {
        ty::HELLO => "hello",
        ty::SET_MODE => "set-mode",
        ty::ADVISE => "advise",
        ty::GET_STATE => "get-state",
        ty::READ_TABLES => "read-tables",
        ty::WRITE_TABLES => "write-tables",
        ty::JUMPED => "jumped",
        ty::ACK => "ack",
        ty::HELLO_REPLY => "hello-reply",
        ty::STATE => "state",
        ty::TABLES => "tables",
        ty::ERROR => "error",
        _ => "unknown",
    }
}

/// The payload length of each type, None for unknown types.
pub const fn payload_len(t: u8) -> Option<usize> {
    match t {
        ty::HELLO | ty::SET_MODE => Some(1),
        ty::ADVISE => Some(3),
        ty::GET_STATE | ty::READ_TABLES | ty::JUMPED => Some(0),
        ty::WRITE_TABLES | ty::TABLES => Some(TABLE_IMAGE_LEN),
        ty::ACK => Some(5),
        ty::HELLO_REPLY => Some(INFO_LEN),
        ty::STATE => Some(STATE_LEN),
        ty::ERROR => Some(2),
        _ => None,
    }
}

/// A message with its sequence number.
///
/// The host numbers its requests; the robot answers with the request's number, so a late or
/// duplicated reply is recognised and dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Sequence number.
    pub seq: u8,
    /// The message.
    pub msg: Message,
}

/// Why bytes did not decode into a [`Frame`]. Offsets are 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// More than [`MAX_COBS`] bytes between two delimiters (they were discarded).
    Oversized,
    /// The COBS encoding is broken at this byte of the encoded frame.
    Cobs {
        /// Byte offset in the encoded frame (after the leading delimiter).
        offset: u8,
    },
    /// The frame is shorter than a header and a CRC.
    Short {
        /// Its decoded length.
        len: u8,
    },
    /// The length byte disagrees with the bytes received.
    LengthField {
        /// What the length byte says.
        declared: u8,
        /// The payload bytes actually present.
        actual: u8,
    },
    /// The CRC does not match.
    Crc {
        /// The CRC of the bytes received.
        computed: u16,
        /// The CRC in the frame.
        received: u16,
    },
    /// Unknown message type.
    UnknownType {
        /// The type byte.
        ty: u8,
    },
    /// Wrong payload length for the type.
    PayloadLength {
        /// The type byte.
        ty: u8,
        /// The length of that type.
        expected: u8,
        /// The length received.
        found: u8,
    },
    /// A field out of range.
    Value {
        /// The type byte.
        ty: u8,
        /// Byte offset of the field in the payload.
        offset: u8,
        /// The byte found there.
        value: u8,
    },
    /// A reply type, refused undecoded: only a build without the `std` feature (a firmware,
    /// which only takes requests) gives this. A host build decodes replies.
    NotARequest {
        /// The type byte.
        ty: u8,
    },
}

impl DecodeError {
    /// The error code a robot answers with, for errors in frames that arrived intact (the CRC
    /// matched); None for corrupt frames, which are dropped without a reply.
    pub const fn reply(&self) -> Option<(ErrorCode, u8)> {
        match *self {
            Self::UnknownType { ty } => Some((ErrorCode::UnknownType, ty)),
            Self::PayloadLength { ty, .. } => Some((ErrorCode::BadLength, ty)),
            Self::Value { offset, .. } => Some((ErrorCode::BadValue, offset)),
            Self::NotARequest { ty } => Some((ErrorCode::NotARequest, ty)),
            _ => None,
        }
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Oversized => write!(f, "frame longer than {MAX_COBS} bytes"),
            Self::Cobs { offset } => write!(f, "broken COBS encoding at byte {offset}"),
            Self::Short { len } => write!(f, "frame of {len} bytes is shorter than 5"),
            Self::LengthField { declared, actual } => write!(
                f,
                "length byte (offset 2) says {declared} payload bytes, {actual} received"
            ),
            Self::Crc { computed, received } => write!(
                f,
                "CRC mismatch: frame says {received:#06x}, bytes give {computed:#06x}"
            ),
            Self::UnknownType { ty } => write!(f, "unknown message type {ty:#04x} (offset 0)"),
            Self::NotARequest { ty } => write!(f, "{} is a reply, not a request", type_name(ty)),
            Self::PayloadLength {
                ty,
                expected,
                found,
            } => write!(
                f,
                "{} payload must be {expected} bytes, not {found}",
                type_name(ty)
            ),
            Self::Value { ty, offset, value } => write!(
                f,
                "{} field at payload offset {offset} has bad value {value:#04x}",
                type_name(ty)
            ),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Frames

/// One encoded frame, ready to send: both delimiters included.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Encoded {
    buf: [u8; MAX_WIRE],
    len: u8,
}

impl Encoded {
    /// No bytes.
    pub const EMPTY: Self = Self {
        buf: [0; MAX_WIRE],
        len: 0,
    };

    /// The bytes to send.
    pub fn as_bytes(&self) -> &[u8] {
        self.buf.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

impl Frame {
    /// A frame.
    pub const fn new(seq: u8, msg: Message) -> Self {
        Self { seq, msg }
    }

    /// The frame before COBS: header, payload, CRC (big-endian); its length.
    pub fn to_raw(&self, raw: &mut [u8; MAX_RAW]) -> usize {
        self.write_raw(raw)
    }

    /// Write the raw frame at the start of `buf` (at least [`MAX_RAW`] bytes); its length.
    /// The payload goes straight to its place, so no other buffer is used.
    pub(crate) fn write_raw(&self, buf: &mut [u8]) -> usize {
        write_frame(buf, self.msg.ty(), self.seq, |w| {
            write_payload(&self.msg, w)
        })
    }

    /// The frame as sent on the wire: `00 COBS(raw) 00`.
    pub fn encode(&self) -> Encoded {
        let mut e = Encoded::EMPTY;
        self.encode_into(&mut e);
        e
    }

    /// Encode into `out`, replacing what it held, with no other buffer: the raw frame is
    /// written at offset 2 and COBS-encoded in place to offset 1 (what a firmware does with
    /// the one reply buffer it sends from).
    pub fn encode_into(&self, out: &mut Encoded) {
        out.buf = [0; MAX_WIRE];
        let n = out.buf.get_mut(2..).map_or(0, |b| self.write_raw(b));
        let cobs = out
            .buf
            .get_mut(1..MAX_WIRE.saturating_sub(1))
            .and_then(|b| cobs_encode_in_place(b, n))
            .unwrap_or(0);
        // buf[0] is the leading delimiter; buf[cobs + 1], just past the raw frame, the
        // closing one.
        let end = cobs.saturating_add(1);
        if let Some(b) = out.buf.get_mut(end) {
            *b = 0;
        }
        out.len = u8::try_from(end.saturating_add(1)).unwrap_or(0);
    }

    /// Decode a frame from its bytes before COBS.
    pub fn from_raw(raw: &[u8]) -> Result<Self, DecodeError> {
        let mut f = Self::new(0, Message::GetState);
        Self::from_raw_into(raw, &mut f).map(|()| f)
    }

    /// [`from_raw`](Self::from_raw) into `out` (which holds no meaningful frame after an
    /// error): a firmware keeps one frame in RAM and decodes into it, so no frame-sized value
    /// passes over its small stack.
    // Out of line: its locals stay in a small frame of their own (on the AVR, a frame over 63
    // bytes makes every access to it several instructions long).
    #[inline(never)]
    pub fn from_raw_into(raw: &[u8], out: &mut Self) -> Result<(), DecodeError> {
        let (t, seq, payload) = check_raw(raw)?;
        read_payload(t, payload, &mut out.msg)?;
        out.seq = seq;
        Ok(())
    }

    /// Decode a frame from its COBS bytes (between the delimiters).
    pub fn decode(cobs: &[u8]) -> Result<Self, DecodeError> {
        if cobs.len() > MAX_COBS {
            return Err(DecodeError::Oversized);
        }
        let mut raw = [0_u8; MAX_RAW];
        let n = cobs_decode(cobs, &mut raw)?;
        Self::from_raw(raw.get(..n).unwrap_or(&[]))
    }
}

/// Write a raw frame of type `t` at the start of `buf` (at least [`MAX_RAW`] bytes): the
/// payload written by `payload` straight into its place, the header, the CRC; its length.
fn write_frame(buf: &mut [u8], t: u8, seq: u8, payload: impl FnOnce(&mut Writer<'_>)) -> usize {
    let plen = match buf.get_mut(HEADER_LEN..) {
        Some(p) => {
            let mut w = Writer { buf: p, len: 0 };
            payload(&mut w);
            w.len
        }
        None => 0,
    };
    let mut w = Writer { buf, len: 0 };
    w.u8(t);
    w.u8(seq);
    w.u8(u8::try_from(plen).unwrap_or(u8::MAX));
    let body = HEADER_LEN.saturating_add(plen);
    let crc = crc16(w.buf.get(..body).unwrap_or(&[]));
    w.len = body;
    w.u16(crc);
    w.len
}

/// A reply's raw frame (see [`write_frame`]).
fn write_reply_raw(buf: &mut [u8], seq: u8, reply: &Reply<'_>) -> usize {
    write_frame(buf, reply.ty(), seq, |w| write_reply(reply, w))
}

/// The checks of a raw frame that come before its payload is read: the length byte, the
/// CRC, a known type and its payload length. The type, the sequence number and the payload.
fn check_raw(raw: &[u8]) -> Result<(u8, u8, &[u8]), DecodeError> {
    let short = DecodeError::Short {
        len: u8::try_from(raw.len()).unwrap_or(u8::MAX),
    };
    let body_len = raw.len().checked_sub(CRC_LEN).ok_or(short)?;
    let (body, crc) = raw.split_at_checked(body_len).ok_or(short)?;
    let (header, payload) = body.split_at_checked(HEADER_LEN).ok_or(short)?;
    let [t, seq, declared] = *header else {
        return Err(short);
    };
    let [c0, c1] = *crc else {
        return Err(short);
    };
    let actual = u8::try_from(payload.len()).unwrap_or(u8::MAX);
    if declared != actual {
        return Err(DecodeError::LengthField { declared, actual });
    }
    let received = u16::from_be_bytes([c0, c1]);
    let computed = crc16(body);
    if computed != received {
        return Err(DecodeError::Crc { computed, received });
    }
    let expected = payload_len(t).ok_or(DecodeError::UnknownType { ty: t })?;
    if payload.len() != expected {
        return Err(DecodeError::PayloadLength {
            ty: t,
            expected: u8::try_from(expected).unwrap_or(u8::MAX),
            found: actual,
        });
    }
    Ok((t, seq, payload))
}

/// [`check_raw`], then the request it holds.
fn request_from_raw(raw: &[u8]) -> Result<(u8, Request<'_>), DecodeError> {
    let (t, seq, payload) = check_raw(raw)?;
    Ok((seq, Request::parse(t, payload)?))
}
