//! Payloads: each message type's fields to bytes and back (`PROTOCOL.md` §4), with every
//! field's range checked on the way in.

use teachbots_brain::{Behaviour, FollowAction, Lights, Mode, MotorCommand, Q_MAX};

use super::{
    DecodeError, ErrorCode, Message, NONE, Reply, Request, RobotInfo, StateReport, TableImage,
    TableSource, ty,
};

/// Writes into a fixed buffer; the buffers are sized for the largest payload, so it never
/// overflows (the fixture tests check every type's length).
pub(super) struct Writer<'a> {
    pub(super) buf: &'a mut [u8],
    pub(super) len: usize,
}

impl Writer<'_> {
    pub(super) fn u8(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len = self.len.saturating_add(1);
        }
    }
    pub(super) fn u16(&mut self, v: u16) {
        v.to_be_bytes().into_iter().for_each(|b| self.u8(b));
    }
    fn u32(&mut self, v: u32) {
        v.to_be_bytes().into_iter().for_each(|b| self.u8(b));
    }
}

fn mode_byte(m: Mode) -> u8 {
    u8::from(m.learn_avoid) | u8::from(m.learn_follow) << 1
}

fn action_byte(a: Option<FollowAction>) -> u8 {
    a.map_or(NONE, |a| a.index() as u8)
}

// Out of line: its locals stay in a small frame of their own (on the AVR, a frame
// over 63 bytes makes every access to it several instructions long).
#[inline(never)]
pub(super) fn write_payload(msg: &Message, w: &mut Writer<'_>) {
    // By reference: a table image is not copied (84 bytes on a small stack). Replies are
    // written by `write_reply`, so a message and its `Reply` give the same bytes.
    match msg {
        Message::Hello { version } => w.u8(*version),
        Message::SetMode(m) => w.u8(mode_byte(*m)),
        Message::Advise { action, hold_ms } => {
            w.u8(action_byte(*action));
            w.u16(*hold_ms);
        }
        Message::GetState | Message::ReadTables | Message::Jumped => {}
        Message::WriteTables(img) => write_tables(&img.avoid, &img.follow, w),
        Message::Tables(img) => write_reply(
            &Reply::Tables {
                avoid: &img.avoid,
                follow: &img.follow,
            },
            w,
        ),
        Message::Ack { of, step } => write_reply(
            &Reply::Ack {
                of: *of,
                step: *step,
            },
            w,
        ),
        Message::HelloReply(i) => write_reply(&Reply::HelloReply(*i), w),
        Message::State(s) => write_reply(&Reply::State(*s), w),
        Message::Error { code, detail } => write_reply(
            &Reply::Error {
                code: *code,
                detail: *detail,
            },
            w,
        ),
    }
}

fn write_tables(avoid: &[[u8; 3]; 16], follow: &[[u8; 4]; 9], w: &mut Writer<'_>) {
    for &b in avoid.as_flattened().iter().chain(follow.as_flattened()) {
        w.u8(b);
    }
}

/// A reply's payload.
// Out of line: its locals stay in a small frame of their own (on the AVR, a frame
// over 63 bytes makes every access to it several instructions long).
#[inline(never)]
pub(super) fn write_reply(reply: &Reply<'_>, w: &mut Writer<'_>) {
    match reply {
        Reply::Tables { avoid, follow } => write_tables(avoid, follow, w),
        Reply::Ack { of, step } => {
            w.u8(*of);
            w.u32(*step);
        }
        Reply::HelloReply(i) => {
            w.u8(i.version);
            w.u8(i.robot_id);
            w.u8(mode_byte(i.mode));
            w.u8(16);
            w.u8(9);
            w.u8(Q_MAX);
            w.u8(i.tables as u8);
        }
        Reply::State(s) => {
            w.u32(s.step);
            w.u8(mode_byte(s.mode));
            w.u8(s.behaviour as u8);
            w.u8(s.state);
            w.u8(s.action);
            w.u8(u8::from(s.advised) | u8::from(s.reward.is_some()) << 1);
            w.u8(s.reward.unwrap_or(0) as u8);
            w.u8(s.captured.unwrap_or(NONE));
            w.u8(s.lights.0);
            w.u8(s.motor.left as u8);
            w.u8(s.motor.right as u8);
        }
        Reply::Error { code, detail } => {
            w.u8(*code as u8);
            w.u8(*detail);
        }
    }
}

