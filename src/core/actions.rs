//! The robot's moves: 4-connected (the paper) or 8-connected without corner cutting.

use serde::{Deserialize, Serialize};

/// Which neighbours a cell has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(try_from = "u8", into = "u8")]
pub enum Connectivity {
    /// Up, down, left, right: the paper's setting.
    #[default]
    Four,
    /// Also the diagonals; a diagonal move is blocked when either cell it cuts past is blocked.
    Eight,
}

/// Offsets in action order. The first four are the axis moves, so a 4-connected table is a prefix.
const OFFSETS: [(i64, i64); 8] = [
    (1, 0),
    (0, 1),
    (-1, 0),
    (0, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
    (1, -1),
];

/// The action back along each action (the opposite offset), in action order.
pub const OPPOSITE: [usize; 8] = [2, 3, 0, 1, 6, 7, 4, 5];

impl Connectivity {
    /// Number of actions per state.
    #[inline]
    pub fn action_count(self) -> usize {
        match self {
            Connectivity::Four => 4,
            Connectivity::Eight => 8,
        }
    }

    /// The `(dx, dy)` offsets of the actions, in action order.
    #[inline]
    pub fn offsets(self) -> &'static [(i64, i64)] {
        &OFFSETS[..self.action_count()]
    }

    /// The action with offset `(dx, dy)`, if this connectivity has it.
    pub fn action_of(self, offset: (i64, i64)) -> Option<usize> {
        self.offsets().iter().position(|&o| o == offset)
    }
}

impl TryFrom<u8> for Connectivity {
    type Error = String;
    fn try_from(value: u8) -> Result<Self, Self::Error> {
        match value {
            4 => Ok(Connectivity::Four),
            8 => Ok(Connectivity::Eight),
            other => Err(format!("connectivity must be 4 or 8, got {other}")),
        }
    }
}

impl From<Connectivity> for u8 {
    fn from(c: Connectivity) -> u8 {
        c.action_count() as u8
    }
}
