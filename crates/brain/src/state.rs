//! States, actions and rewards of the two behaviours: pure conversions, tested with fixtures.

/// An action of the avoidance behaviour, in the paper's order (the table's column order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum AvoidAction {
    /// Turn right on the spot.
    TurnRight = 0,
    /// Turn left on the spot.
    TurnLeft = 1,
    /// Drive forward.
    Forward = 2,
}

impl AvoidAction {
    /// All actions in column order.
    pub const ALL: [AvoidAction; 3] = [Self::TurnRight, Self::TurnLeft, Self::Forward];

    /// The action of column `i` (None past the last).
    pub const fn from_index(i: usize) -> Option<Self> {
        match i {
            0 => Some(Self::TurnRight),
            1 => Some(Self::TurnLeft),
            2 => Some(Self::Forward),
            _ => None,
        }
    }

    /// The column index.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// An action of the follow behaviour, in the paper's order (the table's column order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FollowAction {
    /// Turn right on the spot.
    TurnRight = 0,
    /// Turn left on the spot.
    TurnLeft = 1,
    /// Drive forward.
    Forward = 2,
    /// Stop.
    Stop = 3,
}

impl FollowAction {
    /// All actions in column order.
    pub const ALL: [FollowAction; 4] = [Self::TurnRight, Self::TurnLeft, Self::Forward, Self::Stop];

    /// The action of column `i` (None past the last).
    pub const fn from_index(i: usize) -> Option<Self> {
        match i {
            0 => Some(Self::TurnRight),
            1 => Some(Self::TurnLeft),
            2 => Some(Self::Forward),
            3 => Some(Self::Stop),
            _ => None,
        }
    }

    /// The column index.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// A short lowercase name (`right`, `left`, `forward`, `stop`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::TurnRight => "right",
            Self::TurnLeft => "left",
            Self::Forward => "forward",
            Self::Stop => "stop",
        }
    }
}

/// Avoidance state: four binary distance sensors packed as bits →16 states.
///
/// Bit 0 front-left, bit 1 front-right, bit 2 left, bit 3 right. State 0 is "nothing near".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct AvoidState(u8);

impl AvoidState {
    /// Number of states.
    pub const COUNT: usize = 16;
    /// Bit of the front-left sensor.
    pub const FRONT_LEFT: u8 = 1;
    /// Bit of the front-right sensor.
    pub const FRONT_RIGHT: u8 = 2;
    /// Bit of the left sensor.
    pub const LEFT: u8 = 4;
    /// Bit of the right sensor.
    pub const RIGHT: u8 = 8;

    /// From the four sensor triggers.
    pub const fn from_sensors(
        front_left: bool,
        front_right: bool,
        left: bool,
        right: bool,
    ) -> Self {
        Self(front_left as u8 | (front_right as u8) << 1 | (left as u8) << 2 | (right as u8) << 3)
    }

    /// From a table index (the low four bits are kept).
    pub const fn from_index(i: u8) -> Self {
        Self(i & 0x0F)
    }

    /// The table row.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// Whether either front sensor is on.
    pub const fn front_blocked(self) -> bool {
        self.0 & (Self::FRONT_LEFT | Self::FRONT_RIGHT) != 0
    }

    /// Whether no sensor is on.
    pub const fn clear(self) -> bool {
        self.0 == 0
    }
}

/// The avoidance reward (ours: the paper does not print one). In units that the compact update
/// multiplies by `m` (3 by default):
///
/// * `−2` when the state reached has a front sensor on (an obstacle straight ahead),
/// * `+1` for driving forward into a state with the front clear,
/// * `+1` for a turn that cleared the front (the state left had a front sensor on),
/// * `−2` for turning while the front was and stays clear (wasted motion).
///
/// The punishments are `−6` after scaling, larger than the largest step bonus (`+4`), so a bad
/// action loses value even in a well-trained neighbourhood; turning in open space therefore
/// decays to 0 instead of tying with forward at `Q_MAX`.
pub const fn avoid_reward(from: AvoidState, action: AvoidAction, to: AvoidState) -> i8 {
    if to.front_blocked() {
        -2
    } else {
        match action {
            AvoidAction::Forward => 1,
            AvoidAction::TurnLeft | AvoidAction::TurnRight => {
                if from.front_blocked() {
                    1
                } else {
                    -2
                }
            }
        }
    }
}

