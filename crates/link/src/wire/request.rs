//! Requests read where they lie and replies written from where their data lies: the robot's
//! side of the protocol without a [`Message`] in RAM.
//!
//! A [`Message`] is as large as its largest variant (a table image: 85 bytes), so a firmware
//! that decodes each request into one, or builds a reply as one, keeps 86 bytes of SRAM for
//! it or passes them over its stack; the paper's ATmega8535 has 512 bytes in all. Here a
//! [`Request`] borrows its payload from the receiver's buffer (a table write-in is applied
//! from there, checked), and a [`Reply`] borrows the tables it sends from the brain; the
//! reply is encoded into the receiver's buffer ([`Receiver::encode`](super::Receiver::encode)).
//! The bytes are those of the same [`Message`], decoded with the same checks and errors: the
//! host's [`Frame::from_raw`](super::Frame::from_raw) decodes requests through
//! [`Request::parse`].

use teachbots_brain::{FollowAction, Mode, Q_MAX};

use super::{
    DecodeError, ErrorCode, Message, NONE, RobotInfo, StateReport, TABLE_IMAGE_LEN, TableImage, ty,
};

/// A request, checked, its table image (if any) left in the frame's bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Request<'a> {
    /// Who are you? (the host's protocol version)
    Hello {
        /// The host's protocol version.
        version: u8,
    },
    /// Learning or test mode.
    SetMode(Mode),
    /// The teacher's action (None withdraws advice).
    Advise {
        /// The action, or none.
        action: Option<FollowAction>,
        /// How long the advice holds in ms; 0 = until the next advice.
        hold_ms: u16,
    },
    /// Send a state report.
    GetState,
    /// Send both tables.
    ReadTables,
    /// Replace both tables.
    WriteTables(TableBytes<'a>),
    /// The world jumped: end the segment in progress unrewarded.
    Jumped,
}

/// A table image in wire order (avoid 16 × 3, then follow 9 × 4), checked: exactly
/// [`TABLE_IMAGE_LEN`] bytes, each at most [`Q_MAX`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableBytes<'a>(&'a [u8]);

impl<'a> TableBytes<'a> {
    /// Check an image's bytes: a wrong length is [`DecodeError::PayloadLength`], a value above
    /// [`Q_MAX`] a [`DecodeError::Value`] at the first such byte (`ty` names the message).
    pub fn check(ty: u8, bytes: &'a [u8]) -> Result<Self, DecodeError> {
        if bytes.len() != TABLE_IMAGE_LEN {
            return Err(DecodeError::PayloadLength {
                ty,
                expected: TABLE_IMAGE_LEN as u8,
                found: u8::try_from(bytes.len()).unwrap_or(u8::MAX),
            });
        }
        match bytes.iter().position(|&b| b > Q_MAX) {
            Some(at) => Err(DecodeError::Value {
                ty,
                offset: u8::try_from(at).unwrap_or(u8::MAX),
                value: bytes.get(at).copied().unwrap_or(0),
            }),
            None => Ok(Self(bytes)),
        }
    }

    /// The 84 bytes.
    pub const fn bytes(&self) -> &'a [u8] {
        self.0
    }

    /// Byte `i` in wire order (0 past the end).
    pub fn get(&self, i: usize) -> u8 {
        self.0.get(i).copied().unwrap_or(0)
    }

    /// The image as a value.
    pub fn image(&self) -> TableImage {
        let mut img = TableImage::EMPTY;
        self.copy_into(&mut img);
        img
    }

    /// Copy the bytes into `img`.
    pub fn copy_into(&self, img: &mut TableImage) {
        let (a, f) = (img.avoid.as_flattened_mut(), img.follow.as_flattened_mut());
        for (v, &b) in a.iter_mut().chain(f.iter_mut()).zip(self.0) {
            *v = b;
        }
    }
}

/// The bytes of one payload, read in order (its length was checked against the type).
struct Bytes<'a> {
    ty: u8,
    bytes: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn next(&mut self) -> (usize, u8) {
        let at = self.at;
        self.at = at.saturating_add(1);
        (at, self.bytes.get(at).copied().unwrap_or(0))
    }
    fn bad(&self, offset: usize, value: u8) -> DecodeError {
        DecodeError::Value {
            ty: self.ty,
            offset: u8::try_from(offset).unwrap_or(u8::MAX),
            value,
        }
    }
}