/// Reads a payload whose length was checked against the type, with each field's range.
struct Reader<'a> {
    ty: u8,
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn bad(&self, offset: usize, value: u8) -> DecodeError {
        DecodeError::Value {
            ty: self.ty,
            offset: u8::try_from(offset).unwrap_or(u8::MAX),
            value,
        }
    }
    /// The next byte and its offset. [`Frame::from_raw`] checked the payload's length
    /// against the type before any field is read, so a byte is never missing (0 if it were).
    fn next(&mut self) -> (usize, u8) {
        let at = self.at;
        self.at = at.saturating_add(1);
        (at, self.bytes.get(at).copied().unwrap_or(0))
    }
    fn u8(&mut self) -> u8 {
        self.next().1
    }
    /// A byte that must be at most `max`.
    fn upto(&mut self, max: u8) -> Result<u8, DecodeError> {
        let (at, b) = self.next();
        if b > max { Err(self.bad(at, b)) } else { Ok(b) }
    }
    fn u32(&mut self) -> u32 {
        u32::from_be_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn mode(&mut self) -> Result<Mode, DecodeError> {
        let m = self.upto(0b11)?;
        Ok(Mode {
            learn_avoid: m & 1 != 0,
            learn_follow: m & 2 != 0,
        })
    }
    /// A byte that must equal `want`.
    fn exactly(&mut self, want: u8) -> Result<(), DecodeError> {
        let (at, b) = self.next();
        if b == want {
            Ok(())
        } else {
            Err(self.bad(at, b))
        }
    }
    fn wheel(&mut self) -> Result<i8, DecodeError> {
        let (at, b) = self.next();
        let v = b as i8;
        if (-100..=100).contains(&v) {
            Ok(v)
        } else {
            Err(self.bad(at, b))
        }
    }
    /// Fill a table image in place (through a pointer: on the AVR, a local of this size
    /// would make every access to it several instructions long).
    #[inline(never)]
    fn table_image(&mut self, img: &mut TableImage) -> Result<(), DecodeError> {
        let (avoid, follow) = (img.avoid.as_flattened_mut(), img.follow.as_flattened_mut());
        for v in avoid.iter_mut().chain(follow.iter_mut()) {
            *v = self.upto(Q_MAX)?;
        }
        Ok(())
    }
    // Out of line: its locals stay in a small frame of their own (on the AVR, a frame
    // over 63 bytes makes every access to it several instructions long).
    #[inline(never)]
    fn state(&mut self) -> Result<StateReport, DecodeError> {
        let step = self.u32();
        let mode = self.mode()?;
        let (at, b) = self.next();
        let behaviour = match b {
            0 => Behaviour::Avoid,
            1 => Behaviour::Follow,
            2 => Behaviour::Captured,
            _ => return Err(self.bad(at, b)),
        };
        let (max_state, max_action) = match behaviour {
            Behaviour::Follow => (8, 3),
            _ => (15, 2),
        };
        let state = self.upto(max_state)?;
        let action = self.upto(max_action)?;
        let flags = self.upto(0b11)?;
        let (at, r) = self.next();
        let reward = if flags & 2 != 0 {
            Some(r as i8)
        } else if r == 0 {
            None
        } else {
            return Err(self.bad(at, r));
        };
        let (at, c) = self.next();
        let captured = match c {
            NONE => None,
            0..=15 => Some(c),
            _ => return Err(self.bad(at, c)),
        };
        let lights = Lights(self.upto(0x3F)?);
        let motor = MotorCommand {
            left: self.wheel()?,
            right: self.wheel()?,
        };
        Ok(StateReport {
            step,
            mode,
            behaviour,
            state,
            action,
            advised: flags & 1 != 0,
            reward,
            captured,
            lights,
            motor,
        })
    }
}

// Out of line: its locals stay in a small frame of their own (on the AVR, a frame
// over 63 bytes makes every access to it several instructions long).
#[inline(never)]
pub(super) fn read_payload(t: u8, payload: &[u8], out: &mut Message) -> Result<(), DecodeError> {
    let mut r = Reader {
        ty: t,
        bytes: payload,
        at: 0,
    };
    // A firmware (no `std`) only takes requests: it refuses a reply type at once, with the
    // answer it gives a decoded one (not-a-request), and carries no code to decode replies.
    #[cfg(not(feature = "std"))]
    if t >= 0x80 {
        return Err(DecodeError::NotARequest { ty: t });
    }
    let msg = match t {
        // Requests: the robot's own decoder (one set of checks for both).
        ty::HELLO
        | ty::SET_MODE
        | ty::ADVISE
        | ty::GET_STATE
        | ty::READ_TABLES
        | ty::WRITE_TABLES
        | ty::JUMPED => {
            Request::parse(t, payload)?.write_message(out);
            return Ok(());
        }
        ty::TABLES => {
            // Filled where it is, through a pointer (no 84-byte temporary).
            *out = Message::Tables(TableImage::EMPTY);
            if let Message::Tables(img) = out {
                r.table_image(img)?;
            }
            return Ok(());
        }
        ty::ACK => Message::Ack {
            of: r.u8(),
            step: r.u32(),
        },
        ty::HELLO_REPLY => {
            let version = r.u8();
            let robot_id = r.u8();
            let mode = r.mode()?;
            r.exactly(16)?;
            r.exactly(9)?;
            r.exactly(Q_MAX)?;
            let (at, t) = r.next();
            Message::HelloReply(RobotInfo {
                version,
                robot_id,
                mode,
                tables: TableSource::from_u8(t).ok_or(r.bad(at, t))?,
            })
        }
        ty::STATE => Message::State(r.state()?),
        ty::ERROR => {
            let (at, c) = r.next();
            Message::Error {
                code: ErrorCode::from_u8(c).ok_or(r.bad(at, c))?,
                detail: r.u8(),
            }
        }
        _ => return Err(DecodeError::UnknownType { ty: t }),
    };
    *out = msg;
    Ok(())
}