/// One of the three levels of an error: `-1`, `0` or `+1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(i8)]
pub enum Level {
    /// Below the minimum (angle: target to the right; distance: too close).
    Low = -1,
    /// Inside the band.
    #[default]
    Ok = 0,
    /// Above the maximum (angle: target to the left; distance: too far).
    High = 1,
}

impl Level {
    /// `-1`, `0` or `1`.
    pub const fn value(self) -> i8 {
        self as i8
    }

    /// Weight `|P|`.
    pub const fn weight(self) -> u8 {
        match self {
            Self::Ok => 0,
            _ => 1,
        }
    }

    const fn offset(self) -> u8 {
        match self {
            Self::Low => 0,
            Self::Ok => 1,
            Self::High => 2,
        }
    }

    const fn from_offset(o: u8) -> Self {
        match o {
            0 => Self::Low,
            1 => Self::Ok,
            _ => Self::High,
        }
    }
}

/// Follow state `(P_θ, P_d)`: angle error (High = target to the left of the heading, Low = to
/// the right) and distance error (High = too far, Low = too close) → 9 states.
///
/// Row index `3·(P_θ+1) + (P_d+1)`; the goal state `(0, 0)` is row 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct FollowState {
    /// Angle error `P_θ`.
    pub angle: Level,
    /// Distance error `P_d`.
    pub distance: Level,
}

impl FollowState {
    /// Number of states.
    pub const COUNT: usize = 9;
    /// The goal state (no error), row 4.
    pub const GOAL: FollowState = FollowState {
        angle: Level::Ok,
        distance: Level::Ok,
    };

    /// The four states with both errors (weight 2): right/close, right/far, left/close,
    /// left/far (rows 0, 2, 6, 8). Only the state-weight reward tells them from the others
    /// (the plain reward punishes halving a double error as much as making it).
    pub const DOUBLE_ERRORS: [FollowState; 4] = [
        Self::new(Level::Low, Level::Low),
        Self::new(Level::Low, Level::High),
        Self::new(Level::High, Level::Low),
        Self::new(Level::High, Level::High),
    ];

    /// All nine states in row order.
    pub const ALL: [FollowState; 9] = [
        Self::from_index(0),
        Self::from_index(1),
        Self::from_index(2),
        Self::from_index(3),
        Self::from_index(4),
        Self::from_index(5),
        Self::from_index(6),
        Self::from_index(7),
        Self::from_index(8),
    ];

    /// From the two levels.
    pub const fn new(angle: Level, distance: Level) -> Self {
        Self { angle, distance }
    }

    /// The table row.
    pub const fn index(self) -> usize {
        (self.angle.offset() as usize)
            .saturating_mul(3)
            .saturating_add(self.distance.offset() as usize)
    }

    /// From a table row (rows past 8 read as row 8).
    pub const fn from_index(i: usize) -> Self {
        let i = if i > 8 { 8 } else { i };
        Self {
            angle: Level::from_offset((i / 3) as u8),
            distance: Level::from_offset((i % 3) as u8),
        }
    }

    /// The state weight `|P_θ| + |P_d|` (0, 1 or 2).
    pub const fn weight(self) -> u8 {
        self.angle.weight().saturating_add(self.distance.weight())
    }

    /// Whether this is the goal state.
    pub const fn is_goal(self) -> bool {
        self.weight() == 0
    }

    /// Whether the target is too close (whatever the angle): the "too close" light.
    pub const fn is_too_close(self) -> bool {
        matches!(self.distance, Level::Low)
    }

