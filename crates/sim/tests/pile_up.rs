use teachbots_sim::{Kind, Scenario, World};

use crate::common::scenario_with;

/// Four chasers crowd one target in the south-west corner, each nearer than the follow band's
/// 15 cm: too close, so each stops, and none is in the goal state.
fn pile_up() -> Scenario {
    let t = [10.0, 10.0];
    let around = |dx: f64, dy: f64| {
        let (x, y) = (t[0] + dx, t[1] + dy);
        [x, y, (t[1] - y).atan2(t[0] - x).to_degrees()]
    };
    scenario_with(
        &[
            (Kind::Chaser, 0, around(-1.0, 11.0)),
            (Kind::Chaser, 1, around(6.5, 9.0)),
            (Kind::Chaser, 2, around(9.0, 6.5)),
            (Kind::Chaser, 3, around(11.0, -1.0)),
            (Kind::Target, 4, [t[0], t[1], 225.0]),
        ],
        false,
    )
}

/// Seconds until the target is captured, within `limit_s` (None: never).
fn captured_after(s: &Scenario, limit_s: u64) -> Option<f64> {
    let mut w = World::new(s).unwrap();
    for _ in 0..limit_s * 1000 / 32 {
        w.step();
        if w.all_captured() {
            return Some(w.time_ms() as f64 / 1000.0);
        }
    }
    None
}

/// Without giving way (and without the avoidance's escape), the pile-up never resolves: every
/// chaser keeps its lock on the target, too close to capture it, and the boxed-in target
/// cannot leave. With the brain's defaults (a lock held 20 s without a capture is let go for
/// 10 s), it is captured.
#[test]
fn a_pile_up_around_a_target_in_a_corner_resolves_by_giving_way() {
    let mut s = pile_up();
    let defaults = captured_after(&s, 300);
    s.brain.escape_ms = 0;
    let give_way_only = captured_after(&s, 300);
    s.brain.lock_limit_ms = 0;
    let stuck = captured_after(&s, 300);
    println!(
        "pile-up in a corner: captured after {defaults:?} s with the defaults, {give_way_only:?} with giving way alone, {stuck:?} without either"
    );
    assert_eq!(stuck, None, "the scenario must deadlock without giving way");
    for t in [defaults, give_way_only] {
        let t = t.expect("giving way resolves the pile-up");
        assert!(t <= 120.0, "captured only after {t} s");
    }
}
