use std::net::{IpAddr, Ipv4Addr};
use std::time::Duration;

use futures_util::SinkExt;
use tokio_tungstenite::tungstenite::Message;

use crate::common::{Client, opts, start};

async fn http_status(addr: std::net::SocketAddr, path: &str, host: &str) -> u16 {
    http_get(addr, path, host).await.0
}

/// Status and the whole response (headers and body).
async fn http_get(addr: std::net::SocketAddr, path: &str, host: &str) -> (u16, String) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let req = format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n");
    s.write_all(req.as_bytes()).await.unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).await.unwrap();
    let text = String::from_utf8_lossy(&buf).into_owned();
    let status = text.split_whitespace().nth(1).unwrap().parse().unwrap();
    (status, text)
}

#[tokio::test]
async fn page_assets_are_served_and_a_foreign_host_is_refused() {
    let r = start(opts("assets", 1.0)).await;
    let host = r.addr.to_string();
    for p in ["/", "/app.js", "/style.css", "/table.json"] {
        assert_eq!(http_status(r.addr, p, &host).await, 200, "{p}");
    }
    assert_eq!(
        http_status(r.addr, "/", &format!("localhost:{}", r.addr.port())).await,
        200
    );
    // DNS rebinding: another name that resolves here is not this server, for any file.
    for p in ["/", "/app.js", "/style.css", "/table.json"] {
        assert_eq!(http_status(r.addr, p, "evil.example:80").await, 403, "{p}");
    }
    assert_eq!(http_status(r.addr, "/nope", &host).await, 404);
    r.shutdown().await;
}

#[tokio::test]
async fn the_table_download_is_a_teachbots_tables_file() {
    let r = start(opts("download", 1.0)).await;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(r.addr).await.unwrap();
    let req = format!(
        "GET /table.json HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
        r.addr
    );
    s.write_all(req.as_bytes()).await.unwrap();
    let mut buf = String::new();
    s.read_to_string(&mut buf).await.unwrap();
    let body = buf.split("\r\n\r\n").nth(1).unwrap();
    // chunked or not, the JSON object is in there
    let json = &body[body.find('{').unwrap()..=body.rfind('}').unwrap()];
    let t = teachbots_tables::Tables::from_json(json, std::path::Path::new("download")).unwrap();
    assert!(t.follow.is_some() && t.avoid.is_some());
    r.shutdown().await;
}

