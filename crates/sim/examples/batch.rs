//! Step a batch of worlds one control step each in turn, on one thread, as one thread of the
//! Python `VecWorld` does: what cachegrind measures for the batch's cache misses.
//!
//! `cargo run --release -p teachbots-sim --example batch -- multi-target 256 60 [seed]`: world
//! `k` is trial `k`; every world steps 100 steps first (out of the window), then `steps` rounds
//! of one step per world. Misses per robot-step are `(M₂ − M₁) / ((N₂ − N₁) · worlds ·
//! robots)` from two runs of different lengths. Prints the wall time per robot-step (so a
//! loaded machine makes it longer; cachegrind's counts are not affected) and an xor of the
//! worlds' pose hashes.

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "multi-target".into());
    let n: u32 = args.next().map_or(256, |s| s.parse().expect("worlds"));
    let steps: u64 = args.next().map_or(60, |s| s.parse().expect("steps"));
    let mut s = teachbots_sim::Scenario::resolve(&name).expect("scenario");
    if let Some(seed) = args.next() {
        s.seed = seed.parse().expect("seed");
    }
    // As the Python `VecWorld` builds them: world 0, then its siblings.
    let first = teachbots_sim::World::new(&s).expect("world");
    let mut worlds: Vec<_> = (0..n)
        .map(|k| {
            let mut w = first.sibling(k).expect("trial");
            w.set_parallel(false);
            for _ in 0..100 {
                w.step();
            }
            w
        })
        .collect();
    let t0 = Instant::now();
    for _ in 0..steps {
        for w in &mut worlds {
            w.step();
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    let robot_steps = steps as f64 * f64::from(n) * worlds[0].robots().len() as f64;
    let h = worlds.iter().fold(0, |h, w| h ^ w.pose_hash());
    println!(
        "{n} worlds × {} robots, {steps} rounds: {:.0} ns per robot-step (wall), hash 0x{h:016x}",
        worlds[0].robots().len(),
        dt * 1e9 / robot_steps
    );
}
