//! The baseline and the x86-64-v3 copies of the hot loops (`teachbots_sim::lanes`) step every
//! kind of world to the same bits: every robot's readings at every step, and the poses.
//! (In a process of its own: the switch holds for the whole process.)

use teachbots_sim::{Scenario, World, lanes};

/// Each step's readings and outputs of every robot, and the pose hash, for `steps` steps.
fn run(s: &Scenario, steps: usize, parallel: bool) -> Vec<String> {
    let mut w = World::new(s).expect("world");
    w.set_parallel(parallel);
    (0..steps)
        .map(|_| {
            w.step();
            let raws: Vec<_> = w.robots().iter().map(|r| (r.raw(), r.output())).collect();
            format!("{:016x} {raws:?}", w.pose_hash())
        })
        .collect()
}

#[test]
fn both_copies_step_every_world_to_the_same_bits() {
    if !lanes::available() {
        eprintln!("this processor has no x86-64-v3: only the baseline copies run here");
    }
    let worlds = [
        (
            Scenario::builtin("multi-target").expect("scenario"),
            600,
            false,
        ),
        (
            Scenario::builtin("follow-training").expect("scenario"),
            300,
            false,
        ),
        (
            teachbots_sim::bench::scaled(64).expect("scenario"),
            200,
            false,
        ),
        (
            teachbots_sim::bench::scaled(512).expect("scenario"),
            40,
            true,
        ),
    ];
    for (s, steps, parallel) in &worlds {
        lanes::force(false);
        assert_eq!(lanes::in_use(), "baseline");
        let base = run(s, *steps, *parallel);
        lanes::force(true);
        if lanes::available() {
            assert_eq!(lanes::in_use(), "x86-64-v3");
        }
        let v3 = run(s, *steps, *parallel);
        for (t, (a, b)) in base.iter().zip(&v3).enumerate() {
            assert!(a == b, "{}: step {t} differs", s.name);
        }
    }
}
