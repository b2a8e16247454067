//! Built-in starting tables, until the lab has learned real ones.
//!
//! * `builtin:hand` — a **hand-written** avoidance table (not learned): turn away from the
//!   blocked front side, drive forward when the front is clear.
//! * `builtin:expert` — the expert follow table of `teachbots-tables` (the scripted teacher's
//!   policy as a table).
//! * `builtin:zero` — all zeros (a robot that has learned nothing yet).

use teachbots_brain::{AvoidAction, AvoidState, AvoidTable, FollowTable};

/// Q-value given to the hand-picked action of each state.
const CHOSEN: u8 = 200;
/// Q-value given to the other actions (small but non-zero so roulette can still explore).
const OTHER: u8 = 10;

/// The hand-written avoidance action of a state: front clear → forward; front-left (only)
/// blocked → turn right; front-right (only) → turn left; both front sensors → turn away from
/// the blocked side sensor, or right when both or neither side is blocked.
pub fn hand_avoid_action(s: AvoidState) -> AvoidAction {
    let b = s.index() as u8;
    let fl = b & AvoidState::FRONT_LEFT != 0;
    let fr = b & AvoidState::FRONT_RIGHT != 0;
    let l = b & AvoidState::LEFT != 0;
    let r = b & AvoidState::RIGHT != 0;
    match (fl, fr) {
        (false, false) => AvoidAction::Forward,
        (true, false) => AvoidAction::TurnRight,
        (false, true) => AvoidAction::TurnLeft,
        (true, true) => {
            if r && !l {
                AvoidAction::TurnLeft
            } else {
                AvoidAction::TurnRight
            }
        }
    }
}

/// The hand-written avoidance table (see [`hand_avoid_action`]).
pub fn hand_avoid_table() -> AvoidTable {
    let mut rows = [[OTHER; 3]; 16];
    for (i, row) in rows.iter_mut().enumerate() {
        row[hand_avoid_action(AvoidState::from_index(i as u8)).index()] = CHOSEN;
    }
    AvoidTable::from_rows(rows)
}

/// The expert follow table.
pub fn expert_follow_table() -> FollowTable {
    teachbots_tables::expert_follow_table()
}
