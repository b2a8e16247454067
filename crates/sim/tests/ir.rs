use teachbots_brain::locator::locate;
use teachbots_brain::{NO_ID, Payload};
use teachbots_sim::scenario::{CylinderSpec, WallSpec};
use teachbots_sim::{Kind, Pose, Scenario, World};

use crate::common::{scenario_with, world};

const CX: f64 = 60.0;
const CY: f64 = 100.0;

/// A chaser at (60, 100) facing +x and a target at `d` cm, bearing `deg` (left positive).
fn pair(d: f64, deg: f64, noiseless: bool) -> (Scenario, World) {
    let b = deg.to_radians();
    let s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (
                Kind::Target,
                4,
                [CX + d * libm::cos(b), CY + d * libm::sin(b), 90.0],
            ),
        ],
        noiseless,
    );
    let w = world(&s);
    (s, w)
}

#[test]
fn strength_is_inverse_square_at_each_receiver() {
    for d in [10.0, 25.0, 50.0, 90.0] {
        let (s, w) = pair(d, 0.0, true);
        let k = f64::from(s.pair_cal.k);
        let hs = f64::from(s.pair_cal.half_sep);
        let ch = w.robots()[0].raw().ir.channels();
        assert_eq!(ch.len(), 1);
        assert_eq!(ch[0].carrier, 4);
        let want = (k / (d * d + hs * hs)) as u32;
        // Left receiver (1) at +hs, right at −hs: same distance straight ahead.
        assert_eq!(ch[0].strength, [want, want, 0], "d = {d}");
        assert_eq!(ch[0].payload, Some(Payload::plain(4)));
    }
    // Off to the left: the left receiver is nearer, so louder.
    let (_, w) = pair(40.0, 30.0, true);
    let s = w.robots()[0].raw().ir.channels()[0].strength;
    assert!(s[0] > s[1], "{s:?}");
}

#[test]
fn nothing_is_heard_below_the_floor_or_behind_the_receivers() {
    let (s, _) = pair(100.0, 0.0, true);
    let range = (f64::from(s.pair_cal.k) / s.ir.floor).sqrt();
    assert!(range < 101.0 && range > 99.0);
    let (_, w) = pair(100.5, 0.0, true);
    assert!(
        w.robots()[0].raw().ir.channels().is_empty(),
        "100.5 cm is past the floor"
    );
    let (_, w) = pair(95.0, 0.0, true);
    assert_eq!(w.robots()[0].raw().ir.channels().len(), 1);
    // Behind the chaser: outside both apertures (each faces forward, 90° half-angle).
    let (_, w) = pair(40.0, 150.0, true);
    assert!(w.robots()[0].raw().ir.channels().is_empty());
    // The target (omnidirectional receiver) still hears the chaser behind it.
    assert_eq!(w.robots()[1].raw().ir.channels().len(), 1);
}

#[test]
fn walls_obstacles_and_robots_block_the_line_of_sight() {
    let mut s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (Kind::Target, 4, [CX + 50.0, CY, 0.0]),
            (Kind::Target, 5, [CX, CY + 50.0, 90.0]),
            (Kind::Target, 6, [CX + 35.0, CY - 35.0, 0.0]),
            (Kind::Target, 7, [CX + 40.0, CY + 40.0, 0.0]),
            (Kind::Target, 8, [CX + 20.0, CY + 20.0, 0.0]), // blocks 7
        ],
        true,
    );
    s.world.wall.push(WallSpec {
        from: [CX + 25.0, CY - 5.0],
        to: [CX + 25.0, CY + 5.0],
    }); // blocks 4
    s.world.cylinder.push(CylinderSpec {
        center: [CX + 17.0, CY - 17.0],
        radius: 4.0,
    }); // blocks 6
    let w = world(&s);
    let heard: Vec<u8> = w.robots()[0]
        .raw()
        .ir
        .channels()
        .iter()
        .map(|c| c.carrier)
        .collect();
    // 5 is at 90° left: on the aperture's edge of the left receiver only.
    assert!(!heard.contains(&4), "wall: {heard:?}");
    assert!(!heard.contains(&6), "cylinder: {heard:?}");
    assert!(!heard.contains(&7), "robot 8 stands in the way: {heard:?}");
    assert!(heard.contains(&8), "{heard:?}");
}

