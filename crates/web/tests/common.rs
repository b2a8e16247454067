use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use teachbots_web::{Options, Running};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// A fresh, empty temporary folder for `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("teachbots-web-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Options for a test server: loopback, any port, a fresh session folder.
pub fn opts(name: &str, speed: f64) -> Options {
    Options {
        scenario: "follow-training".into(),
        bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
        port: 0,
        speed,
        session: temp_dir(name),
        resume: false,
        slot: None,
    }
}

/// Start a server in this runtime.
pub async fn start(o: Options) -> Running {
    teachbots_web::start(o).await.expect("server starts")
}

pub type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// A WebSocket client of the teaching server.
pub struct Client {
    pub ws: Ws,
}

impl Client {
    /// Connect to `/ws` with an optional Origin and query.
    pub async fn connect_with(
        addr: SocketAddr,
        origin: Option<&str>,
        query: &str,
    ) -> Result<Self, tokio_tungstenite::tungstenite::Error> {
        let mut req = format!("ws://{addr}/ws{query}").into_client_request()?;
        if let Some(o) = origin {
            req.headers_mut().insert("origin", o.parse().unwrap());
        }
        let (ws, _) = tokio_tungstenite::connect_async(req).await?;
        Ok(Self { ws })
    }

    /// Connect with the server's own Origin.
    pub async fn connect(addr: SocketAddr) -> Self {
        Self::connect_with(addr, Some(&format!("http://{addr}")), "")
            .await
            .expect("connects")
    }

    /// Send a text message.
    pub async fn send(&mut self, text: &str) {
        self.ws
            .send(Message::Text(text.into()))
            .await
            .expect("sends");
    }

    /// The next JSON message whose type is `ty` (others skipped), within `secs`.
    pub async fn next_of(&mut self, ty: &str, secs: f64) -> Value {
        self.try_next_of(ty, secs)
            .await
            .unwrap_or_else(|| panic!("no {ty:?} message within {secs} s"))
    }

    /// As `next_of`, None on timeout or close.
    pub async fn try_next_of(&mut self, ty: &str, secs: f64) -> Option<Value> {
        let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(secs);
        loop {
            let m = tokio::time::timeout_at(deadline, self.ws.next())
                .await
                .ok()??;
            if let Ok(Message::Text(t)) = m {
                let v: Value = serde_json::from_str(t.as_str()).expect("server sends JSON");
                if v["type"] == ty {
                    return Some(v);
                }
            } else if m.is_err() {
                return None;
            }
        }
    }

    /// Say hello with a role and return the welcome.
    pub async fn hello(&mut self, role: &str) -> Value {
        self.send(&format!(r#"{{"type":"hello","role":"{role}"}}"#))
            .await;
        self.next_of("welcome", 10.0).await
    }
}

/// Taken by the tests that measure time or load the machine (latency, SIGKILL, Chromium), so
/// they do not run beside one another on the 2 cores.
pub static HEAVY: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
