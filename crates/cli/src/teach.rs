//! `teachbots teach`: the teaching page (crate `teachbots-web`): parse, validate, serve.

use std::net::IpAddr;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A built-in scenario or a scenario file.
    #[arg(long, default_value = "follow-training")]
    scenario: String,
    /// Port to listen on (0: any free port).
    #[arg(long, default_value_t = 8765, value_parser = crate::num::int(0, u16::MAX))]
    port: u16,
    /// Simulation speed × real time, 0.25 to 4 (the page changes it too).
    #[arg(long, default_value_t = 1.0, value_parser = crate::num::float(0.25, 4.0))]
    speed: f64,
    /// The session folder: log, Q-table checkpoint, learned table
    /// [default: teach-session-<unix time>].
    #[arg(long)]
    session: Option<PathBuf>,
    /// Continue the session in --session exactly where it stopped.
    #[arg(long, requires = "session")]
    resume: bool,
    /// Open the page in the default browser.
    #[arg(long)]
    open: bool,
    /// Listen on this address instead of 127.0.0.1. Anything but the loopback makes the
    /// server print a token that every request must carry.
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Teach the robot program's ELF on a simulated AVR (simavr) in the chaser's controller
    /// slot instead of the simulator's brain (processor in the loop;
    /// firmware/target/<board>-teach.elf: captures and escape off). Needs `--features avr`.
    #[arg(long)]
    firmware: Option<PathBuf>,
}

#[cfg(feature = "avr")]
pub(crate) fn slot(
    elf: Option<PathBuf>,
) -> anyhow::Result<Option<teachbots_web::lesson::ChaserSlot>> {
    let Some(elf) = elf else { return Ok(None) };
    anyhow::ensure!(
        elf.exists(),
        "--firmware {}: no such file (scripts/firmware build makes it)",
        elf.display()
    );
    Ok(Some(teachbots_web::lesson::ChaserSlot(
        std::sync::Arc::new(move |w: &mut teachbots_sim::World, i: usize| {
            let r = w.robot(i)?;
            let (avoid, follow) = (
                *r.avoid_table(),
                r.follow_table()
                    .copied()
                    .unwrap_or_else(teachbots_brain::QTable::zeroed),
            );
            crate::avr::put_chip(w, i, &elf, &avoid, &follow, None)
        }),
    )))
}

#[cfg(not(feature = "avr"))]
pub(crate) fn slot(
    elf: Option<PathBuf>,
) -> anyhow::Result<Option<teachbots_web::lesson::ChaserSlot>> {
    match elf {
        Some(e) => anyhow::bail!("--firmware {}: {}", e.display(), crate::emulate::NO_AVR),
        None => Ok(None),
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let session = a
        .session
        .unwrap_or_else(|| PathBuf::from(format!("teach-session-{}", crate::stamp())));
    let firmware = a.firmware.clone();
    let opts = teachbots_web::Options {
        slot: slot(a.firmware)?,
        scenario: a.scenario,
        bind: a.bind,
        port: a.port,
        speed: a.speed,
        session,
        resume: a.resume,
    };
    let open = a.open;
    if let Some(elf) = &firmware {
        println!(
            "the chaser is {} on a simulated AVR (processor in the loop)",
            elf.display()
        );
    }
    teachbots_web::run(opts, |r| {
        if let Some(res) = &r.resumed {
            println!(
                "resumed {}: {} log lines replayed, simulated {:.1} s{}",
                r.session.display(),
                res.lines,
                res.t_ms as f64 / 1000.0,
                if res.dropped_bytes > 0 {
                    format!(" ({} bytes of a torn last line dropped)", res.dropped_bytes)
                } else {
                    String::new()
                }
            );
        } else {
            println!("session: {}", r.session.display());
        }
        if r.token.is_some() {
            println!("not on the loopback: the page needs the token in this URL");
        }
        println!("teach at {}", r.url);
        println!("(Ctrl-C saves and stops)");
        if open {
            let _ = std::process::Command::new("xdg-open")
                .arg(&r.url)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn();
        }
    })
}
