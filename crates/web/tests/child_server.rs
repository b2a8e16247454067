//! The child server of the SIGKILL test (`tests/session.rs`): a teaching server on a session
//! folder that the test kills with SIGKILL. Built as a binary of this package so the test can
//! start it as a real separate process (`CARGO_BIN_EXE_teachbots-web-test-child`).
//!
//! Usage: `teachbots-web-test-child SESSION_DIR SPEED` — prints `ADDR host:port`, then serves
//! for at most a minute.

use std::net::{IpAddr, Ipv4Addr};
use std::time::Duration;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(dir), Some(speed)) = (args.next(), args.next()) else {
        eprintln!("usage: teachbots-web-test-child SESSION_DIR SPEED");
        std::process::exit(2);
    };
    let Ok(speed) = speed.parse::<f64>() else {
        eprintln!("SPEED {speed:?} is not a number");
        std::process::exit(2);
    };
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("runtime: {e}");
            std::process::exit(1);
        }
    };
    rt.block_on(async {
        let o = teachbots_web::Options {
            scenario: "follow-training".into(),
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: 0,
            speed,
            session: dir.into(),
            resume: false,
            slot: None,
        };
        match teachbots_web::start(o).await {
            Ok(r) => {
                println!("ADDR {}", r.addr);
                // Never more than a minute, whatever happens to the parent.
                tokio::time::sleep(Duration::from_secs(60)).await;
            }
            Err(e) => {
                eprintln!("start: {e}");
                std::process::exit(1);
            }
        }
    });
}
