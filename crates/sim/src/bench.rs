//! Scaled scenarios for the benchmark: the multi-target world grown to N robots.
//!
//! Why: the speed targets compare the cost per robot-step at N = 8…1024 at constant density,
//! so the arena area and the obstacle count grow with N (2 m × 2 m and 4 obstacles per 8
//! robots, as in `multi-target`), with every other parameter taken from `multi-target.toml`.
//! Carriers repeat above 16 robots (IDs are 4 bits): chaser `i` has ID `i mod 4`, target `i`
//! ID `4 + i mod 4`; receivers add up transmitters on one carrier, as real band-pass
//! filters would.

use teachbots_brain::Mode;

use crate::rng::Noise;
use crate::scenario::{BoxSpec, CylinderSpec, Kind, RobotSpec, Scenario, ScenarioError};
use crate::tables;

/// `multi-target` grown to `n` robots (half chasers), at the same density.
pub fn scaled(n: usize) -> Result<Scenario, ScenarioError> {
    let mut s = Scenario::builtin("multi-target")?;
    let n = n.max(2);
    let side = 200.0 * (n as f64 / 8.0).sqrt();
    s.name = format!("scaled-{n}");
    s.origin = format!("bench:scaled-{n}");
    s.world.width = side;
    s.world.height = side;
    s.world.boxes.clear();
    s.world.cylinder.clear();
    let mut rng = Noise::new(0x5CA1_ED00 ^ n as u64);
    for k in 0..n / 2 {
        let x = 20.0 + rng.uniform() * (side - 40.0);
        let y = 20.0 + rng.uniform() * (side - 40.0);
        if k % 2 == 0 {
            s.world.cylinder.push(CylinderSpec {
                center: [x, y],
                radius: 8.0,
            });
        } else {
            s.world.boxes.push(BoxSpec {
                center: [x, y],
                size: [25.0, 12.0],
                angle_deg: rng.uniform() * 180.0,
            });
        }
    }
    let target_speed = s
        .robots
        .iter()
        .find(|r| r.kind == Kind::Target)
        .and_then(|r| r.max_speed);
    s.robots = (0..n)
        .map(|i| {
            let chaser = i % 2 == 0;
            let k = (i / 2) % 4;
            RobotSpec {
                kind: if chaser { Kind::Chaser } else { Kind::Target },
                id: if chaser { k as u8 } else { 4 + k as u8 },
                pose: None,
                avoid: tables::hand_avoid_table(),
                follow: tables::expert_follow_table(),
                mode: Mode::TEST,
                max_speed: if chaser { None } else { target_speed },
            }
        })
        .collect();
    s.placement.random = true;
    Ok(s)
}