#[test]
fn band_pass_keeps_one_channel_per_carrier_the_eight_loudest() {
    // Ten transmitters on an arc in front of the chaser, at growing distances.
    let mut robots = vec![(Kind::Chaser, 0, [CX, CY, 0.0])];
    for k in 0..10u8 {
        // 14° apart: no robot stands within a radius of another's line of sight.
        let b = (-63.0 + 14.0 * f64::from(k)).to_radians();
        let d = 20.0 + 6.0 * f64::from(k);
        robots.push((
            Kind::Target,
            k + 1,
            [CX + d * libm::cos(b), CY + d * libm::sin(b), 0.0],
        ));
    }
    let w = world(&scenario_with(&robots, true));
    let ch = w.robots()[0].raw().ir.channels();
    assert_eq!(ch.len(), teachbots_brain::sense::MAX_CHANNELS);
    let carriers: Vec<u8> = ch.iter().map(|c| c.carrier).collect();
    // The nearest eight (IDs 1..=8), loudest first; 9 and 10 are dropped.
    assert_eq!(carriers, vec![1, 2, 3, 4, 5, 6, 7, 8]);
    for c in ch {
        assert_eq!(c.payload.map(|p| p.from), Some(c.carrier));
    }
}

/// Two transmitters on one carrier add up in that carrier's filter.
#[test]
fn same_carrier_adds_up() {
    let one = world(&scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (Kind::Target, 4, [CX + 30.0, CY, 0.0]),
        ],
        true,
    ));
    let mut s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (Kind::Target, 4, [CX + 30.0, CY, 0.0]),
            (Kind::Target, 5, [CX + 30.0, CY + 20.0, 0.0]),
        ],
        true,
    );
    s.robots[2].id = 4; // programmatic scenarios may share carriers (the TOML check refuses)
    let two = world(&s);
    let a = one.robots()[0].raw().ir.channels()[0].strength[0];
    let ch = two.robots()[0].raw().ir.channels();
    assert_eq!(ch.len(), 1);
    assert!(ch[0].strength[0] > a, "{} vs {a}", ch[0].strength[0]);
}

/// The brain's integer locator recovers distance and bearing from the simulator's strengths:
/// exactly (±1 cm, ±3°) without noise; with the scenario's 1 % strength noise the median
/// error stays within 2 cm and 10° (the 6 cm receiver baseline makes the angle the noisier).
#[test]
fn brain_locator_recovers_distance_and_angle() {
    let mut worst_d: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for d in [20.0, 30.0, 45.0, 60.0, 80.0] {
        for deg in [-50.0, -25.0, -10.0, 0.0, 10.0, 25.0, 50.0] {
            let (s, w) = pair(d, deg, true);
            let ch = w.robots()[0].raw().ir.channels()[0];
            let fix = locate(ch.strength[0], ch.strength[1], &s.pair_cal).unwrap();
            let bearing = libm::asin(f64::from(fix.cos100) / 100.0).to_degrees();
            worst_d = worst_d.max((f64::from(fix.distance) - d).abs());
            worst_a = worst_a.max((bearing - deg).abs());
        }
    }
    println!(
        "locator, no noise: worst |D error| {worst_d} cm, worst |angle error| {worst_a:.2} deg"
    );
    assert!(
        worst_d <= 1.0 && worst_a <= 3.0,
        "{worst_d} cm, {worst_a} deg"
    );

    let (s, mut w) = pair(40.0, 20.0, false);
    let (mut ed, mut ea) = (Vec::new(), Vec::new());
    for _ in 0..101 {
        w.place(
            0,
            Pose {
                x: CX,
                y: CY,
                heading: 0.0,
            },
        )
        .unwrap();
        let ch = w.robots()[0].raw().ir.channels()[0];
        let fix = locate(ch.strength[0], ch.strength[1], &s.pair_cal).unwrap();
        ed.push((f64::from(fix.distance) - 40.0).abs());
        ea.push((libm::asin(f64::from(fix.cos100) / 100.0).to_degrees() - 20.0).abs());
    }
    ed.sort_by(f64::total_cmp);
    ea.sort_by(f64::total_cmp);
    println!(
        "locator, 1 % noise at 40 cm / 20 deg: median |D error| {} cm, median |angle error| {:.1} deg",
        ed[50], ea[50]
    );
    assert!(
        ed[50] <= 2.0 && ea[50] <= 10.0,
        "{} cm, {} deg",
        ed[50],
        ea[50]
    );
}

