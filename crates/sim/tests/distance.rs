use teachbots_sim::scenario::WallSpec;
use teachbots_sim::world::distance_response;
use teachbots_sim::{Kind, Pose};

use crate::common::{scenario_with, world};

/// The expected reading of sensor `k` with a wall at `x = wall_x`, by the formula of the doc
/// comment, computed independently of the simulator's code path.
fn expected(
    s: &teachbots_sim::Scenario,
    pos: (f64, f64),
    heading_deg: f64,
    k: usize,
    wall_x: f64,
) -> u8 {
    let d = &s.sensors;
    let mut sum = 0.0;
    for ray in 0..d.rays {
        let off = -d.aperture_deg / 2.0 + d.aperture_deg * f64::from(ray) / f64::from(d.rays - 1);
        let a = (heading_deg + d.angles_deg[k] + off).to_radians();
        let (c, sn) = (libm::cos(a), libm::sin(a));
        let ox = pos.0 + c * s.body.radius;
        let _oy = pos.1 + sn * s.body.radius;
        if c > 0.0 {
            let t = (wall_x - ox) / c;
            if (0.0..=d.range).contains(&t) {
                sum += distance_response(t, d.scale, d.max_adc);
            }
        }
    }
    (sum / f64::from(d.rays)).round().clamp(0.0, 255.0) as u8
}

#[test]
fn wall_at_known_distances_gives_the_expected_adc() {
    let mut s = scenario_with(&[(Kind::Target, 4, [100.0, 100.0, 0.0])], true);
    s.world.wall.push(WallSpec {
        from: [120.0, 20.0],
        to: [120.0, 180.0],
    });
    let mut w = world(&s);
    let mut seen = Vec::new();
    for gap in [0.5, 2.0, 4.0, 6.0, 8.0, 12.0, 20.0] {
        let x = 120.0 - s.body.radius - gap;
        w.place(
            0,
            Pose {
                x,
                y: 100.0,
                heading: 0.0,
            },
        )
        .unwrap();
        let got = w.robots()[0].raw().distance;
        for (k, &g) in got.iter().enumerate() {
            assert_eq!(
                g,
                expected(&s, (x, 100.0), 0.0, k, 120.0),
                "gap {gap} sensor {k}"
            );
        }
        seen.push(got[0]);
    }
    // Higher = nearer, and nothing beyond range.
    assert!(seen.windows(2).all(|p| p[0] >= p[1]), "{seen:?}");
    assert!(seen[0] > 150 && *seen.last().unwrap() == 0, "{seen:?}");
    // The brain's proximity trigger (enter 120) fires between 4 and 6 cm.
    assert!(seen[2] >= 90 && seen[3] < 120, "{seen:?}");
}

#[test]
fn sensors_see_robots_and_noise_is_bounded() {
    let s = scenario_with(
        &[
            (Kind::Target, 4, [100.0, 100.0, 0.0]),
            (Kind::Target, 5, [100.0, 110.0, 0.0]), // 2.6 cm gap on the left
        ],
        false,
    );
    let mut w = world(&s);
    let mut left = Vec::new();
    for _ in 0..50 {
        w.place(
            0,
            Pose {
                x: 100.0,
                y: 100.0,
                heading: 0.0,
            },
        )
        .unwrap();
        let d = w.robots()[0].raw().distance;
        left.push(d[2]);
        assert!(d[3] < 15, "right sensor sees only noise: {d:?}");
    }
    let mean = left.iter().map(|&v| f64::from(v)).sum::<f64>() / left.len() as f64;
    assert!(mean > 60.0, "left sensor sees the robot: {left:?}");
    assert!(
        left.iter().any(|&v| v != left[0]),
        "noise varies the reading"
    );
}

/// `World::sightings` splits what a sensor sees by what its rays hit first, and with
/// noise off its mean over the rays is the reading itself.
#[test]
fn sightings_split_walls_from_robots() {
    let mut s = scenario_with(
        &[
            (Kind::Target, 4, [100.0, 100.0, 0.0]),
            (Kind::Target, 5, [100.0, 118.0, 0.0]),
        ],
        true,
    );
    s.world.wall.push(WallSpec {
        from: [112.0, 20.0],
        to: [112.0, 110.0],
    });
    let w = world(&s);
    let seen = w.sightings(0).unwrap();
    let raw = w.robots()[0].raw().distance;
    let rays = f64::from(s.sensors.rays);
    for (k, sight) in seen.iter().enumerate() {
        let mean = (sight.statics + sight.robots) / rays;
        assert_eq!((mean + 0.5) as u8, raw[k], "sensor {k}: {sight:?}");
    }
    // Ahead: the wall, not the robot on the left.
    assert!(seen[0].statics > 0.0 && seen[1].statics > 0.0, "{seen:?}");
    assert_eq!(seen[1].robots, 0.0, "{seen:?}");
    // The left sensor sees the robot beside it.
    assert!(seen[2].robots > 0.0, "{seen:?}");
    assert!(w.sightings(9).is_err());
}
