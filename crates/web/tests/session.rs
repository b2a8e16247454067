use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use teachbots_web::session::{self, Paths};

use crate::common::{Client, opts, start};

/// Teach for `secs` of wall time with a changing button; the last frame seen.
async fn teach(c: &mut Client, secs: f64) -> Value {
    let buttons = ["forward", "left", "forward", "right", "stop", "forward"];
    let start = Instant::now();
    let mut last = Value::Null;
    let mut i = 0;
    while start.elapsed().as_secs_f64() < secs {
        c.send(&format!(
            r#"{{"type":"press","action":"{}"}}"#,
            buttons[i % buttons.len()]
        ))
        .await;
        i += 1;
        let until = Instant::now() + Duration::from_millis(300);
        while Instant::now() < until {
            if let Some(f) = c.try_next_of("frame", 0.5).await {
                last = f;
            }
        }
    }
    last
}

#[tokio::test]
async fn resume_continues_exactly_where_the_session_stopped() {
    let o = opts("resume", 4.0);
    let dir = o.session.clone();
    let r = start(o.clone()).await;
    let mut c = Client::connect(r.addr).await;
    c.hello("control").await;
    teach(&mut c, 1.5).await;
    c.send(r#"{"type":"mode","learn":false}"#).await;
    teach(&mut c, 0.6).await;
    c.send(r#"{"type":"mode","learn":true}"#).await;
    teach(&mut c, 0.9).await;
    c.send(r#"{"type":"pause","paused":true}"#).await;
    let mut f = c.next_of("frame", 5.0).await;
    while f["paused"] != true {
        f = c.next_of("frame", 5.0).await;
    }
    r.shutdown().await;

    // A second server on the folder refuses to start it over.
    assert!(teachbots_web::start(o.clone()).await.is_err());

    let mut o2 = o.clone();
    o2.resume = true;
    let (core, _, _, res) = teachbots_web::open_session(&o2).unwrap();
    let res = res.unwrap();
    let g = core.frame();
    assert!(
        f["t"].as_u64().unwrap() > 2000,
        "taught a while: {}",
        f["t"]
    );
    for k in [
        "t",
        "hash",
        "table",
        "met",
        "taught_ms",
        "cum_reward",
        "learn",
        "lights",
    ] {
        assert_eq!(g[k], f[k], "{k} after resume");
    }
    assert_eq!(res.t_ms, f["t"].as_u64().unwrap());
    assert_eq!(
        res.checkpoint_line,
        Some(res.lines),
        "checkpoint at the last line"
    );
    assert_eq!(res.dropped_bytes, 0);
    // The saved table loads as a teachbots-tables file, as `teachbots export` reads it.
    let learned = teachbots_tables::load(&Paths::new(&dir).learned()).unwrap();
    assert_eq!(learned.follow.as_ref(), Some(core.follow_table()));

    // And the resumed server goes on from there.
    let r = start(o2).await;
    let mut c = Client::connect(r.addr).await;
    c.hello("control").await;
    let f2 = c.next_of("frame", 5.0).await;
    assert!(f2["t"].as_u64().unwrap() > f["t"].as_u64().unwrap());
    r.shutdown().await;
}

#[test]
fn a_torn_last_line_is_dropped_and_a_bad_middle_line_is_an_error() {
    let dir = crate::common::temp_dir("torn");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("log.jsonl");
    let good = "{\"t\":32,\"adv\":null,\"learn\":true,\"s\":null,\"a\":null,\"r\":null}\n{\"ev\":\"reset\"}\n";
    std::fs::write(&p, format!("{good}{{\"t\":64,\"adv\":nu")).unwrap();
    let (lines, len) = session::read_log(&p).unwrap();
    assert_eq!(lines.len(), 2);
    assert_eq!(len, good.len() as u64);
    std::fs::write(&p, format!("{good}garbage\n{good}")).unwrap();
    let e = session::read_log(&p).unwrap_err().to_string();
    assert!(e.contains("line 3"), "{e}");
}

#[tokio::test]
async fn sigkill_loses_at_most_one_second_of_teaching() {
    let _heavy = crate::common::HEAVY.lock().await;
    for speed in [1.0, 4.0] {
        let dir = crate::common::temp_dir(&format!("sigkill-{speed}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_teachbots-web-test-child"))
            .arg(&dir)
            .arg(speed.to_string())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let addr = loop {
            let mut l = String::new();
            if out.read_line(&mut l).unwrap() == 0 {
                let _ = child.kill();
                panic!("the child server ended before it listened");
            }
            if let Some(a) = l.trim().strip_prefix("ADDR ") {
                break a.parse().unwrap();
            }
        };
        let mut c = Client::connect(addr).await;
        c.hello("control").await;
        // While the child serves, nobody else may take its session.
        let mut busy = opts("unused", speed);
        busy.session = dir.clone();
        busy.resume = true;
        let e = teachbots_web::open_session(&busy).err().expect("refused");
        assert!(format!("{e:#}").contains("is using this session"), "{e:#}");
        let mut last = teach(&mut c, 2.5).await;
        // Read what is already on the socket, so `last` is the newest frame sent.
        while let Some(f) = c.try_next_of("frame", 0.005).await {
            last = f;
        }
        // SIGKILL (std's kill is SIGKILL on Unix), right after the newest frame seen.
        child.kill().unwrap();
        let _ = child.wait();
        let seen = last["t"].as_u64().unwrap();
        let mut o = opts("unused", speed);
        o.session = dir;
        o.resume = true;
        let (core, _, _, res) = teachbots_web::open_session(&o).unwrap();
        let res = res.unwrap();
        let kept = core.world().time_ms();
        let lost_ms = seen.saturating_sub(kept);
        eprintln!(
            "SIGKILL at speed {speed}: newest frame seen at {seen} ms, the log kept {kept} ms \
             ({} lines, {} torn bytes dropped): {lost_ms} ms of teaching lost",
            res.lines, res.dropped_bytes
        );
        assert!(kept > 0);
        assert!(lost_ms <= 1000, "lost {lost_ms} ms of simulated teaching");
    }
}

#[tokio::test]
async fn a_reset_is_logged_and_replayed() {
    let o = opts("reset", 4.0);
    let r = start(o.clone()).await;
    let mut c = Client::connect(r.addr).await;
    c.hello("control").await;
    let before = teach(&mut c, 0.7).await;
    assert!(before["t"].as_u64().unwrap() > 0);
    c.send(r#"{"type":"reset"}"#).await;
    c.next_of("reset", 5.0).await;
    let w = c.next_of("welcome", 5.0).await;
    assert!(
        w["robots"][0]["trail"].as_array().unwrap().len() <= 2,
        "fresh trails"
    );
    teach(&mut c, 0.7).await;
    c.send(r#"{"type":"pause","paused":true}"#).await;
    let mut f = c.next_of("frame", 5.0).await;
    while f["paused"] != true {
        f = c.next_of("frame", 5.0).await;
    }
    r.shutdown().await;
    let log = std::fs::read_to_string(Paths::new(&o.session).log()).unwrap();
    assert_eq!(log.matches(r#"{"ev":"reset"}"#).count(), 1);
    let mut o2 = o;
    o2.resume = true;
    let (core, _, _, _) = teachbots_web::open_session(&o2).unwrap();
    let g = core.frame();
    for k in ["t", "hash", "table", "met", "taught_ms", "cum_reward"] {
        assert_eq!(g[k], f[k], "{k} after resume");
    }
}
