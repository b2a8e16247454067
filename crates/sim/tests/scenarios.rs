use teachbots_brain::Behaviour;
use teachbots_sim::{Kind, Scenario, World};

/// follow-training with the expert follow table: after 2 minutes the chaser is still within
/// 40 cm of its target, was within 35 cm of it 90 % of the time, and followed (rather than
/// searched) most of the time.
#[test]
fn expert_chaser_keeps_up_with_its_target_in_follow_training() {
    let s = Scenario::builtin("follow-training").unwrap();
    let mut w = World::new(&s).unwrap();
    let (mut near, mut following, mut states) = (0u32, 0u32, [0u32; 9]);
    let ticks = 120_000 / 32;
    for _ in 0..ticks {
        w.step();
        let (c, t) = (&w.robots()[0], &w.robots()[1]);
        near += u32::from((c.position() - t.position()).len() < 35.0);
        let r = c.output().unwrap().report;
        if r.behaviour == Behaviour::Follow {
            following += 1;
            states[r.state as usize] += 1;
        }
    }
    let d = (w.robots()[0].position() - w.robots()[1].position()).len();
    let visited = states.iter().filter(|&&n| n > 0).count();
    println!(
        "follow-training, 120 s: final gap {d:.1} cm, within 35 cm {:.0} % of the time, following {:.0} %, follow states visited {visited}/9 {states:?}",
        100.0 * f64::from(near) / f64::from(ticks),
        100.0 * f64::from(following) / f64::from(ticks)
    );
    assert!(d < 40.0, "final gap {d}");
    assert!(f64::from(near) > 0.9 * f64::from(ticks));
    assert!(f64::from(following) > 0.8 * f64::from(ticks));
    assert!(
        visited >= MIN_STATES,
        "only {visited} follow states: {states:?}"
    );
}

/// The follow states the expert chaser meets in follow-training in 2 minutes when the target
/// only wanders by its own avoidance (measured: 5 of 9, right/close, right/ok, centre/close,
/// centre/ok and a few steps of left/ok: a chaser faster than its target keeps up, and its
/// gentle turns keep the target inside the wide centre band). That an ordinary environment
/// misses states is the paper's point; the lab's training target (cruise, sprint, stop, turn,
/// relocation: `teachbots_lab::loops::TargetDrive`) brings all nine, which the lab's tests and
/// E5 check.
const MIN_STATES: usize = 4;

/// multi-target: chasers capture targets, and a captured target stops.
#[test]
fn chasers_capture_targets_in_multi_target() {
    let s = Scenario::builtin("multi-target").unwrap();
    let mut w = World::new(&s).unwrap();
    let mut total = 0;
    for trial in 0..2 {
        w.reset_trial(trial).unwrap();
        for _ in 0..(240_000 / 32) {
            w.step();
        }
        let caps = w.captures();
        println!(
            "trial {trial}: {} captures at {:?} s",
            caps.len(),
            caps.iter()
                .map(|c| c.time_ms as f64 / 1000.0)
                .collect::<Vec<_>>()
        );
        total += caps.len();
        for c in caps {
            let i = w.index_of(c.target).unwrap();
            let t = &w.robots()[i];
            assert_eq!(t.kind(), Kind::Target);
            assert_eq!(t.target().unwrap().captured_by(), c.chaser);
            assert!(
                t.speed().abs() < 0.5,
                "captured target {} still moves",
                c.target
            );
        }
        // Each target is captured at most once (sorted first: `dedup` only drops neighbours,
        // so captures of 5, 6, 5 would pass unsorted).
        let mut ids: Vec<u8> = caps.iter().map(|c| c.target).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), caps.len(), "a target captured twice: {caps:?}");
    }
    // Measured: 4 + 4 (all targets, both trials).
    assert!(total >= 6, "{total} captures in 2 trials of 4 minutes");
}
