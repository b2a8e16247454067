//! Step one world a given number of control steps on one thread: what callgrind measures.
//!
//! `cargo run --release -p teachbots-sim --example steps -- multi-target 2000 [seed] [trial]`
//! (or `scaled-N`). Instructions per robot-step are `(I₂ − I₁) / ((N₂ − N₁) · robots)` from two
//! runs of different lengths, so building the world cancels. The pose hash at the end makes
//! two builds easy to compare.

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "multi-target".into());
    let steps: u64 = args.next().map_or(1000, |s| s.parse().expect("steps"));
    let seed: Option<u64> = args.next().map(|s| s.parse().expect("seed"));
    let trial: u32 = args.next().map_or(0, |s| s.parse().expect("trial"));
    let mut s = match name.strip_prefix("scaled-") {
        Some(n) => teachbots_sim::bench::scaled(n.parse().expect("robots")).expect("scenario"),
        None => teachbots_sim::Scenario::resolve(&name).expect("scenario"),
    };
    if let Some(seed) = seed {
        s.seed = seed;
    }
    let mut w = teachbots_sim::World::new(&s).expect("world");
    w.set_parallel(false);
    if trial != 0 {
        w.reset_trial(trial).expect("trial");
    }
    for _ in 0..steps {
        w.step();
    }
    println!(
        "{} robots, {steps} steps, pose hash 0x{:016x}",
        s.robots.len(),
        w.pose_hash()
    );
}
