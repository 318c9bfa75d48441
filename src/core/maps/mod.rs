//! Map loaders, from bytes already read (the core does no I/O).
//!
//! - [`map_server`]: Nav2 map_server maps (YAML plus PGM or PNG image), converted exactly as
//!   map_server publishes them.
//! - [`movingai`]: Moving AI `.map` grids and `.scen` query files.
//! - [`image`]: the PGM (P5/P2) and PNG decoders map_server maps need.
//! - [`patch`]: a rectangular update written into a map (a costmap's `costmap_updates`).

pub mod image;
pub mod map_server;
pub mod movingai;
pub mod patch;

use crate::core::grid::{is_obstacle, Grid, GridError, GridParams};

/// An occupancy map as a `nav_msgs/OccupancyGrid` carries it: row 0 is the first data row.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyMap {
    /// Width in cells.
    pub width: u32,
    /// Height in cells.
    pub height: u32,
    /// Metres per cell (1.0 for Moving AI maps).
    pub resolution: f64,
    /// Pose of cell (0,0)'s corner: x, y, yaw.
    pub origin: [f64; 3],
    /// Row-major occupancy: 0..=100, or -1 for unknown.
    pub data: Vec<i8>,
}

/// Counts of each kind of cell, as a user would check how a map was read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct CellCounts {
    /// Cells with occupancy 0.
    pub free: usize,
    /// Cells at or above the occupied threshold.
    pub occupied: usize,
    /// Cells with occupancy -1.
    pub unknown: usize,
}

impl OccupancyMap {
    /// The planning grid of this map.
    pub fn to_grid(&self, params: &GridParams) -> Result<Grid, GridError> {
        Grid::from_occupancy(self.width, self.height, &self.data, params)
    }

    /// Counts free, occupied (at or above `occupied_threshold`) and unknown cells.
    pub fn counts(&self, occupied_threshold: i16) -> CellCounts {
        let mut c = CellCounts {
            free: 0,
            occupied: 0,
            unknown: 0,
        };
        for &v in &self.data {
            if v < 0 {
                c.unknown += 1;
            } else if v == 0 {
                c.free += 1;
            }
            if v >= 0 && is_obstacle(v, occupied_threshold, false) {
                c.occupied += 1;
            }
        }
        c
    }
}

/// Why a map could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The YAML file is not valid YAML or not a mapping.
    #[error("map YAML: {0}")]
    Yaml(String),
    /// A required YAML key is missing.
    #[error("map YAML: missing key '{0}'")]
    MissingKey(&'static str),
    /// A YAML key has a value of the wrong type or range.
    #[error("map YAML: '{key}' {reason}")]
    BadValue {
        /// The key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The image could not be decoded.
    #[error("map image: {0}")]
    Image(String),
    /// A Moving AI map is malformed.
    #[error("Moving AI map, line {line}: {reason}")]
    MovingAi {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A Moving AI scenario file is malformed.
    #[error("scenario file, line {line}: {reason}")]
    Scenario {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}
