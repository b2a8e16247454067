//! The host side: requests and replies over any `Read + Write` transport.
//!
//! The host speaks first and the robot only answers, so the robot never fills a line nobody
//! reads. Each request carries a fresh sequence number; a reply counts only if it carries the
//! same number and is a reply type, so stale and duplicated replies are dropped. A request
//! with no valid reply within [`Client::timeout`] is sent again (every request is idempotent:
//! setting a mode, an advice or the tables twice is the same as once), up to
//! [`Client::attempts`] times. Bytes that do not decode are counted in [`Stats`] and the
//! receiver is back in step at the next delimiter.

use std::collections::VecDeque;
use std::io::{self, ErrorKind, Read, Write};
use std::time::{Duration, Instant};

use teachbots_brain::{FollowAction, Mode};

use crate::wire::{
    DecodeError, ErrorCode, Frame, Message, PROTOCOL_VERSION, Receiver, RobotInfo, StateReport,
    TableImage, type_name,
};

/// What went wrong with a request.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The transport failed.
    #[error("{request}: i/o error")]
    Io {
        /// The request.
        request: &'static str,
        /// The cause.
        source: io::Error,
    },
    /// No valid reply came.
    #[error(
        "{request}: no valid reply after {attempts} attempt(s) of {timeout_ms} ms{}",
        last_bad.map(|e| format!(" (last bad frame: {e})")).unwrap_or_default()
    )]
    Timeout {
        /// The request.
        request: &'static str,
        /// How many times it was sent.
        attempts: u8,
        /// The wait for each.
        timeout_ms: u64,
        /// The last frame that did not decode, if any.
        last_bad: Option<DecodeError>,
    },
    /// The robot refused the request.
    #[error("{request}: robot answered error {}: {code} (detail {detail:#04x})", *code as u8)]
    Robot {
        /// The request.
        request: &'static str,
        /// Its code.
        code: ErrorCode,
        /// Its detail byte.
        detail: u8,
    },
    /// A valid reply of the wrong kind.
    #[error("{request}: unexpected reply `{got}`")]
    Unexpected {
        /// The request.
        request: &'static str,
        /// The reply's type.
        got: &'static str,
    },
    /// The robot speaks another protocol version.
    #[error("hello: robot speaks protocol version {robot}, this host speaks {PROTOCOL_VERSION}")]
    Version {
        /// The robot's version.
        robot: u8,
    },
}

/// Counters of what the client saw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Requests sent (retries included).
    pub sent: u32,
    /// Retries.
    pub retries: u32,
    /// Valid replies taken.
    pub replies: u32,
    /// Valid frames dropped (wrong sequence number, or a request type).
    pub stale: u32,
    /// Frames that did not decode.
    pub bad_frames: u32,
    /// The last decode error.
    pub last_bad: Option<DecodeError>,
}

/// A host client.
#[derive(Debug)]
pub struct Client<T> {
    port: T,
    rx: Receiver,
    inbox: VecDeque<u8>,
    seq: u8,
    /// How long to wait for each reply.
    pub timeout: Duration,
    /// How many times to send a request (≥ 1).
    pub attempts: u8,
    stats: Stats,
}

/// Whether an I/O error only means "nothing to read yet".
fn is_quiet(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
    )
}

impl<T: Read + Write> Client<T> {
    /// A client on a transport whose reads return within a few milliseconds when there is
    /// nothing to read (a serial port with a short timeout, a non-blocking stream).
    pub fn new(port: T) -> Self {
        Self {
            port,
            rx: Receiver::new(),
            inbox: VecDeque::new(),
            seq: 0,
            timeout: Duration::from_millis(250),
            attempts: 4,
            stats: Stats::default(),
        }
    }

    /// What the client saw so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The transport.
    pub fn port_mut(&mut self) -> &mut T {
        &mut self.port
    }

