//! Typed cell indices and coordinates.

use serde::{Deserialize, Serialize};

/// Index of a cell in a grid's dense, row-major storage (`y * width + x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellId(pub u32);

impl CellId {
    /// The index as a `usize`, for dense `Vec` lookups.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Cell coordinates: `x` is the column, `y` the row, in the map's own convention
/// (Moving AI: row from the top; OccupancyGrid: row from the bottom, as the data is laid out).
///
/// Signed and wide so that out-of-map input can be represented and then rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Coord {
    /// Column.
    pub x: i64,
    /// Row.
    pub y: i64,
}

impl Coord {
    /// A coordinate from its column and row.
    pub fn new(x: i64, y: i64) -> Self {
        Coord { x, y }
    }
}

impl std::fmt::Display for Coord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.x, self.y)
    }
}