impl<'a> Request<'a> {
    /// The request of type `t` from its payload, whose length the frame's checks matched to
    /// the type; every field's range is checked. A reply type is
    /// [`DecodeError::NotARequest`], an unknown one [`DecodeError::UnknownType`].
    // Out of line: its locals stay in a small frame of their own (on the AVR, a frame over 63
    // bytes makes every access to it several instructions long).
    #[inline(never)]
    pub fn parse(t: u8, payload: &'a [u8]) -> Result<Self, DecodeError> {
        let mut r = Bytes {
            ty: t,
            bytes: payload,
            at: 0,
        };
        Ok(match t {
            ty::HELLO => Self::Hello {
                version: r.next().1,
            },
            ty::SET_MODE => {
                let (at, m) = r.next();
                if m > 0b11 {
                    return Err(r.bad(at, m));
                }
                Self::SetMode(Mode {
                    learn_avoid: m & 1 != 0,
                    learn_follow: m & 2 != 0,
                })
            }
            ty::ADVISE => {
                let (at, a) = r.next();
                let action = match a {
                    NONE => None,
                    _ => Some(FollowAction::from_index(usize::from(a)).ok_or(r.bad(at, a))?),
                };
                let hold_ms = u16::from_be_bytes([r.next().1, r.next().1]);
                Self::Advise { action, hold_ms }
            }
            ty::GET_STATE => Self::GetState,
            ty::READ_TABLES => Self::ReadTables,
            ty::WRITE_TABLES => Self::WriteTables(TableBytes::check(t, payload)?),
            ty::JUMPED => Self::Jumped,
            ty::ACK | ty::HELLO_REPLY | ty::STATE | ty::TABLES | ty::ERROR => {
                return Err(DecodeError::NotARequest { ty: t });
            }
            _ => return Err(DecodeError::UnknownType { ty: t }),
        })
    }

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
        }
    }

    /// Write the same request as a [`Message`] into `out` (a table image is copied into
    /// its place, not passed by value).
    pub fn write_message(&self, out: &mut Message) {
        *out = match *self {
            Self::Hello { version } => Message::Hello { version },
            Self::SetMode(m) => Message::SetMode(m),
            Self::Advise { action, hold_ms } => Message::Advise { action, hold_ms },
            Self::GetState => Message::GetState,
            Self::ReadTables => Message::ReadTables,
            Self::Jumped => Message::Jumped,
            Self::WriteTables(t) => {
                *out = Message::WriteTables(TableImage::EMPTY);
                if let Message::WriteTables(img) = out {
                    t.copy_into(img);
                }
                return;
            }
        }
    }
}

/// A reply, its tables (if any) borrowed from where they are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reply<'a> {
    /// Request `of` done, at control step `step`.
    Ack {
        /// The type of the request acknowledged.
        of: u8,
        /// The robot's control step when it was done.
        step: u32,
    },
    /// Reply to hello.
    HelloReply(RobotInfo),
    /// The last control step.
    State(StateReport),
    /// Both tables.
    Tables {
        /// Avoidance rows.
        avoid: &'a [[u8; 3]; 16],
        /// Follow rows.
        follow: &'a [[u8; 4]; 9],
    },
    /// The request could not be obeyed.
    Error {
        /// What is wrong.
        code: ErrorCode,
        /// Which byte or type (see [`ErrorCode`]).
        detail: u8,
    },
}

impl<'a> Reply<'a> {
    /// The reply a message is, borrowing its tables; None for a request.
    pub fn of(msg: &'a Message) -> Option<Self> {
        Some(match msg {
            Message::Ack { of, step } => Self::Ack {
                of: *of,
                step: *step,
            },
            Message::HelloReply(i) => Self::HelloReply(*i),
            Message::State(s) => Self::State(*s),
            Message::Tables(img) => Self::Tables {
                avoid: &img.avoid,
                follow: &img.follow,
            },
            Message::Error { code, detail } => Self::Error {
                code: *code,
                detail: *detail,
            },
            _ => return None,
        })
    }

    /// The type code.
    pub const fn ty(&self) -> u8 {
        match self {
            Self::Ack { .. } => ty::ACK,
            Self::HelloReply(_) => ty::HELLO_REPLY,
            Self::State(_) => ty::STATE,
            Self::Tables { .. } => ty::TABLES,
            Self::Error { .. } => ty::ERROR,
        }
    }

    /// The same reply as a [`Message`].
    pub fn to_message(&self) -> Message {
        match *self {
            Self::Ack { of, step } => Message::Ack { of, step },
            Self::HelloReply(i) => Message::HelloReply(i),
            Self::State(s) => Message::State(s),
            Self::Tables { avoid, follow } => Message::Tables(TableImage {
                avoid: *avoid,
                follow: *follow,
            }),
            Self::Error { code, detail } => Message::Error { code, detail },
        }
    }
}
