//! HTTP and WebSocket: the page's files, the table download, and one socket per tab.
//!
//! Safe by default: the server binds the loopback unless told otherwise. Every request's
//! `Host` must name this server (a page on another site that resolves its own name to
//! 127.0.0.1 — DNS rebinding — is refused), a WebSocket's `Origin`, when a browser sends one,
//! must be this server's own, and when bound beyond the loopback every request — the page, its
//! script and style sheet, the table download, the socket — must carry the token printed at
//! start (`?token=`; the page is served with the token in its own links). Messages are limited to
//! [`crate::protocol::MAX_MESSAGE_BYTES`]; a malformed one gets an `error` reply.
//!
//! One tab controls, the others watch: the first tab to say `hello` with the control role
//! gets it; a second is told `controller-busy` and watches. When the controlling tab goes,
//! the button it held is released and the role is free again.

use std::borrow::Cow;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use tokio::sync::{broadcast, oneshot};

use crate::engine::Cmd;
use crate::protocol::{self, ClientMsg, MAX_MESSAGE_BYTES, Role, ServerMsg, code};

const INDEX: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE: &str = include_str!("../assets/style.css");

/// What every handler shares.
pub struct App {
    /// To the engine thread.
    pub cmds: mpsc::Sender<Cmd>,
    /// Frames from the engine.
    pub frames: broadcast::Sender<Arc<str>>,
    /// The connection that controls, if any.
    pub controller: Mutex<Option<u64>>,
    /// Connection ids.
    pub next_id: AtomicU64,
    /// The token every request must carry (when bound beyond the loopback).
    pub token: Option<String>,
    /// `Host` values that name this server; empty = any (bound to all interfaces, token
    /// required then).
    pub hosts: Vec<String>,
}

/// The router.
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/app.js", get(app_js))
        .route("/style.css", get(style))
        .route("/table.json", get(table))
        .route("/ws", get(ws))
        .with_state(app)
}

fn query_token(uri: &Uri) -> Option<&str> {
    uri.query()?
        .split('&')
        .find_map(|kv| kv.strip_prefix("token="))
}

/// Same length and bytes, in time independent of where they differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0_u8, |d, (x, y)| d | (x ^ y)) == 0
}

fn check(app: &App, headers: &HeaderMap, uri: &Uri) -> Result<(), Response> {
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !app.hosts.is_empty() && !app.hosts.iter().any(|h| h.eq_ignore_ascii_case(host)) {
        return Err((StatusCode::FORBIDDEN, "unknown Host").into_response());
    }
    if let Some(t) = &app.token {
        if !query_token(uri).is_some_and(|q| same(q, t)) {
            return Err((
                StatusCode::UNAUTHORIZED,
                "this server needs the token it printed at start: open the URL it printed",
            )
                .into_response());
        }
    }
    Ok(())
}

fn asset(ct: &'static str, body: Cow<'static, str>) -> Response {
    (
        [
            (header::CONTENT_TYPE, ct),
            (header::CACHE_CONTROL, "no-store"),
            (
                header::CONTENT_SECURITY_POLICY,
                "default-src 'self'; connect-src 'self'; img-src 'self' data:",
            ),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        ],
        body,
    )
        .into_response()
}

/// The page; with a token, its links to the script and the style sheet carry it (the token is
/// 32 hex digits, nothing to escape).
fn page(token: Option<&str>) -> Cow<'static, str> {
    match token {
        None => Cow::Borrowed(INDEX),
        Some(t) => Cow::Owned(
            INDEX
                .replacen(
                    "href=\"style.css\"",
                    &format!("href=\"style.css?token={t}\""),
                    1,
                )
                .replacen("src=\"app.js\"", &format!("src=\"app.js?token={t}\""), 1),
        ),
    }
}

async fn index(State(app): State<Arc<App>>, headers: HeaderMap, uri: Uri) -> Response {
    match check(&app, &headers, &uri) {
        Ok(()) => asset("text/html; charset=utf-8", page(app.token.as_deref())),
        Err(r) => r,
    }
}

async fn app_js(State(app): State<Arc<App>>, headers: HeaderMap, uri: Uri) -> Response {
    match check(&app, &headers, &uri) {
        Ok(()) => asset("text/javascript; charset=utf-8", Cow::Borrowed(APP_JS)),
        Err(r) => r,
    }
}

async fn style(State(app): State<Arc<App>>, headers: HeaderMap, uri: Uri) -> Response {
    match check(&app, &headers, &uri) {
        Ok(()) => asset("text/css; charset=utf-8", Cow::Borrowed(STYLE)),
        Err(r) => r,
    }
}

async fn table(State(app): State<Arc<App>>, headers: HeaderMap, uri: Uri) -> Response {
    if let Err(r) = check(&app, &headers, &uri) {
        return r;
    }
    let (tx, rx) = oneshot::channel();
    if app.cmds.send(Cmd::Tables(tx)).is_err() {
        return (StatusCode::SERVICE_UNAVAILABLE, "the simulation stopped").into_response();
    }
    match rx.await {
        Ok(json) => (
            [
                (header::CONTENT_TYPE, "application/json"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"learned.json\"",
                ),
            ],
            json,
        )
            .into_response(),
        Err(_) => (StatusCode::SERVICE_UNAVAILABLE, "the simulation stopped").into_response(),
    }
}

