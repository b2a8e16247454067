use teachbots_sim::scenario::CylinderSpec;
use teachbots_sim::scenario::spec::BoxSpec;
use teachbots_sim::{Pose, SimError, Vec2, World};

/// The built-in multi-target scenario with one wide, turned box and a wide cylinder: a
/// quarter of the floor is inside an obstacle.
fn crowded() -> teachbots_sim::Scenario {
    let mut s = teachbots_sim::Scenario::builtin("multi-target").unwrap();
    s.world.boxes = vec![BoxSpec {
        center: [60.0, 60.0],
        size: [60.0, 40.0],
        angle_deg: 30.0,
    }];
    s.world.cylinder = vec![CylinderSpec {
        center: [140.0, 140.0],
        radius: 25.0,
    }];
    s.world.wall.clear();
    s
}

/// Inside the box: left of each of its counter-clockwise edges.
fn in_box(b: &BoxSpec, p: Vec2) -> bool {
    let c = teachbots_sim::world::box_corners(b.center, b.size, b.angle_deg);
    (0..4).all(|i| (c[(i + 1) % 4] - c[i]).cross(p - c[i]) > 0.0)
}

/// Random placement never starts a robot inside a box or a cylinder, whose insides the static
/// shapes (four segments for a box) do not show.
#[test]
fn random_placement_keeps_out_of_wide_obstacles() {
    let s = crowded();
    let mut w = World::new(&s).unwrap();
    let r = s.body.radius;
    for trial in 0..200 {
        w.reset_trial(trial).unwrap();
        for (i, robot) in w.robots().iter().enumerate() {
            let p = robot.position();
            assert!(
                !in_box(&s.world.boxes[0], p),
                "trial {trial}: robot {i} starts inside the box at {p:?}"
            );
            let c = &s.world.cylinder[0];
            let d = (p - Vec2::new(c.center[0], c.center[1])).len();
            assert!(
                d >= c.radius + r,
                "trial {trial}: robot {i} in the cylinder"
            );
            assert!(w.free_at(p, 0.0), "trial {trial}: robot {i} not free");
        }
    }
}

/// `place` refuses a spot inside a box, inside a cylinder, across a wall or outside the arena,
/// and moves nothing; a free spot is taken.
#[test]
fn place_refuses_a_spot_no_robot_can_take() {
    let s = crowded();
    let mut w = World::new(&s).unwrap();
    let before = w.robots()[0].position();
    for (x, y) in [
        (60.0, 60.0),
        (140.0, 140.0),
        (1.0, 100.0),
        (-50.0, 10.0),
        (f64::NAN, 5.0),
    ] {
        let e = w.place(0, Pose { x, y, heading: 0.0 }).unwrap_err();
        assert!(matches!(e, SimError::NotFree { index: 0, .. }), "{e}");
        assert!(e.to_string().contains("cannot put robot 0"), "{e}");
        assert_eq!(w.robots()[0].position(), before, "nothing moved");
    }
    w.place(
        0,
        Pose {
            x: 150.0,
            y: 40.0,
            heading: 0.0,
        },
    )
    .unwrap();
    assert_eq!(w.robots()[0].position(), Vec2::new(150.0, 40.0));
}
