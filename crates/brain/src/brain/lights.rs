//! The light system on top of the chaser: what the teacher sees.

use crate::sense::TargetView;

/// The light system: what the teacher sees on top of the chaser.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Lights(pub u8);

impl Lights {
    /// A target is in view.
    pub const TARGET: u8 = 1;
    /// The target is to the left (positive angle error).
    pub const LEFT: u8 = 2;
    /// The target is to the right.
    pub const RIGHT: u8 = 4;
    /// The target is too close.
    pub const CLOSE: u8 = 8;
    /// The target is too far.
    pub const FAR: u8 = 16;
    /// This robot has a captive (chaser) or is captured (target).
    pub const CAPTURE: u8 = 32;

    /// The lights of a follow state.
    pub fn of(view: Option<&TargetView>, capture: bool) -> Self {
        use crate::state::Level;
        let mut b = if capture { Self::CAPTURE } else { 0 };
        if let Some(v) = view {
            // Branches rather than a match that the optimiser may turn into a table in RAM.
            b |= Self::TARGET;
            if v.state.angle == Level::High {
                b |= Self::LEFT;
            }
            if v.state.angle == Level::Low {
                b |= Self::RIGHT;
            }
            if v.state.distance == Level::High {
                b |= Self::FAR;
            }
            if v.state.distance == Level::Low {
                b |= Self::CLOSE;
            }
        }
        Self(b)
    }

    /// Whether a light is on.
    pub const fn is_on(self, light: u8) -> bool {
        self.0 & light != 0
    }
}