async fn ws(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    uri: Uri,
    upgrade: WebSocketUpgrade,
) -> Response {
    if let Err(r) = check(&app, &headers, &uri) {
        return r;
    }
    if let Some(origin) = headers.get(header::ORIGIN) {
        let host = headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or("");
        let ours = origin
            .to_str()
            .ok()
            .and_then(|o| o.strip_prefix("http://"))
            .is_some_and(|o| o.eq_ignore_ascii_case(host));
        if !ours {
            return (StatusCode::FORBIDDEN, "foreign Origin").into_response();
        }
    }
    upgrade
        .max_message_size(MAX_MESSAGE_BYTES)
        .max_frame_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| conn(socket, app))
}

async fn send(socket: &mut WebSocket, text: String) -> bool {
    socket.send(Message::Text(text.into())).await.is_ok()
}

async fn conn(mut socket: WebSocket, app: Arc<App>) {
    let id = app.next_id.fetch_add(1, Ordering::Relaxed);
    let mut frames = app.frames.subscribe();
    let mut role = Role::Watch;
    loop {
        tokio::select! {
            msg = socket.recv() => {
                let text = match msg {
                    None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                    Some(Ok(Message::Text(t))) => t,
                    Some(Ok(Message::Binary(_))) => {
                        let e = ServerMsg::error(code::BINARY, "only JSON text messages are spoken");
                        if !send(&mut socket, e.to_json()).await { break; }
                        continue;
                    }
                    Some(Ok(_)) => continue,
                };
                let replies = handle(&app, id, &mut role, text.as_str()).await;
                let mut ok = true;
                for r in replies {
                    if !send(&mut socket, r).await { ok = false; break; }
                }
                if !ok { break; }
            }
            f = frames.recv() => match f {
                Ok(f) => {
                    if !send(&mut socket, f.to_string()).await { break; }
                }
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => break,
            }
        }
    }
    release(&app, id);
}

fn release(app: &App, id: u64) {
    let mut c = app.controller.lock().unwrap_or_else(|e| e.into_inner());
    if *c == Some(id) {
        *c = None;
        let _ = app.cmds.send(Cmd::Controlled(false));
    }
}

async fn handle(app: &App, id: u64, role: &mut Role, text: &str) -> Vec<String> {
    let msg = match protocol::parse(text) {
        Ok(m) => m,
        Err(e) => return vec![e.to_json()],
    };
    if protocol::needs_control(&msg) && *role != Role::Control {
        return vec![
            ServerMsg::error(
                code::NOT_CONTROLLER,
                "this tab only watches: another tab controls (or say hello with the control role)",
            )
            .to_json(),
        ];
    }
    let gone = || vec![ServerMsg::error("stopped", "the simulation stopped").to_json()];
    let mut out = Vec::new();
    match msg {
        ClientMsg::Hello { role: want } => {
            match want {
                Role::Control => {
                    let mut c = app.controller.lock().unwrap_or_else(|e| e.into_inner());
                    match *c {
                        Some(other) if other != id => {
                            *role = Role::Watch;
                            out.push(
                                ServerMsg::error(
                                    code::CONTROLLER_BUSY,
                                    "another tab is teaching: this one watches",
                                )
                                .to_json(),
                            );
                        }
                        _ => {
                            *c = Some(id);
                            *role = Role::Control;
                            let _ = app.cmds.send(Cmd::Controlled(true));
                        }
                    }
                }
                Role::Watch => {
                    release(app, id);
                    *role = Role::Watch;
                }
            }
            let (tx, rx) = oneshot::channel();
            if app.cmds.send(Cmd::Welcome(tx)).is_err() {
                return gone();
            }
            match rx.await {
                Ok(mut w) => {
                    if let serde_json::Value::Object(m) = &mut w {
                        m.insert("role".into(), serde_json::json!(*role));
                    }
                    out.push(w.to_string());
                }
                Err(_) => return gone(),
            }
        }
        ClientMsg::Press { action } => {
            let at = Instant::now();
            if app
                .cmds
                .send(Cmd::Press(action.map(Into::into), at))
                .is_err()
            {
                return gone();
            }
        }
        ClientMsg::Mode { learn } => {
            if app.cmds.send(Cmd::Learn(learn)).is_err() {
                return gone();
            }
        }
        ClientMsg::Speed { value } => {
            if app.cmds.send(Cmd::Speed(value)).is_err() {
                return gone();
            }
        }
        ClientMsg::Pause { paused } => {
            if app.cmds.send(Cmd::Pause(paused)).is_err() {
                return gone();
            }
        }
        ClientMsg::Reset => {
            if app.cmds.send(Cmd::Reset).is_err() {
                return gone();
            }
        }
        ClientMsg::Save => {
            let (tx, rx) = oneshot::channel();
            if app.cmds.send(Cmd::Save(tx)).is_err() {
                return gone();
            }
            out.push(match rx.await {
                Ok(Ok(p)) => ServerMsg::Saved {
                    path: p.display().to_string(),
                }
                .to_json(),
                Ok(Err(e)) => ServerMsg::error(code::SAVE, e).to_json(),
                Err(_) => return gone(),
            });
        }
        ClientMsg::Ping { t } => out.push(ServerMsg::Pong { t }.to_json()),
    }
    out
}

/// The `Host` values that name a server bound to `addr` (empty: any, for 0.0.0.0 / ::).
pub fn hosts_for(addr: SocketAddr) -> Vec<String> {
    let p = addr.port();
    if addr.ip().is_unspecified() {
        return Vec::new();
    }
    let mut v = vec![
        format!("127.0.0.1:{p}"),
        format!("localhost:{p}"),
        format!("[::1]:{p}"),
    ];
    let own = match addr {
        SocketAddr::V4(a) => format!("{}:{p}", a.ip()),
        SocketAddr::V6(a) => format!("[{}]:{p}", a.ip()),
    };
    if !v.contains(&own) {
        v.push(own);
    }
    v
}
