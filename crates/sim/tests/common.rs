use teachbots_brain::{Mode, MotorCommand};
use teachbots_sim::scenario::RobotSpec;
use teachbots_sim::{Kind, Scenario, World, tables};

/// The multi-target scenario emptied: no obstacles, the given robots at fixed poses, and
/// optionally every noise source off.
pub fn scenario_with(robots: &[(Kind, u8, [f64; 3])], noiseless: bool) -> Scenario {
    let mut s = Scenario::builtin("multi-target").unwrap();
    s.world.boxes.clear();
    s.world.cylinder.clear();
    s.world.wall.clear();
    s.placement.random = false;
    if noiseless {
        s.dynamics.speed_noise = 0.0;
        s.sensors.noise = 0.0;
        s.ir.noise = 0.0;
    }
    s.robots = robots
        .iter()
        .map(|&(kind, id, pose)| RobotSpec {
            kind,
            id,
            pose: Some(pose),
            avoid: tables::hand_avoid_table(),
            follow: tables::expert_follow_table(),
            mode: Mode::TEST,
            max_speed: None,
        })
        .collect();
    s
}

pub fn world(s: &Scenario) -> World {
    World::new(s).unwrap()
}

pub const FULL: MotorCommand = MotorCommand {
    left: 100,
    right: 100,
};
pub const STOP: MotorCommand = MotorCommand { left: 0, right: 0 };
