//! `teachbots bench brain`: the cost of one chaser control step.
//!
//! The step measured is the whole firmware loop body: sense (four proximity triggers, the
//! integer locator on the loudest uncaptured target, four follow triggers), learn (Algorithm 2
//! on the previous transition, or Algorithm 1 on avoidance steps), decide (teacher advice,
//! roulette or greedy) and capture bookkeeping. Inputs are 1,024 precomputed readings of a
//! target circling the chaser at 8–120 cm (80 % of steps) and of walls (20 %), so every branch
//! is taken.
//!
//! Two figures: wall-clock ns per step (median of repeats; noisy on a shared machine) and,
//! when valgrind is installed, **instructions per step** counted by callgrind — repeatable to
//! the instruction. Callgrind runs this same binary twice (`bench brain --run-steps N`) with
//! N₁ and N₂ steps; `(I₂ − I₁)/(N₂ − N₁)` removes start-up and set-up cost exactly.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context as _, bail};
use teachbots_brain::{
    ChaserBrain, DEFAULT_CONFIG, FollowAction, FollowState, IrChannel, Mode, Raw, SensorModel,
    XorShift32,
};

/// Readings for the benchmark loop.
fn workload() -> Vec<(Raw, Option<FollowAction>)> {
    let SensorModel::Pair(cal) = DEFAULT_CONFIG.sense.model else {
        unreachable!("the default model is the receiver pair")
    };
    let d = f64::from(cal.half_sep);
    let k = f64::from(cal.k);
    let mut rng = XorShift32::new(12345);
    (0..1024)
        .map(|i| {
            let mut raw = Raw::default();
            if i % 5 == 4 {
                raw.distance = [rng.next_u16() as u8, rng.next_u16() as u8, 30, 200];
            } else {
                let dist = 8.0 + f64::from(rng.below(1120)) / 10.0;
                let bearing = (f64::from(rng.below(1700)) / 10.0 - 85.0).to_radians();
                let (x, y) = (-dist * bearing.sin(), dist * bearing.cos());
                let l1 = (x + d).powi(2) + y * y;
                let l2 = (x - d).powi(2) + y * y;
                let _ = raw.ir.push(IrChannel {
                    carrier: 4 + (i % 3) as u8,
                    strength: [(k / l1) as u32, (k / l2) as u32, 0],
                    payload: None,
                });
            }
            let advice = FollowAction::from_index(rng.below(4).into());
            (raw, advice)
        })
        .collect()
}

/// Run `n` learning-mode chaser steps over the workload; returns a checksum of the outputs.
fn run_steps(n: u64, work: &[(Raw, Option<FollowAction>)]) -> u64 {
    let follow = teachbots_tables::expert_follow_table();
    let mut brain = ChaserBrain::new(0, Default::default(), follow);
    brain.mode = Mode {
        learn_avoid: true,
        learn_follow: true,
    };
    let mut rng = XorShift32::new(7);
    let mut sum = 0_u64;
    let len = work.len() as u64;
    for t in 0..n {
        let (raw, advice) = &work[(t % len) as usize];
        let out = brain.step(
            (t as u32).wrapping_mul(32),
            black_box(raw),
            *advice,
            &DEFAULT_CONFIG,
            &mut rng,
        );
        sum = sum.wrapping_add(out.motor.left as u64 ^ u64::from(out.report.state));
    }
    black_box(sum ^ u64::from(brain.follow_table().max(FollowState::GOAL.index())))
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
    /// Internal: only run this many steps (what callgrind measures).
    #[arg(long, hide = true, value_parser = crate::num::int(0, u64::MAX))]
    run_steps: Option<u64>,
}

struct Figures {
    ns_per_step: f64,
    instructions_per_step: Option<f64>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let work = workload();
    if let Some(n) = a.run_steps {
        println!("{}", run_steps(n, &work));
        return Ok(());
    }
    // Wall clock: median of 9 repeats of 200,000 steps.
    let mut ns: Vec<f64> = (0..9)
        .map(|_| {
            let t0 = Instant::now();
            black_box(run_steps(200_000, &work));
            t0.elapsed().as_nanos() as f64 / 200_000.0
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    let fig = Figures {
        ns_per_step: ns[ns.len() / 2],
        instructions_per_step: callgrind_per_step().ok(),
    };
    let ram = teachbots_brain::CHASER_RAM_BYTES;
    let (raw, raw_avr, step_avr) = (
        teachbots_brain::RAW_BYTES,
        teachbots_brain::RAW_BYTES_AVR,
        teachbots_brain::CHASER_STEP_RAM_BYTES_AVR,
    );
    if a.json {
        println!(
            "[{{\"bench\":\"brain\",\"ns_per_step\":{:.2},\"instructions_per_step\":{},\"ram_bytes\":{ram},\"raw_bytes\":{raw},\"raw_bytes_avr\":{raw_avr},\"step_ram_bytes_avr\":{step_avr}}}]",
            fig.ns_per_step,
            fig.instructions_per_step
                .map(|v| format!("{v:.1}"))
                .unwrap_or_else(|| "null".into())
        );
    } else {
        println!("teachbots bench brain: one chaser control step (learning mode, x86-64)");
        println!("machine: {}", crate::bench::cpu_model());
        println!("{:<34} {:>12}", "figure", "value");
        println!(
            "{:<34} {:>12.1}",
            "wall time, ns/step (median of 9)", fig.ns_per_step
        );
        match fig.instructions_per_step {
            Some(v) => println!("{:<34} {:>12.1}", "instructions/step (callgrind)", v),
            None => println!(
                "{:<34} {:>12}",
                "instructions/step (callgrind)", "no valgrind"
            ),
        }
        println!("{:<34} {:>12}", "RAM state, bytes (budget 128)", ram);
        println!("{:<34} {:>12}", "RAM readings (Raw), bytes here", raw);
        println!("{:<34} {:>12}", "RAM readings (Raw), bytes on AVR", raw_avr);
        println!(
            "{:<34} {:>12}",
            "RAM per step on AVR (of 512), bytes", step_avr
        );
    }
    Ok(())
}

/// Instructions per step from two callgrind runs of this binary.
fn callgrind_per_step() -> anyhow::Result<f64> {
    let exe = std::env::current_exe().context("finding this program")?;
    let count = |n: u64| -> anyhow::Result<u64> {
        let out = Command::new("valgrind")
            .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
            .arg(&exe)
            .args(["bench", "brain", "--run-steps", &n.to_string()])
            .output()
            .context("running valgrind")?;
        let err = String::from_utf8_lossy(&out.stderr);
        let line = err
            .lines()
            .find(|l| l.contains("Collected :"))
            .context("callgrind printed no total")?;
        let total = line
            .rsplit(':')
            .next()
            .unwrap_or("")
            .trim()
            .replace(',', "");
        total.parse().with_context(|| format!("reading {line:?}"))
    };
    let (n1, n2) = (2_000_u64, 52_000_u64);
    let (i1, i2) = (count(n1)?, count(n2)?);
    if i2 <= i1 {
        bail!("callgrind counts did not grow with the step count");
    }
    Ok((i2 - i1) as f64 / (n2 - n1) as f64)
}
