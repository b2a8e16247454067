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

    /// How near the heading the nearest obstacle is: 3 both front sensors on, 2 one of
    /// them, 1 a side sensor only, 0 nothing near.
    pub const fn danger(self) -> u8 {
        let fl = self.0 & Self::FRONT_LEFT != 0;
        let fr = self.0 & Self::FRONT_RIGHT != 0;
        match (fl, fr) {
            (true, true) => 3,
            (true, false) | (false, true) => 2,
            _ => (self.0 != 0) as u8,
        }
    }

    /// Whether no sensor is on.
    pub const fn clear(self) -> bool {
        self.0 == 0
    }
}

/// Which reward avoidance learns from (ours: the paper does not print one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AvoidReward {
    /// Pays for progress, like the paper's state-weight reward for following: a segment is
    /// judged by whether the nearest obstacle moved away from the heading ([`AvoidState::danger`]).
    Progress,
    /// Punishes every segment that ends with a front sensor on (the first design): a turn that
    /// makes progress (both front sensors on → one) is punished as hard as driving into the
    /// wall, so the front states' rows sink to 0 and tie.
    Front,
}

/// The avoidance reward of a segment `(from, action) → to`, in units that the compact update
/// multiplies by `m` (3 by default).
///
/// [`AvoidReward::Progress`], by the danger `d` of the states ([`AvoidState::danger`]: 3 both
/// front sensors on, 2 one, 1 a side sensor only, 0 clear):
///
/// * `−2` when the danger grew (an obstacle came nearer the heading);
/// * `+1` when it fell (the turn or the pass moved the obstacle off the heading);
/// * `+1` for driving forward with the front clear (`d ≤ 1` and unchanged: in the open, or
///   along a wall), `−2` for turning there (wasted motion);
/// * with the front blocked and the danger unchanged: `−2` for driving forward (pushing on),
///   `0` for a turn (turning on the spot takes several segments to clear a wall: the
///   obstacle passes from a front sensor to the side one, `FL → FL+L → L`).
///
/// [`AvoidReward::Front`]: `−2` when the state reached has a front sensor on, `+1` for driving
/// forward into a state with the front clear or for a turn that cleared the front, `−2` for
/// turning while the front was and stays clear.
///
/// The punishments are `−6` after scaling, larger than the largest step bonus (`+4`), so a bad
/// action loses value even in a well-trained neighbourhood.
pub const fn avoid_reward(
    kind: AvoidReward,
    from: AvoidState,
    action: AvoidAction,
    to: AvoidState,
) -> i8 {
    let forward = matches!(action, AvoidAction::Forward);
    match kind {
        AvoidReward::Progress => {
            let (d, d2) = (from.danger(), to.danger());
            if d2 > d {
                -2
            } else if d2 < d {
                1
            } else if d2 <= 1 {
                if forward { 1 } else { -2 }
            } else if forward {
                -2
            } else {
                0
            }
        }
        AvoidReward::Front => {
            if to.front_blocked() {
                -2
            } else if forward || from.front_blocked() {
                1
            } else {
                -2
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
        let st = |fl, fr, l, r| AvoidState::from_sensors(fl, fr, l, r);
        let clear = st(false, false, false, false);
        let fl = st(true, false, false, false);
        let both = st(true, true, false, false);
        let fl_l = st(true, false, true, false);
        let left = st(false, false, true, false);
        use AvoidAction::{Forward, TurnLeft, TurnRight};
        let front = |a, b, c| avoid_reward(AvoidReward::Front, a, b, c);
        assert_eq!(front(clear, Forward, clear), 1);
        assert_eq!(front(clear, Forward, fl), -2);
        assert_eq!(front(fl, TurnLeft, clear), 1);
        assert_eq!(front(clear, TurnLeft, clear), -2);
        // The front-only reward punishes progress: both front sensors on, then one.
        assert_eq!(front(both, TurnRight, fl), -2);
        let progress = |a, b, c| avoid_reward(AvoidReward::Progress, a, b, c);
        assert_eq!(progress(clear, Forward, clear), 1);
        assert_eq!(progress(left, Forward, left), 1, "along a wall");
        assert_eq!(progress(clear, TurnLeft, clear), -2, "turning in the open");
        assert_eq!(progress(clear, Forward, fl), -2);
        assert_eq!(progress(fl, TurnLeft, both), -2, "towards the wall");
        assert_eq!(
            progress(both, TurnRight, fl),
            1,
            "both front sensors, then one"
        );
        assert_eq!(progress(fl, TurnRight, clear), 1);
        assert_eq!(
            progress(fl_l, TurnRight, left),
            1,
            "the obstacle passes to the side"
        );
        assert_eq!(progress(fl, TurnRight, fl_l), 0, "on its way to the side");
        assert_eq!(progress(fl, Forward, fl_l), -2, "pushing on");
        assert_eq!(progress(left, TurnLeft, fl_l), -2);
    }

    #[test]
    fn danger_orders_the_states() {
        let st = |i: u8| AvoidState::from_index(i);
        assert_eq!(st(0).danger(), 0);
        assert_eq!(st(AvoidState::LEFT | AvoidState::RIGHT).danger(), 1);
        assert_eq!(st(AvoidState::FRONT_RIGHT | AvoidState::LEFT).danger(), 2);
        assert_eq!(st(15).danger(), 3);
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
