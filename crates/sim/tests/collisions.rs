use teachbots_sim::scenario::CylinderSpec;
use teachbots_sim::{Kind, Pose};

use crate::common::{FULL, STOP, scenario_with, world};

/// A robot driven at full speed into the arena wall at 36 angles never gets its body through.
#[test]
fn no_tunnelling_into_walls_at_full_speed() {
    let s = scenario_with(&[(Kind::Target, 4, [100.0, 100.0, 0.0])], false);
    let r = s.body.radius;
    let mut w = world(&s);
    w.override_wheels(0, Some(FULL)).unwrap();
    let mut worst = f64::MAX;
    for k in 0..36 {
        let heading = (f64::from(k) * 10.0 + 3.0).to_radians();
        w.place(
            0,
            Pose {
                x: 100.0,
                y: 100.0,
                heading,
            },
        )
        .unwrap();
        for _ in 0..500 {
            w.step();
            let p = w.robots()[0].position();
            let gap = p.x.min(p.y).min(200.0 - p.x).min(200.0 - p.y);
            worst = worst.min(gap);
        }
    }
    // Push-out keeps the centre at least a radius from the wall (up to rounding).
    assert!(
        worst > r - 1e-6,
        "a robot got to {worst} cm of a wall (radius {r})"
    );
}

#[test]
fn no_tunnelling_into_obstacles_or_robots() {
    let mut s = scenario_with(
        &[
            (Kind::Target, 4, [40.0, 100.0, 0.0]),
            (Kind::Target, 5, [160.0, 100.0, 180.0]),
            (Kind::Target, 6, [100.0, 30.0, 90.0]),
        ],
        false,
    );
    s.world.cylinder.push(CylinderSpec {
        center: [100.0, 60.0],
        radius: 6.0,
    });
    let r = s.body.radius;
    let mut w = world(&s);
    for i in 0..3 {
        w.override_wheels(i, Some(FULL)).unwrap();
    }
    let (mut min_rr, mut min_rc) = (f64::MAX, f64::MAX);
    for _ in 0..600 {
        w.step();
        let p: Vec<_> = w.robots().iter().map(|r| r.position()).collect();
        min_rr = min_rr.min((p[0] - p[1]).len());
        min_rc = min_rc.min((p[2] - teachbots_sim::Vec2::new(100.0, 60.0)).len());
    }
    // Robots 0 and 1 meet head-on; robot 2 drives into the cylinder.
    assert!(min_rr > 2.0 * r - 0.05, "robots overlapped: {min_rr}");
    assert!(
        min_rc > r + 6.0 - 1e-6,
        "robot entered the cylinder: {min_rc}"
    );
    assert!(w.robots().iter().all(|r| r.contacts() >= 1));
}

/// Contacts count the start of each touch, not the steps spent touching.
#[test]
fn contact_counting() {
    let s = scenario_with(&[(Kind::Target, 4, [180.0, 100.0, 0.0])], true);
    let mut w = world(&s);
    w.override_wheels(0, Some(FULL)).unwrap();
    for _ in 0..200 {
        w.step(); // drives into the wall at x = 200 and stays pressed against it
    }
    let r = &w.robots()[0];
    assert_eq!(r.contacts(), 1);
    assert!(r.contact_steps() > 100, "{}", r.contact_steps());
    assert!(r.touching());
    // Back off, then hit it again.
    w.override_wheels(
        0,
        Some(teachbots_brain::MotorCommand {
            left: -100,
            right: -100,
        }),
    )
    .unwrap();
    for _ in 0..50 {
        w.step();
    }
    assert!(!w.robots()[0].touching());
    w.override_wheels(0, Some(FULL)).unwrap();
    for _ in 0..100 {
        w.step();
    }
    w.override_wheels(0, Some(STOP)).unwrap();
    w.step();
    assert_eq!(w.robots()[0].contacts(), 2);
}
