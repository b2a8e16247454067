//! The WebSocket protocol: JSON text messages, one object each, tagged by `"type"`.
//!
//! Why JSON text: the page is hand-written JavaScript with no bundler, and a frame is a few
//! hundred bytes 31 times a second on the loopback, so a binary codec would buy nothing.
//! Parsing is strict (`deny_unknown_fields`, bounded size): anything else gets an
//! [`ServerMsg::Error`] reply and the connection goes on; the server never stops for a bad
//! message.
//!
//! Client → server ([`ClientMsg`]):
//!
//! | message | who | effect |
//! |---|---|---|
//! | `{"type":"hello","role":"control"\|"watch"}` | any | ask for a role; answered by `welcome` (or `error` `controller-busy` and the watch role) |
//! | `{"type":"press","action":"right"\|"left"\|"forward"\|"stop"\|null}` | controller | hold a remote button; `null` releases it |
//! | `{"type":"mode","learn":bool}` | controller | learning mode (teacher's advice + Algorithm 2) or test mode (greedy table) |
//! | `{"type":"speed","value":0.25..4}` | controller | simulation speed × real time |
//! | `{"type":"pause","paused":bool}` | controller | pause or go on |
//! | `{"type":"reset"}` | controller | start the teaching over (fresh world, fresh table; logged) |
//! | `{"type":"save"}` | controller | write `learned.json` (teachbots-tables) now; answered by `saved` |
//! | `{"type":"ping","t":number}` | any | answered by `pong` with the same `t` |
//!
//! Server → client ([`ServerMsg`]): `welcome` (role, arena, trails, reward history), `frame`
//! (after every control step), `reset`, `saved`, `pong`, `error` (`code`, `message`).

use serde::{Deserialize, Serialize};
use teachbots_brain::FollowAction;

/// Largest message the server accepts, bytes. Every valid client message is under 100 bytes.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// Slowest and fastest simulation speed.
pub const SPEED_RANGE: (f64, f64) = (0.25, 4.0);

/// The role a tab asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Presses the buttons (one tab at a time).
    Control,
    /// Only watches.
    Watch,
}

/// A remote button, by its name in the tables' column order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Button {
    /// Turn right.
    Right,
    /// Turn left.
    Left,
    /// Forward.
    Forward,
    /// Stop.
    Stop,
}

impl From<Button> for FollowAction {
    fn from(b: Button) -> Self {
        match b {
            Button::Right => FollowAction::TurnRight,
            Button::Left => FollowAction::TurnLeft,
            Button::Forward => FollowAction::Forward,
            Button::Stop => FollowAction::Stop,
        }
    }
}

/// A message from a tab.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ClientMsg {
    /// Ask for a role.
    Hello {
        /// The role wanted.
        role: Role,
    },
    /// Hold a button (None releases).
    Press {
        /// The button, or null (required: a missing field is an error, not a release).
        #[serde(deserialize_with = "required")]
        action: Option<Button>,
    },
    /// Learning or test mode.
    Mode {
        /// True: learning mode.
        learn: bool,
    },
    /// Simulation speed.
    Speed {
        /// × real time, 0.25..=4.
        value: f64,
    },
    /// Pause or resume.
    Pause {
        /// True: paused.
        paused: bool,
    },
    /// Start over.
    Reset,
    /// Save the learned table now.
    Save,
    /// Round-trip probe.
    Ping {
        /// Any number; echoed.
        t: f64,
    },
}

fn required<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Button>, D::Error> {
    Option::<Button>::deserialize(d)
}

/// Error codes of [`ServerMsg::Error`].
pub mod code {
    /// Not JSON, not an object, unknown type or field, wrong value type.
    pub const MALFORMED: &str = "malformed";
    /// A value out of range (speed).
    pub const RANGE: &str = "out-of-range";
    /// A control message from a watching tab.
    pub const NOT_CONTROLLER: &str = "not-controller";
    /// Another tab controls.
    pub const CONTROLLER_BUSY: &str = "controller-busy";
    /// A binary message (only text is spoken).
    pub const BINARY: &str = "binary";
    /// Saving failed.
    pub const SAVE: &str = "save-failed";
}

/// A message to a tab (the frames and the welcome are built as JSON values by the engine;
/// these are the small ones).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ServerMsg {
    /// Something was wrong with a message; the connection goes on.
    Error {
        /// A stable code (see [`code`]).
        code: String,
        /// For a person.
        message: String,
    },
    /// The learned table was written.
    Saved {
        /// Where.
        path: String,
    },
    /// Answer to a ping.
    Pong {
        /// The ping's `t`.
        t: f64,
    },
}

impl ServerMsg {
    /// An error reply.
    pub fn error(code: &str, message: impl Into<String>) -> Self {
        Self::Error {
            code: code.into(),
            message: message.into(),
        }
    }

    /// As JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

/// Parse one client message; the error is the reply to send.
pub fn parse(text: &str) -> Result<ClientMsg, ServerMsg> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Err(ServerMsg::error(
            code::MALFORMED,
            format!("message of {} bytes, above {MAX_MESSAGE_BYTES}", text.len()),
        ));
    }
    let msg: ClientMsg =
        serde_json::from_str(text).map_err(|e| ServerMsg::error(code::MALFORMED, e.to_string()))?;
    if let ClientMsg::Speed { value } = msg {
        if !(SPEED_RANGE.0..=SPEED_RANGE.1).contains(&value) {
            // `{value:e}` for a value whose digits would fill a line (1e300 has 301).
            let shown = format!("{value}");
            let shown = if shown.len() > 24 {
                format!("{value:e}")
            } else {
                shown
            };
            return Err(ServerMsg::error(
                code::RANGE,
                format!(
                    "speed {shown} is outside {}..={}",
                    SPEED_RANGE.0, SPEED_RANGE.1
                ),
            ));
        }
    }
    Ok(msg)
}

/// Whether a message needs the controller role.
pub fn needs_control(m: &ClientMsg) -> bool {
    !matches!(m, ClientMsg::Hello { .. } | ClientMsg::Ping { .. })
}