/// A captured target hears its captor's payload and stops.
#[test]
fn payload_delivery_stops_a_captured_target() {
    let mut s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (Kind::Target, 4, [CX + 25.0, CY, 0.0]),
        ],
        true,
    );
    s.brain.capture_hold_ms = 500;
    let mut w = world(&s);
    // Keep the target still so the chaser holds the goal state.
    w.override_wheels(1, Some(crate::common::STOP)).unwrap();
    w.override_wheels(0, Some(crate::common::STOP)).unwrap();
    for _ in 0..40 {
        w.step();
    }
    assert_eq!(w.captures().len(), 1, "chaser 0 captures target 4");
    assert_eq!(w.captures()[0].target, 4);
    assert!(w.all_captured());
    w.step();
    let t = w.robots()[1].target().unwrap();
    assert_eq!(t.captured_by(), 0);
    assert_eq!(
        w.robots()[1].output().unwrap().motor,
        teachbots_brain::MotorCommand::default()
    );
    assert_ne!(w.robots()[0].chaser().unwrap().captive(), NO_ID);
}

/// The tone model: three rim detectors; a target to the left is loudest on the left
/// detector, and the brain's tone locator sees it as "left".
#[test]
fn tone_model_has_three_receivers_and_the_brain_reads_them() {
    // 30 deg to the left: inside the left detector's sector (50 +- 35 deg) and the middle
    // one's (0 +- 35 deg), outside the right one's.
    let b = 30f64.to_radians();
    let mut s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY, 0.0]),
            (
                Kind::Target,
                4,
                [CX + 30.0 * libm::cos(b), CY + 30.0 * libm::sin(b), 0.0],
            ),
        ],
        true,
    );
    let cal = teachbots_sim::Scenario::builtin("multi-target").unwrap();
    let text = teachbots_sim::Scenario::builtin_text("multi-target").unwrap();
    let tones = Scenario::from_toml(
        &text.replace("model = \"pair\"", "model = \"tones\""),
        "t.toml",
        None,
    )
    .unwrap()
    .brain;
    assert_ne!(tones.sense.model, cal.brain.sense.model);
    s.brain = tones;
    let mut w = world(&s);
    let ch = w.robots()[0].raw().ir.channels()[0];
    let [l, m, r] = ch.strength;
    assert!(l > m && m > 0 && r == 0, "left {l}, middle {m}, right {r}");
    w.override_wheels(0, Some(crate::common::STOP)).unwrap();
    w.override_wheels(1, Some(crate::common::STOP)).unwrap();
    w.step();
    let lights = w.robots()[0].output().unwrap().lights;
    assert!(lights.is_on(teachbots_brain::Lights::LEFT), "{lights:?}");
}

/// Two chasers that hold the same target in the goal state capture it in the same step: the
/// world lists one capture, the lower-indexed chaser's, and a target is never listed twice.
#[test]
fn a_target_is_captured_once_when_two_chasers_take_it_in_one_step() {
    let mut s = scenario_with(
        &[
            (Kind::Chaser, 0, [CX, CY + 3.0, 0.0]),
            (Kind::Chaser, 1, [CX, CY - 3.0, 0.0]),
            (Kind::Target, 4, [CX + 25.0, CY, 0.0]),
        ],
        true,
    );
    s.brain.capture_hold_ms = 500;
    let mut w = world(&s);
    for i in 0..3 {
        w.override_wheels(i, Some(crate::common::STOP)).unwrap();
    }
    let mut reported = Vec::new();
    for _ in 0..60 {
        w.step();
        for i in 0..2 {
            if let Some(t) = w.robots()[i].output().unwrap().report.captured {
                reported.push((w.time_ms(), i, t));
            }
        }
    }
    assert!(reported.len() >= 2, "both chasers capture: {reported:?}");
    assert_eq!(
        reported[0].0, reported[1].0,
        "in the same step: {reported:?}"
    );
    assert_eq!(w.captures().len(), 1, "{:?}", w.captures());
    assert_eq!(w.captures()[0].chaser_index, 0);
    assert_eq!(w.captures()[0].target, 4);
}

/// The built-in multi-target with its built-in tables, seed 11, trial 46: a target was once
/// captured by two chasers one step apart (41.760 s and 41.792 s: the second had not yet
/// heard the first's announcement). Each target is listed once.
#[test]
fn seed_11_trial_46_lists_each_target_once() {
    let mut s = teachbots_sim::Scenario::builtin("multi-target").unwrap();
    s.seed = 11;
    let mut w = world(&s);
    w.reset_trial(46).unwrap();
    for _ in 0..(300_000 / 32) {
        w.step();
    }
    let mut targets: Vec<u8> = w.captures().iter().map(|c| c.target).collect();
    let n = targets.len();
    targets.sort_unstable();
    targets.dedup();
    assert_eq!(targets.len(), n, "{:?}", w.captures());
}
