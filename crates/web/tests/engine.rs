//! The engine thread under a stream of messages that do not step: it must go on stepping,
//! appending the log and writing checkpoints at the paced rate.

use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use tokio_tungstenite::tungstenite::Message;

use crate::common::{Client, opts, start};

/// What a storm did: messages sent, steps logged meanwhile, the longest wall time in which
/// the log on disk did not grow.
struct Storm {
    sent: u64,
    grown: usize,
    longest_gap: Duration,
    wall: f64,
}

/// Each tab sends its two messages in turn, with `pause` between two (None: back to back), for
/// `secs` of wall time (reading
/// the replies as they come, so the server is never held up by a full socket), while the log
/// file is watched.
async fn storm(
    tabs: Vec<(Client, [&'static str; 2])>,
    pause: Option<Duration>,
    log: &Path,
    secs: f64,
) -> Storm {
    let lines = || {
        std::fs::read_to_string(log)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let length = Duration::from_secs_f64(secs);
    let mut senders = Vec::new();
    for (c, msgs) in tabs {
        let (mut tx, mut rx) = c.ws.split();
        senders.push(tokio::spawn(async move {
            let until = Instant::now() + length;
            let reader = tokio::spawn(async move { while rx.next().await.is_some() {} });
            let mut sent = 0_u64;
            while Instant::now() < until {
                let msg = msgs[sent as usize % 2];
                if tx.send(Message::Text(msg.into())).await.is_err() {
                    break;
                }
                sent += 1;
                match pause {
                    // Back to back: the engine's queue never runs dry.
                    None => tokio::task::yield_now().await,
                    // Gentler: still many a control step, without the test's own clients
                    // taking the CPU from the engine on a loaded machine.
                    Some(p) => tokio::time::sleep(p).await,
                }
            }
            reader.abort();
            sent
        }));
    }
    let t0 = Instant::now();
    let first = lines();
    let (mut last_n, mut last_growth, mut longest_gap) = (first, t0, Duration::ZERO);
    while t0.elapsed() < length {
        tokio::time::sleep(Duration::from_millis(20)).await;
        let n = lines();
        if n > last_n {
            longest_gap = longest_gap.max(last_growth.elapsed());
            last_n = n;
            last_growth = Instant::now();
        }
    }
    longest_gap = longest_gap.max(last_growth.elapsed());
    let mut sent = 0;
    for s in senders {
        sent += s.await.expect("a sender");
    }
    Storm {
        sent,
        grown: last_n - first,
        longest_gap,
        wall: t0.elapsed().as_secs_f64(),
    }
}

/// The teaching tab drags the speed slider back and forth between 1× and 2× (a speed message
/// each time, back to back), then three watching tabs say `hello` about once a millisecond
/// each, each storm for
/// 1.5 s of wall time. The log on disk must keep growing (it is appended at least every
/// 100 ms) at no less than half of 1× (a loaded machine may fall behind, never to a stop).
/// Before the fix every message that did not step skipped the step, the flush and the
/// checkpoint, and a speed message restarted the pacer: under the slider the log stopped
/// growing (measured: 5 steps in 2 s), and the hellos slowed it.
#[tokio::test]
async fn a_stream_of_messages_that_do_not_step_does_not_starve_the_simulation() {
    let _heavy = crate::common::HEAVY.lock().await;
    let o = opts("message-storm", 1.0);
    let log = teachbots_web::session::Paths::new(&o.session).log();
    // The server on a thread and runtime of its own, as in `teachbots teach` (here the test's
    // clients would otherwise take turns with it on one thread).
    let (addr_tx, addr_rx) = std::sync::mpsc::channel::<SocketAddr>();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("a runtime");
        rt.block_on(async move {
            let r = start(o).await;
            addr_tx.send(r.addr).expect("the test waits");
            let _ = stop_rx.await;
            r.shutdown().await;
        });
    });
    let addr = addr_rx.recv().expect("the server starts");
    let mut control = Client::connect(addr).await;
    control.hello("control").await;
    let slider = [
        r#"{"type":"speed","value":1}"#,
        r#"{"type":"speed","value":2}"#,
    ];
    let speeds = storm(vec![(control, slider)], None, &log, 1.5).await;
    let mut watchers = Vec::new();
    for _ in 0..3 {
        let hello = r#"{"type":"hello","role":"watch"}"#;
        watchers.push((Client::connect(addr).await, [hello; 2]));
    }
    let hellos = storm(watchers, Some(Duration::from_micros(500)), &log, 1.5).await;
    let _ = stop_tx.send(());
    server.join().expect("the server thread");
    for (what, s) in [("speed changes", &speeds), ("hellos", &hellos)] {
        let at_1x = s.wall * 1000.0 / 32.0;
        eprintln!(
            "{} {what} in {:.1} s: the log grew by {} steps (at 1x {at_1x:.0}), longest wall \
             time without growth {} ms",
            s.sent,
            s.wall,
            s.grown,
            s.longest_gap.as_millis()
        );
        assert!(s.sent > 100, "too few {what} to test anything: {}", s.sent);
        assert!(
            s.grown as f64 >= at_1x / 2.0,
            "{what}: only {} steps logged in {:.1} s",
            s.grown,
            s.wall
        );
        assert!(
            s.longest_gap <= Duration::from_millis(600),
            "{what}: the log did not grow for {} ms",
            s.longest_gap.as_millis()
        );
    }
}