    /// Send a request and wait for its reply (retrying); a robot's error reply is an error.
    pub fn request(&mut self, msg: Message) -> Result<Message, LinkError> {
        let request = type_name(msg.ty());
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        let bytes = Frame::new(seq, msg).encode();
        let attempts = self.attempts.max(1);
        let mut last_bad = None;
        for attempt in 0..attempts {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            self.stats.sent += 1;
            self.port
                .write_all(bytes.as_bytes())
                .and_then(|()| self.port.flush())
                .map_err(|source| LinkError::Io { request, source })?;
            let deadline = Instant::now() + self.timeout;
            while let Some(r) = self.next_frame(deadline, request)? {
                match r {
                    Ok(f) if f.seq == seq && !f.msg.is_request() => {
                        self.stats.replies += 1;
                        return match f.msg {
                            Message::Error { code, detail } => Err(LinkError::Robot {
                                request,
                                code,
                                detail,
                            }),
                            m => Ok(m),
                        };
                    }
                    Ok(_) => self.stats.stale += 1,
                    Err(e) => {
                        self.stats.bad_frames += 1;
                        self.stats.last_bad = Some(e);
                        last_bad = Some(e);
                    }
                }
            }
        }
        Err(LinkError::Timeout {
            request,
            attempts,
            timeout_ms: self.timeout.as_millis() as u64,
            last_bad,
        })
    }

    /// The next frame (or decode error) before the deadline; None at the deadline.
    fn next_frame(
        &mut self,
        deadline: Instant,
        request: &'static str,
    ) -> Result<Option<Result<Frame, DecodeError>>, LinkError> {
        let mut buf = [0_u8; 128];
        loop {
            while let Some(b) = self.inbox.pop_front() {
                if let Some(r) = self.rx.push(b) {
                    return Ok(Some(r));
                }
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            match self.port.read(&mut buf) {
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
                Ok(n) => self.inbox.extend(buf.iter().take(n)),
                Err(e) if is_quiet(&e) => {}
                Err(source) => return Err(LinkError::Io { request, source }),
            }
        }
    }

    fn ack(&mut self, msg: Message) -> Result<u32, LinkError> {
        let t = msg.ty();
        match self.request(msg)? {
            Message::Ack { of, step } if of == t => Ok(step),
            m => Err(LinkError::Unexpected {
                request: type_name(t),
                got: type_name(m.ty()),
            }),
        }
    }

    /// Hello: the robot's ID, version and mode (its version must be ours).
    pub fn hello(&mut self) -> Result<RobotInfo, LinkError> {
        match self.request(Message::Hello {
            version: PROTOCOL_VERSION,
        }) {
            Ok(Message::HelloReply(info)) if info.version == PROTOCOL_VERSION => Ok(info),
            Ok(Message::HelloReply(info)) => Err(LinkError::Version {
                robot: info.version,
            }),
            Err(LinkError::Robot {
                code: ErrorCode::BadVersion,
                detail,
                ..
            }) => Err(LinkError::Version { robot: detail }),
            Ok(m) => Err(LinkError::Unexpected {
                request: "hello",
                got: type_name(m.ty()),
            }),
            Err(e) => Err(e),
        }
    }

    /// Set the mode; the robot's control step when it took effect.
    pub fn set_mode(&mut self, mode: Mode) -> Result<u32, LinkError> {
        self.ack(Message::SetMode(mode))
    }

    /// Advise an action (None withdraws); the robot's control step when it was received (the
    /// advice drives the next step).
    pub fn advise(&mut self, action: Option<FollowAction>, hold_ms: u16) -> Result<u32, LinkError> {
        self.ack(Message::Advise { action, hold_ms })
    }

    /// Tell the robot the world jumped (a robot was moved by hand): its follow segment in
    /// progress ends unrewarded. The robot's control step when it was received.
    pub fn jumped(&mut self) -> Result<u32, LinkError> {
        self.ack(Message::Jumped)
    }

    /// The robot's last control step.
    pub fn state(&mut self) -> Result<StateReport, LinkError> {
        match self.request(Message::GetState)? {
            Message::State(s) => Ok(s),
            m => Err(LinkError::Unexpected {
                request: "get-state",
                got: type_name(m.ty()),
            }),
        }
    }

    /// Both tables.
    pub fn read_tables(&mut self) -> Result<TableImage, LinkError> {
        match self.request(Message::ReadTables)? {
            Message::Tables(t) => Ok(t),
            m => Err(LinkError::Unexpected {
                request: "read-tables",
                got: type_name(m.ty()),
            }),
        }
    }

    /// Replace both tables; the robot's control step when it did.
    pub fn write_tables(&mut self, image: &TableImage) -> Result<u32, LinkError> {
        self.ack(Message::WriteTables(*image))
    }
}