    /// A short label such as `left/far` or `centre/ok`.
    pub const fn label(self) -> &'static str {
        match self.index() {
            0 => "right/close",
            1 => "right/ok",
            2 => "right/far",
            3 => "centre/close",
            4 => "centre/ok",
            5 => "centre/far",
            6 => "left/close",
            7 => "left/ok",
            _ => "left/far",
        }
    }

    /// The action a good teacher picks in this state (the scripted expert): turn towards the
    /// target when the angle is off; otherwise stop when too close and drive forward when in the
    /// band or too far (the target keeps wandering, so the goal state calls for keeping pace).
    pub const fn expert_action(self) -> FollowAction {
        match (self.angle, self.distance) {
            (Level::High, _) => FollowAction::TurnLeft,
            (Level::Low, _) => FollowAction::TurnRight,
            (Level::Ok, Level::Low) => FollowAction::Stop,
            (Level::Ok, _) => FollowAction::Forward,
        }
    }
}

/// How the follow reward is computed (the E5 switch).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FollowReward {
    /// The paper's state-weight reward: `2` if `w = 0`, `1` if `w = 1`, `−1` otherwise.
    StateWeight,
    /// The plain reward of the compact method: `+1` in the goal state, `−1` anywhere else,
    /// so halving a double error earns nothing.
    Plain,
}

/// The follow reward for reaching `to`.
pub const fn follow_reward(kind: FollowReward, to: FollowState) -> i8 {
    match kind {
        FollowReward::StateWeight => match to.weight() {
            0 => 2,
            1 => 1,
            _ => -1,
        },
        FollowReward::Plain => {
            if to.is_goal() {
                1
            } else {
                -1
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follow_state_index_round_trip() {
        for i in 0..9 {
            assert_eq!(FollowState::from_index(i).index(), i);
        }
        assert_eq!(FollowState::GOAL.index(), 4);
        let rows = FollowState::DOUBLE_ERRORS.map(FollowState::index);
        assert_eq!(rows, [0, 2, 6, 8]);
        assert!(FollowState::DOUBLE_ERRORS.iter().all(|s| s.weight() == 2));
        let close: Vec<usize> = (0..9)
            .filter(|&i| FollowState::from_index(i).is_too_close())
            .collect();
        assert_eq!(close, [0, 3, 6]);
        assert!((0..9).all(|i| FollowState::ALL[i].index() == i));
        assert_eq!(
            FollowState::new(Level::High, Level::High).label(),
            "left/far"
        );
    }

    #[test]
    fn state_weight_reward_fixture() {
        use Level::*;
        let r = |a, d| follow_reward(FollowReward::StateWeight, FollowState::new(a, d));
        assert_eq!(r(Ok, Ok), 2);
        assert_eq!(r(High, Ok), 1);
        assert_eq!(r(Ok, Low), 1);
        assert_eq!(r(High, High), -1);
        assert_eq!(r(Low, Low), -1);
        let p = |a, d| follow_reward(FollowReward::Plain, FollowState::new(a, d));
        assert_eq!(p(Ok, Ok), 1);
        assert_eq!(p(High, Ok), -1);
    }

    #[test]
    fn avoid_state_bits() {
        let s = AvoidState::from_sensors(true, false, false, true);
        assert_eq!(s.index(), 0b1001);
        assert!(s.front_blocked());
        assert!(AvoidState::from_sensors(false, false, true, true).index() == 12);
        assert!(AvoidState::default().clear());
    }

    #[test]
    fn avoid_reward_fixture() {
        let clear = AvoidState::default();
        let front = AvoidState::from_sensors(true, false, false, false);
        assert_eq!(avoid_reward(clear, AvoidAction::Forward, clear), 1);
        assert_eq!(avoid_reward(clear, AvoidAction::Forward, front), -2);
        assert_eq!(avoid_reward(front, AvoidAction::TurnLeft, clear), 1);
        assert_eq!(avoid_reward(clear, AvoidAction::TurnLeft, clear), -2);
    }

    #[test]
    fn expert_turns_towards_target() {
        use Level::*;
        assert_eq!(
            FollowState::new(High, Low).expert_action(),
            FollowAction::TurnLeft
        );
        assert_eq!(
            FollowState::new(Low, High).expert_action(),
            FollowAction::TurnRight
        );
        assert_eq!(
            FollowState::new(Ok, Low).expert_action(),
            FollowAction::Stop
        );
        assert_eq!(FollowState::GOAL.expert_action(), FollowAction::Forward);
    }
}
