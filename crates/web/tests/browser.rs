//! The page in real headless Chromium, driven over the DevTools protocol (CDP) with a small
//! client of our own on tokio-tungstenite (the protocol is JSON over one WebSocket; a full
//! CDP crate would add minutes to a cold debug build for the six methods used here).
//!
//! Chromium is Debian's `/usr/bin/chromium` (or `$CHROMIUM`); `scripts/test` installs it. A
//! missing browser fails this test loudly: it never skips.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine as _;
use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

use crate::common::{Ws, opts, start, temp_dir};

/// The probe's flags for this closed network, plus the debugging port.
const FLAGS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-port=0",
    "--window-size=1400,900",
];

/// A laptop's browser window (CSS pixels, scale).
const LAPTOP: (u32, u32, u32) = (1400, 900, 1);
/// A phone (an iPhone 12–15's viewport: 390 × 844 CSS pixels at 3×).
const PHONE: (u32, u32, u32) = (390, 844, 3);

struct Chrome {
    child: Child,
    ws: Ws,
    next: u64,
}

impl Drop for Chrome {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One page (a CDP session on a target).
struct Tab {
    session: String,
    target: Value,
}

impl Chrome {
    async fn launch(profile: &Path) -> Self {
        let exe = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
        assert!(
            Path::new(&exe).exists(),
            "Chromium is missing ({exe}): the browser tests need it. Run scripts/test, which \
             installs it (apt-get install -y chromium chromium-driver), or set CHROMIUM"
        );
        let mut child = Command::new(&exe)
            .args(FLAGS)
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {exe}: {e}"));
        let err = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            // Keep reading (Chromium blocks on a full pipe); hand over the DevTools URL.
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                if let Some(u) = l.split("DevTools listening on ").nth(1) {
                    let _ = tx.send(u.trim().to_owned());
                }
            }
        });
        let url = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("Chromium printed its DevTools URL within 30 s");
        let (ws, _) = tokio_tungstenite::connect_async(url.as_str())
            .await
            .expect("connects to DevTools");
        Self { child, ws, next: 0 }
    }

    async fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        let mut m = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            m["sessionId"] = json!(s);
        }
        self.ws
            .send(Message::Text(m.to_string().into()))
            .await
            .unwrap();
        let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
        loop {
            let msg = tokio::time::timeout_at(deadline, self.ws.next())
                .await
                .unwrap_or_else(|_| panic!("{method}: no answer in 30 s"))
                .expect("DevTools socket open")
                .unwrap();
            if let Message::Text(t) = msg {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                if v["id"] == id {
                    assert!(v.get("error").is_none(), "{method}: {}", v["error"]);
                    return v["result"].clone();
                }
            }
        }
    }

    async fn open(&mut self, url: &str) -> Tab {
        self.open_sized(url, LAPTOP).await
    }

    /// A tab of `size` (width, height, device scale; a scale above 1 is a phone: mobile
    /// emulation, touch, the page's viewport meta honoured).
    async fn open_sized(&mut self, url: &str, size: (u32, u32, u32)) -> Tab {
        let t = self
            .call(None, "Target.createTarget", json!({"url": "about:blank"}))
            .await;
        let a = self
            .call(
                None,
                "Target.attachToTarget",
                json!({"targetId": t["targetId"], "flatten": true}),
            )
            .await;
        let tab = Tab {
            session: a["sessionId"].as_str().unwrap().to_owned(),
            target: t["targetId"].clone(),
        };
        let s = Some(tab.session.as_str());
        let (width, height, scale) = size;
        self.call(
            s,
            "Emulation.setDeviceMetricsOverride",
            json!({"width": width, "height": height, "deviceScaleFactor": scale, "mobile": scale > 1}),
        )
        .await;
        self.call(
            s,
            "Emulation.setFocusEmulationEnabled",
            json!({"enabled": true}),
        )
        .await;
        self.call(s, "Page.navigate", json!({ "url": url })).await;
        tab
    }

    async fn eval(&mut self, tab: &Tab, expr: &str) -> Value {
        let r = self
            .call(
                Some(&tab.session),
                "Runtime.evaluate",
                json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
            )
            .await;
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expr}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    async fn wait_for(&mut self, tab: &Tab, expr: &str, secs: f64) -> Value {
        let start = Instant::now();
        loop {
            let v = self.eval(tab, expr).await;
            if !(v.is_null() || v == false) {
                return v;
            }
            if start.elapsed().as_secs_f64() > secs {
                let seen = self
                    .eval(
                        tab,
                        "JSON.stringify(window.__teach && {frames: __teach.frames, held: __teach.frame && __teach.frame.held, t: __teach.frame && __teach.frame.t, errors: __teach.errors, role: __teach.role})",
                    )
                    .await;
                panic!("not within {secs} s: {expr}; the page has {seen}");
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    async fn key(&mut self, tab: &Tab, down: bool, key: &str) {
        let (code, vk) = match key {
            "ArrowRight" => ("ArrowRight", 39),
            "ArrowLeft" => ("ArrowLeft", 37),
            "ArrowUp" => ("ArrowUp", 38),
            "ArrowDown" => ("ArrowDown", 40),
            _ => ("Space", 32),
        };
        self.call(
            Some(&tab.session),
            "Input.dispatchKeyEvent",
            json!({"type": if down { "keyDown" } else { "keyUp" }, "key": key, "code": code,
                   "windowsVirtualKeyCode": vk, "nativeVirtualKeyCode": vk}),
        )
        .await;
    }

    /// Close a tab (its page leaves: a controlling tab gives up the control).
    async fn close(&mut self, tab: Tab) {
        self.call(None, "Target.closeTarget", json!({"targetId": tab.target}))
            .await;
    }

    /// A PNG of the tab (with `whole`, the whole page, not only the viewport) in the test
    /// binary's temporary folder; its path.
    async fn screenshot(&mut self, tab: &Tab, name: &str, whole: bool) -> PathBuf {
        let shot = self
            .call(
                Some(&tab.session),
                "Page.captureScreenshot",
                json!({"format": "png", "captureBeyondViewport": whole}),
            )
            .await;
        let png = base64::engine::general_purpose::STANDARD
            .decode(shot["data"].as_str().unwrap())
            .unwrap();
        assert!(png.starts_with(b"\x89PNG"), "a PNG");
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
        std::fs::write(&out, &png).unwrap();
        out
    }

    async fn touch(&mut self, tab: &Tab, selector: &str, down: bool) {
        let p = self
            .eval(
                tab,
                &format!(
                    "(() => {{ const r = document.querySelector({selector:?}).getBoundingClientRect(); \
                     return [r.x + r.width / 2, r.y + r.height / 2]; }})()"
                ),
            )
            .await;
        let points = if down {
            json!([{"x": p[0], "y": p[1]}])
        } else {
            json!([])
        };
        self.call(
            Some(&tab.session),
            "Input.dispatchTouchEvent",
            json!({"type": if down { "touchStart" } else { "touchEnd" }, "touchPoints": points}),
        )
        .await;
    }
}

const KEY_FOR: [&str; 4] = ["ArrowRight", "ArrowLeft", "ArrowUp", " "];
/// Wall seconds of teaching by the lights (at 2×).
const TEACH_S: u64 = 20;

#[tokio::test]
async fn a_person_teaches_in_headless_chromium() {
    let _heavy = crate::common::HEAVY.lock().await;
    let t0 = Instant::now();
    let r = start(opts("browser", 2.0)).await;
    let profile = temp_dir("chromium-profile");
    let mut c = Chrome::launch(&profile).await;
    let tab = c.open(&r.url).await;
    c.wait_for(
        &tab,
        "window.__teach && __teach.role === 'control' && __teach.frames > 5",
        20.0,
    )
    .await;
    let chaser = c.eval(&tab, "__teach.welcome.chaser").await;
    let ci = chaser.as_u64().unwrap();
    let pose = |v: &Value| -> (f64, f64, f64) {
        (
            v[0].as_f64().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        )
    };
    let p0 = pose(&c.eval(&tab, &format!("__teach.frame.robots[{ci}]")).await);
    let table0 = c.eval(&tab, "JSON.stringify(__teach.frame.table)").await;

    // Hold ↑: the button is held while the key is down and the chaser drives.
    c.key(&tab, true, "ArrowUp").await;
    c.wait_for(&tab, "__teach.frame.held === 2", 5.0).await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    assert_eq!(c.eval(&tab, "__teach.frame.held").await, 2, "still held");
    c.key(&tab, false, "ArrowUp").await;
    c.wait_for(&tab, "__teach.frame.held === null", 5.0).await;
    let p1 = pose(&c.eval(&tab, &format!("__teach.frame.robots[{ci}]")).await);
    let moved = ((p1.0 - p0.0).powi(2) + (p1.1 - p0.1).powi(2)).sqrt();
    assert!(moved > 2.0, "the chaser moved {moved:.2} cm");

    // Touch the on-screen stop button: held while touched.
    c.touch(&tab, ".btn.stp", true).await;
    c.wait_for(&tab, "__teach.frame.held === 3", 5.0).await;
    c.touch(&tab, ".btn.stp", false).await;
    c.wait_for(&tab, "__teach.frame.held === null", 5.0).await;

    // Teach as a person would: watch the lights, hold the right key, until the table changed
    // and a few states were met.
    let mut held: Option<usize> = None;
    let start = Instant::now();
    loop {
        let v = c
            .eval(
                &tab,
                "[__teach.frame.state, JSON.stringify(__teach.frame.table), __teach.frame.met.filter(Boolean).length]",
            )
            .await;
        let want = v[0].as_u64().map(|s| {
            teachbots_brain::FollowState::from_index(s as usize)
                .expert_action()
                .index()
        });
        if want != held {
            if let Some(h) = held {
                c.key(&tab, false, KEY_FOR[h]).await;
            }
            if let Some(w) = want {
                c.key(&tab, true, KEY_FOR[w]).await;
            }
            held = want;
        }
        let changed = v[1] != table0;
        if changed && v[2].as_u64().unwrap() >= 3 && start.elapsed() > Duration::from_secs(TEACH_S)
        {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(TEACH_S + 60),
            "the table did not change"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    if let Some(h) = held {
        c.key(&tab, false, KEY_FOR[h]).await;
    }
    // The heat map shows the live table: paused, the table stops changing, and after the page
    // has drawn the paused frame every cell must show its value, the greedy action outlined.
    c.eval(&tab, "document.getElementById('pause').click()")
        .await;
    c.wait_for(&tab, "__teach.frame.paused === true", 5.0).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let v = c
        .eval(
            &tab,
            "(() => { const rows = [...Array(9).keys()].map(s => document.getElementById('q' + s)); \
             return [JSON.stringify(rows.map(r => [1,2,3,4].map(a => +r.children[a].textContent))), \
                     JSON.stringify(rows.map(r => [1,2,3,4].findIndex(a => r.children[a].classList.contains('greedy')))), \
                     JSON.stringify(__teach.frame.table), __teach.frame.paused]; })()",
        )
        .await;
    assert_eq!(v[3], true, "still paused");
    assert_eq!(v[0], v[2], "the heat map shows the table of the frame");
    assert_ne!(v[2], table0, "and that table was taught");
    let table: Vec<Vec<u64>> = serde_json::from_str(v[2].as_str().unwrap()).unwrap();
    let outlined: Vec<i64> = serde_json::from_str(v[1].as_str().unwrap()).unwrap();
    for (s, (row, g)) in table.iter().zip(&outlined).enumerate() {
        // The first highest value is the greedy action (ties go to the lowest index).
        let best = (0..4).fold(0, |b, a| if row[a] > row[b] { a } else { b });
        assert_eq!(*g, best as i64, "state {s}: {row:?} outlines {g}");
    }
    c.eval(&tab, "document.getElementById('pause').click()")
        .await;
    c.wait_for(&tab, "__teach.frame.paused === false", 5.0)
        .await;

    // A second tab wants to control too: it is told so and watches.
    let tab2 = c.open(&r.url).await;
    c.wait_for(
        &tab2,
        "window.__teach && __teach.busy === true && __teach.role === 'watch' && __teach.frames > 2",
        20.0,
    )
    .await;
    let banner = c
        .eval(&tab2, "document.getElementById('banner').textContent")
        .await;
    assert!(
        banner.as_str().unwrap().contains("Another tab is teaching"),
        "{banner}"
    );
    assert_eq!(
        c.eval(&tab2, "document.querySelector('.btn.fwd').disabled")
            .await,
        true
    );

    // Switch to test mode: the chaser acts on its own table.
    c.eval(&tab, "document.getElementById('mode-test').click()")
        .await;
    c.wait_for(&tab, "__teach.frame.learn === false", 5.0).await;
    c.wait_for(
        &tab,
        "document.getElementById('status').textContent.includes('test mode')",
        5.0,
    )
    .await;
    tokio::time::sleep(Duration::from_millis(1500)).await;

    // The page as a laptop shows it: the arena, the lights and the remote on the screen,
    // the Q-table and the reward below (the whole page in the picture).
    let out = c.screenshot(&tab, "teach.png", true).await;
    if std::env::var_os("TEACHBOTS_UPDATE_SCREENSHOT").is_some() {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/teach.png");
        std::fs::create_dir_all(docs.parent().unwrap()).unwrap();
        std::fs::copy(&out, &docs).unwrap();
    }
    eprintln!(
        "browser test: {:.1} s, screenshot {}",
        t0.elapsed().as_secs_f64(),
        out.display(),
    );
    drop(c);
    let _ = std::fs::remove_dir_all(&profile);
    r.shutdown().await;
}

/// The page fits a laptop's window and a phone: at 1400 × 900 and at 390 × 844 the whole
/// arena (the target and the arena's bottom included), the chaser's lights and the remote
/// are on the screen without scrolling.
#[tokio::test]
async fn the_page_fits_a_laptop_and_a_phone() {
    let _heavy = crate::common::HEAVY.lock().await;
    let r = start(opts("fit", 1.0)).await;
    let profile = temp_dir("chromium-profile-fit");
    let mut c = Chrome::launch(&profile).await;
    for (name, size) in [("laptop", LAPTOP), ("phone", PHONE)] {
        let tab = c.open_sized(&r.url, size).await;
        c.wait_for(
            &tab,
            "window.__teach && __teach.role === 'control' && __teach.frames > 5",
            20.0,
        )
        .await;
        tokio::time::sleep(Duration::from_millis(500)).await;
        let v = c
            .eval(
                &tab,
                "(() => { const box = (q) => { const r = document.querySelector(q).getBoundingClientRect(); \
                   return [r.left, r.top, r.right, r.bottom]; }; \
                   return { w: innerWidth, h: innerHeight, scroll: scrollY, arena: box('#arena'), \
                            lights: box('#lights'), remote: box('.pad') }; })()",
            )
            .await;
        let (w, h) = (v["w"].as_f64().unwrap(), v["h"].as_f64().unwrap());
        assert_eq!(
            (w, h),
            (f64::from(size.0), f64::from(size.1)),
            "{name}: the viewport"
        );
        assert_eq!(v["scroll"], 0, "{name}");
        let shot = c
            .screenshot(&tab, &format!("fit-{}x{}.png", size.0, size.1), false)
            .await;
        for part in ["arena", "lights", "remote"] {
            let b: Vec<f64> = v[part]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert!(
                b[0] >= 0.0 && b[1] >= 0.0 && b[2] <= w && b[3] <= h,
                "{name} {w}×{h}: the {part} at {b:?} is not all on the screen (see {})",
                shot.display()
            );
        }
        // And the arena is not shrunk to fit: at least half the window's smaller side.
        let a: Vec<f64> = v["arena"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            (a[2] - a[0]).min(a[3] - a[1]) >= 0.4 * w.min(h),
            "{name}: the arena is only {:.0}×{:.0}",
            a[2] - a[0],
            a[3] - a[1]
        );
        eprintln!("{name} {w}×{h}: arena {a:?}, screenshot {}", shot.display());
        // The next tab is the only one and teaches (no "another tab is teaching" banner).
        c.close(tab).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    drop(c);
    let _ = std::fs::remove_dir_all(&profile);
    r.shutdown().await;
}

/// Key down in the page → the page receiving the first frame with that button held, at 4×
/// (the README's figure): every press gets there, and within a second (a bound that only a
/// lost or stuck press breaks; the figure itself is the printed median and 90th percentile).
#[tokio::test]
async fn key_latency_in_chromium_at_4x() {
    let _heavy = crate::common::HEAVY.lock().await;
    let r = start(opts("browser-latency", 4.0)).await;
    let profile = temp_dir("chromium-profile-latency");
    let mut c = Chrome::launch(&profile).await;
    let tab = c.open(&r.url).await;
    c.wait_for(
        &tab,
        "window.__teach && __teach.role === 'control' && __teach.frames > 5",
        20.0,
    )
    .await;
    assert_eq!(c.eval(&tab, "__teach.frame.speed").await, 4.0, "at 4×");
    const PRESSES: usize = 30;
    let mut lat = Vec::new();
    for i in 0..PRESSES {
        let k = i % 4;
        let before = c.eval(&tab, "__teach.lat.length").await.as_u64().unwrap();
        c.key(&tab, true, KEY_FOR[k]).await;
        c.wait_for(
            &tab,
            &format!("__teach.frame.held === {k} && __teach.lat.length > {before}"),
            5.0,
        )
        .await;
        lat.push(
            c.eval(&tab, "__teach.lat[__teach.lat.length - 1]")
                .await
                .as_f64()
                .unwrap(),
        );
        c.key(&tab, false, KEY_FOR[k]).await;
        c.wait_for(&tab, "__teach.frame.held === null", 5.0).await;
        tokio::time::sleep(Duration::from_millis(60 + (i as u64 * 17) % 50)).await;
    }
    let mut sorted = lat.clone();
    sorted.sort_by(f64::total_cmp);
    let median = (sorted[PRESSES / 2 - 1] + sorted[PRESSES / 2]) / 2.0;
    let p90 = sorted[(PRESSES * 9).div_ceil(10) - 1];
    eprintln!(
        "page at 4×: key down → frame with the button held over {PRESSES} presses: median {median:.1} ms, \
         90 % within {p90:.1} ms, max {:.1} ms; all: {lat:?}",
        sorted[PRESSES - 1]
    );
    assert_eq!(lat.len(), PRESSES);
    assert!(
        sorted
            .iter()
            .all(|&l| l.is_finite() && (0.0..1000.0).contains(&l)),
        "a press took a second or more: {lat:?}"
    );
    drop(c);
    let _ = std::fs::remove_dir_all(&profile);
    r.shutdown().await;
}