#[tokio::test]
async fn one_tab_controls_the_others_watch_and_a_second_controller_is_refused() {
    let r = start(opts("roles", 1.0)).await;
    let mut a = Client::connect(r.addr).await;
    let w = a.hello("control").await;
    assert_eq!(w["role"], "control");
    assert_eq!(w["scenario"], "follow-training");
    assert_eq!(w["states"].as_array().unwrap().len(), 9);

    let mut b = Client::connect(r.addr).await;
    b.send(r#"{"type":"hello","role":"control"}"#).await;
    let e = b.next_of("error", 5.0).await;
    assert_eq!(e["code"], "controller-busy");
    let w = b.next_of("welcome", 5.0).await;
    assert_eq!(w["role"], "watch");
    // the watcher sees frames but cannot press
    let f = b.next_of("frame", 5.0).await;
    assert!(f["t"].as_u64().is_some());
    b.send(r#"{"type":"press","action":"forward"}"#).await;
    assert_eq!(b.next_of("error", 5.0).await["code"], "not-controller");
    b.send(r#"{"type":"reset"}"#).await;
    assert_eq!(b.next_of("error", 5.0).await["code"], "not-controller");

    // the controller presses; every tab sees the button held
    a.send(r#"{"type":"press","action":"left"}"#).await;
    loop {
        let f = b.next_of("frame", 5.0).await;
        if f["held"] == 1 {
            break;
        }
    }
    // the controller leaves: its button is released, and the role is free
    drop(a);
    loop {
        let f = b.next_of("frame", 5.0).await;
        if f["held"].is_null() && f["controlled"] == false {
            break;
        }
    }
    assert_eq!(b.hello("control").await["role"], "control");
    r.shutdown().await;
}

#[tokio::test]
async fn malformed_messages_get_an_error_and_the_connection_goes_on() {
    let r = start(opts("malformed", 1.0)).await;
    let mut a = Client::connect(r.addr).await;
    a.hello("control").await;
    for bad in [
        "garbage",
        "{}",
        r#"{"type":"press","action":"up"}"#,
        r#"{"type":"speed","value":100}"#,
        r#"{"type":"hello","role":"king"}"#,
    ] {
        a.send(bad).await;
        let e = a.next_of("error", 5.0).await;
        assert!(
            e["code"] == "malformed" || e["code"] == "out-of-range",
            "{bad}: {e}"
        );
    }
    a.ws.send(Message::Binary(vec![1, 2, 3].into()))
        .await
        .unwrap();
    assert_eq!(a.next_of("error", 5.0).await["code"], "binary");
    a.send(r#"{"type":"ping","t":7}"#).await;
    assert_eq!(a.next_of("pong", 5.0).await["t"], 7.0);
    r.shutdown().await;
}

#[tokio::test]
async fn an_oversized_message_closes_only_that_connection() {
    let r = start(opts("oversize", 1.0)).await;
    let mut big = Client::connect(r.addr).await;
    let mut other = Client::connect(r.addr).await;
    other.hello("watch").await;
    let huge = format!(r#"{{"type":"ping","t":1,"pad":"{}"}}"#, "x".repeat(100_000));
    let _ = big.ws.send(Message::Text(huge.into())).await;
    assert!(
        big.try_next_of("pong", 3.0).await.is_none(),
        "no answer to 100 kB"
    );
    // the server goes on for everyone else
    other.send(r#"{"type":"ping","t":2}"#).await;
    assert_eq!(other.next_of("pong", 5.0).await["t"], 2.0);
    let mut again = Client::connect(r.addr).await;
    assert_eq!(again.hello("control").await["role"], "control");
    r.shutdown().await;
}

#[tokio::test]
async fn a_foreign_origin_is_refused() {
    let r = start(opts("origin", 1.0)).await;
    for o in [
        "http://evil.example",
        "https://127.0.0.1",
        "null",
        &format!("http://localhost:{}", r.addr.port() + 1),
    ] {
        let res = Client::connect_with(r.addr, Some(o), "").await;
        assert!(res.is_err(), "origin {o} was accepted");
    }
    // no Origin (not a browser) and the own Origin are accepted
    assert!(Client::connect_with(r.addr, None, "").await.is_ok());
    r.shutdown().await;
}

#[tokio::test]
async fn beyond_the_loopback_every_request_needs_the_token() {
    let mut o = opts("token", 1.0);
    o.bind = IpAddr::V4(Ipv4Addr::UNSPECIFIED);
    let r = start(o).await;
    let token = r.token.clone().expect("a token when not on the loopback");
    assert_eq!(token.len(), 32);
    assert!(r.url.ends_with(&format!("?token={token}")));
    let addr = std::net::SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), r.addr.port());
    let host = addr.to_string();
    assert_eq!(http_status(addr, "/", &host).await, 401);
    assert_eq!(http_status(addr, "/?token=wrong", &host).await, 401);
    assert_eq!(
        http_status(addr, &format!("/?token={token}"), &host).await,
        200
    );
    // Every file, not only the page: the script and the style sheet too.
    for p in ["/app.js", "/style.css", "/table.json"] {
        assert_eq!(http_status(addr, p, &host).await, 401, "{p}");
        assert_eq!(
            http_status(addr, &format!("{p}?token=wrong"), &host).await,
            401,
            "{p}"
        );
        assert_eq!(
            http_status(addr, &format!("{p}?token={token}"), &host).await,
            200,
            "{p}"
        );
    }
    // The page asks for them with the token, so a browser that opened the URL gets them.
    let (_, page) = http_get(addr, &format!("/?token={token}"), &host).await;
    assert!(
        page.contains(&format!("src=\"app.js?token={token}\"")),
        "{page}"
    );
    assert!(
        page.contains(&format!("href=\"style.css?token={token}\"")),
        "{page}"
    );
    assert!(Client::connect_with(addr, None, "").await.is_err());
    let mut c = Client::connect_with(addr, None, &format!("?token={token}"))
        .await
        .unwrap();
    assert_eq!(c.hello("control").await["role"], "control");
    r.shutdown().await;
}

#[tokio::test]
async fn the_loopback_needs_no_token() {
    let r = start(opts("notoken", 1.0)).await;
    assert!(r.token.is_none());
    assert_eq!(r.url, format!("http://{}/", r.addr));
    r.shutdown().await;
}

/// Key press → the brain acting on it: the server stamps each press when it arrives and
/// measures to the end of the control step that used it (the frame's `latency_us`).
#[tokio::test]
async fn a_press_is_acted_on_within_one_control_step() {
    let _heavy = crate::common::HEAVY.lock().await;
    let r = start(opts("latency", 1.0)).await;
    let mut a = Client::connect(r.addr).await;
    a.hello("control").await;
    let presses = [
        "forward", "left", "right", "stop", "forward", "left", "stop", "right",
    ];
    let mut rtt = Vec::new();
    for (i, p) in presses.iter().cycle().take(24).enumerate() {
        let sent = std::time::Instant::now();
        a.send(&format!(r#"{{"type":"press","action":"{p}"}}"#))
            .await;
        let want = ["right", "left", "forward", "stop"]
            .iter()
            .position(|x| x == p)
            .unwrap();
        loop {
            let f = a.next_of("frame", 5.0).await;
            if f["held"] == want && f["latency_us"]["n"] == i as u64 + 1 {
                rtt.push(sent.elapsed());
                break;
            }
        }
        tokio::time::sleep(Duration::from_millis(40 + (i as u64 * 7) % 30)).await;
    }
    let f = a.next_of("frame", 5.0).await;
    let l = &f["latency_us"];
    let (max, mean) = (l["max"].as_u64().unwrap(), l["mean"].as_u64().unwrap());
    rtt.sort();
    eprintln!(
        "latency press → acted on (server): mean {:.1} ms, max {:.1} ms over {} presses; \
         client round trip to the frame: median {:.1} ms, max {:.1} ms",
        mean as f64 / 1000.0,
        max as f64 / 1000.0,
        l["n"],
        (rtt[rtt.len() / 2 - 1] + rtt[rtt.len() / 2]).as_secs_f64() * 500.0,
        rtt[rtt.len() - 1].as_secs_f64() * 1000.0
    );
    // The figure itself (one control step) is reported above and in the README; the test only
    // guards against a press that waits for several steps or more, so that a loaded CI machine
    // cannot make it flaky (timing targets belong to measurements, not to assertions).
    assert!(
        max <= 4 * 32_000,
        "max latency {max} µs: a press waited for several control steps"
    );
    assert!(
        mean <= 32_000,
        "mean latency {mean} µs is above one control step"
    );
    r.shutdown().await;
}
