//! The planning grid: which cells are blocked and what moving into the others costs, built from
//! OccupancyGrid semantics.
//!
//! # Move costs
//!
//! A move of length `L` (1 along an axis, sqrt(2) diagonally) into a free cell of occupancy `v`
//! (0..=100, below `occupied_threshold`) costs `L * (1 + cost_travel_multiplier * v / 100)`: Smac
//! Planner 2D's travel cost with Nav2's 0..100 cost translation. `cost_travel_multiplier` 0 and
//! 4-connected moves give the paper's unit moves. Unknown cells crossed under `allow_unknown`
//! cost as free ones (`v` 0), as Smac 2D treats them with `allow_unknown`.

use super::actions::Connectivity;
use super::band::{inflate, Band};
use super::cell::{CellId, Coord};
use derived::Derived;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

pub mod change;
mod derived;
mod update;
pub use update::{CellRect, BLOCKED_STATE};

/// How occupancy values become blocked or free cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridParams {
    /// A cell whose occupancy is at least this (1..=100) is an obstacle.
    pub occupied_threshold: i16,
    /// Whether unknown cells (-1) may be crossed; if not they are obstacles.
    pub allow_unknown: bool,
    /// Obstacles are inflated by this many cells (Euclidean disc).
    pub robot_radius_cells: u32,
    /// 4 (the paper) or 8 neighbours (diagonals of length sqrt(2), never cutting a corner).
    pub connectivity: Connectivity,
    /// How much a cell's occupancy adds to the cost of moving into it (module docs); 0 makes
    /// every free cell cost the same.
    pub cost_travel_multiplier: f64,
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            occupied_threshold: 65,
            allow_unknown: false,
            robot_radius_cells: 0,
            connectivity: Connectivity::Four,
            cost_travel_multiplier: 0.0,
        }
    }
}

impl GridParams {
    /// The planner's defaults for robot maps: octile moves and costs on (README, "Plans a robot
    /// can drive"). [`GridParams::default`] is the paper's: 4-connected unit moves.
    pub fn robot() -> Self {
        GridParams {
            connectivity: Connectivity::Eight,
            cost_travel_multiplier: DEFAULT_COST_TRAVEL_MULTIPLIER,
            ..GridParams::default()
        }
    }
}

/// The occupancy of a lethal cell (a costmap's LETHAL, 254, translated).
const LETHAL_OCCUPANCY: i16 = 100;

/// Smac Planner 2D's default `cost_travel_multiplier`.
pub const DEFAULT_COST_TRAVEL_MULTIPLIER: f64 = 2.0;

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// The map has no cells.
    #[error("map is empty ({width}x{height})")]
    Empty {
        /// Width in cells.
        width: u32,
        /// Height in cells.
        height: u32,
    },
    /// The occupancy data does not hold `width * height` values.
    #[error("map data holds {actual} values, but width*height is {expected}")]
    DataLength {
        /// `width * height`.
        expected: u64,
        /// Length of the data.
        actual: u64,
    },
    /// More cells than a `CellId` can index.
    #[error("map of {cells} cells is too large (at most {max})")]
    TooLarge {
        /// Cell count asked for.
        cells: u64,
        /// Largest supported cell count.
        max: u64,
    },
    /// `occupied_threshold` outside 1..=100.
    #[error("occupied_threshold must be in 1..=100, got {0}")]
    Threshold(i16),
    /// `cost_travel_multiplier` negative or not finite.
    #[error("cost_travel_multiplier must be a finite number >= 0, got {0}")]
    CostMultiplier(f64),
    /// A cell value outside OccupancyGrid's -1..=100.
    #[error("cell {index} has value {value}, outside OccupancyGrid's -1..=100")]
    CellValue {
        /// Row-major index of the cell.
        index: usize,
        /// Its value.
        value: i8,
    },
}

/// A rectangular grid of free and blocked cells. Dense storage, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    width: u32,
    height: u32,
    blocked: Vec<bool>,
    /// The blocked cells that are only inscribed (the robot's footprint would touch an obstacle
    /// there), where a start or goal may escape from ([`crate::core::escape`]).
    band: Band,
    /// Each cell's occupancy 0..=100 (unknown as 0), or empty when every free cell costs 1.
    cost_value: Arc<[u8]>,
    /// `1 + cost_travel_multiplier * v / 100` for each value `v`.
    cost_factor: [f64; 101],
    connectivity: Connectivity,
    derived: Derived,
}

/// Length of each action's move, in [`Connectivity`]'s action order.
pub const MOVE_LENGTH: [f64; 8] = [
    1.0,
    1.0,
    1.0,
    1.0,
    std::f64::consts::SQRT_2,
    std::f64::consts::SQRT_2,
    std::f64::consts::SQRT_2,
    std::f64::consts::SQRT_2,
];

/// The factors of a grid whose free cells all cost 1.
const UNIFORM: [f64; 101] = [1.0; 101];

/// Largest number of cells a grid may have.
const MAX_CELLS: u64 = u32::MAX as u64 / 2;

impl Grid {
    /// Builds a grid from OccupancyGrid data (0..=100 occupancy, -1 unknown), row-major.
    pub fn from_occupancy(
        width: u32,
        height: u32,
        data: &[i8],
        params: &GridParams,
    ) -> Result<Grid, GridError> {
        check_params(params)?;
        let m = params.cost_travel_multiplier;
        let cells = check_size(width, height)?;
        if data.len() as u64 != cells {
            return Err(GridError::DataLength {
                expected: cells,
                actual: data.len() as u64,
            });
        }
        if let Some((index, &value)) = data.iter().enumerate().find(|(_, v)| **v > 100 || **v < -1)
        {
            return Err(GridError::CellValue { index, value });
        }
        let blocked = data
            .iter()
            .map(|&v| is_obstacle(v, params.occupied_threshold, params.allow_unknown))
            .collect();
        // Costs matter only where a free cell has a value above 0 (a trinary map has none).
        let costed = m > 0.0
            && data.iter().any(|&v| {
                v > 0 && !is_obstacle(v, params.occupied_threshold, params.allow_unknown)
            });
        let cost_factor = if costed { factors(m) } else { UNIFORM };
        let mut grid = Grid {
            width,
            height,
            blocked,
            band: Band::default(),
            cost_value: if costed {
                data.iter().map(|&v| v.max(0) as u8).collect()
            } else {
                Arc::from(Vec::new())
            },
            cost_factor,
            connectivity: params.connectivity,
            derived: Derived::default(),
        };
        // Cells of the map's own cost band (blocked by the threshold, yet below LETHAL) and the
        // cells inflation blocks are the robot's footprint, not obstacles: a start may be there.
        for (i, &v) in data.iter().enumerate() {
            if grid.blocked[i] && v >= 0 && (v as i16) < LETHAL_OCCUPANCY {
                grid.band.insert(i);
            }
        }
        inflate(
            &mut grid.blocked,
            &mut grid.band,
            width,
            height,
            params.robot_radius_cells,
        );
        Ok(grid)
    }

    /// Builds a grid from a blocked mask, row-major.
    pub fn from_blocked(
        width: u32,
        height: u32,
        blocked: Vec<bool>,
        connectivity: Connectivity,
    ) -> Result<Grid, GridError> {
        let cells = check_size(width, height)?;
        if blocked.len() as u64 != cells {
            return Err(GridError::DataLength {
                expected: cells,
                actual: blocked.len() as u64,
            });
        }
        Ok(Grid {
            width,
            height,
            blocked,
            band: Band::default(),
            cost_value: Arc::from(Vec::new()),
            cost_factor: UNIFORM,
            connectivity,
            derived: Derived::default(),
        })
    }

    /// Whether moves cost more than their length anywhere (some free cell has a value above 0
    /// and the multiplier is positive).
    pub fn has_costs(&self) -> bool {
        !self.cost_value.is_empty()
    }

    /// Each cell's cost value (empty when uniform) and the factor of each value, shared.
    pub fn cost_tables(&self) -> (Arc<[u8]>, [f64; 101]) {
        (self.cost_value.clone(), self.cost_factor)
    }

    /// The factor of each cost value (`1 + multiplier * v / 100`).
    pub fn cost_factors(&self) -> &[f64; 101] {
        &self.cost_factor
    }

    /// The occupancy value a free cell's cost is computed from (0 when uniform).
    pub fn cost_value(&self, cell: CellId) -> u8 {
        self.cost_value.get(cell.index()).copied().unwrap_or(0)
    }

    /// What entering `cell` multiplies a move's length by: `1 + multiplier * v / 100`.
    #[inline]
    pub fn cost_factor(&self, cell: CellId) -> f64 {
        match self.cost_value.get(cell.index()) {
            Some(&v) => self.cost_factor[v as usize],
            None => 1.0,
        }
    }

    /// The cost of the legal move `action` into `next`: its length times `next`'s factor.
    #[inline]
    pub fn move_cost(&self, action: usize, next: CellId) -> f64 {
        MOVE_LENGTH[action] * self.cost_factor(next)
    }

    /// Width in cells.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    /// Whether the grid has no cells (never true for a built grid).
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// The neighbourhood used for moves.
    pub fn connectivity(&self) -> Connectivity {
        self.connectivity
    }

    /// The cell at `coord`, if it is inside the grid.
    pub fn cell(&self, coord: Coord) -> Option<CellId> {
        if coord.x < 0
            || coord.y < 0
            || coord.x >= self.width as i64
            || coord.y >= self.height as i64
        {
            return None;
        }
        Some(CellId((coord.y * self.width as i64 + coord.x) as u32))
    }

    /// The coordinates of `cell`.
    pub fn coord(&self, cell: CellId) -> Coord {
        let w = self.width as i64;
        let i = cell.0 as i64;
        Coord::new(i % w, i / w)
    }

    /// Every cell's [`Grid::is_blocked`], by index (for scans that read neighbours in bulk).
    pub fn blocked_cells(&self) -> &[bool] {
        &self.blocked
    }

    /// Every cell's [`Grid::cost_value`], by index; empty when every free cell costs 1.
    pub fn cost_values(&self) -> &[u8] {
        &self.cost_value
    }

    /// Whether `cell` is an obstacle.
    #[inline]
    pub fn is_blocked(&self, cell: CellId) -> bool {
        self.blocked[cell.index()]
    }

    /// Marks `cell` blocked (an obstacle, not inscribed) or free.
    pub fn set_blocked(&mut self, cell: CellId, blocked: bool) {
        self.blocked[cell.index()] = blocked;
        self.band.remove(cell.index());
        self.derived = Derived::default();
    }

    /// Whether `cell` is blocked only as inscribed: a cost at or above `occupied_threshold` yet
    /// below lethal (a costmap's INSCRIBED, 99), or blocked by `robot_radius_cells` inflation.
    #[inline]
    pub fn is_inscribed(&self, cell: CellId) -> bool {
        self.band.contains(cell.index())
    }

    /// A copy whose free cells cost as `values` say (occupancy 0..=100 per cell, row-major) under
    /// `multiplier`; the blocked cells stay as they are. For tests and benchmarks that lay a cost
    /// field over an existing grid.
    pub fn with_costs(&self, values: &[u8], multiplier: f64) -> Result<Grid, GridError> {
        check_multiplier(multiplier)?;
        self.check_cells(values.len())?;
        if let Some((index, &v)) = values.iter().enumerate().find(|(_, v)| **v > 100) {
            return Err(GridError::CellValue {
                index,
                value: v as i8,
            });
        }
        let mut g = Grid {
            derived: Derived::default(),
            ..self.clone()
        };
        if multiplier > 0.0 && values.iter().any(|&v| v > 0) {
            g.cost_factor = factors(multiplier);
            g.cost_value = values.into();
        } else {
            g.cost_factor = UNIFORM;
            g.cost_value = Arc::from(Vec::new());
        }
        Ok(g)
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// Where `action` leads from `cell`: `None` when it leaves the map.
    #[inline]
    pub fn target(&self, cell: CellId, action: usize) -> Option<CellId> {
        let (dx, dy) = self.connectivity.offsets()[action];
        let c = self.coord(cell);
        self.cell(Coord::new(c.x + dx, c.y + dy))
    }

    /// Whether `action` from the free `cell` is a legal move (in the map, into a free cell,
    /// and for diagonals not cutting past a blocked cell).
    #[inline]
    pub fn can_move(&self, cell: CellId, action: usize) -> Option<CellId> {
        let next = self.target(cell, action)?;
        if self.is_blocked(next) {
            return None;
        }
        let (dx, dy) = self.connectivity.offsets()[action];
        if dx != 0 && dy != 0 {
            let c = self.coord(cell);
            let side_a = self.cell(Coord::new(c.x + dx, c.y))?;
            let side_b = self.cell(Coord::new(c.x, c.y + dy))?;
            if self.is_blocked(side_a) || self.is_blocked(side_b) {
                return None;
            }
        }
        Some(next)
    }

    /// Free cells reachable in one legal move from `cell`.
    pub fn neighbours(&self, cell: CellId) -> impl Iterator<Item = CellId> + '_ {
        (0..self.connectivity.action_count()).filter_map(move |a| self.can_move(cell, a))
    }
}

/// `1 + multiplier * v / 100` for each value `v` in 0..=100.
fn factors(multiplier: f64) -> [f64; 101] {
    std::array::from_fn(|v| 1.0 + multiplier * v as f64 / 100.0)
}

/// Whether an occupancy value is an obstacle under the given threshold.
pub fn is_obstacle(value: i8, occupied_threshold: i16, allow_unknown: bool) -> bool {
    if value < 0 {
        !allow_unknown
    } else {
        value as i16 >= occupied_threshold
    }
}

/// The threshold and the multiplier of `params` in range.
fn check_params(params: &GridParams) -> Result<(), GridError> {
    if !(1..=100).contains(&params.occupied_threshold) {
        return Err(GridError::Threshold(params.occupied_threshold));
    }
    check_multiplier(params.cost_travel_multiplier)
}

fn check_multiplier(m: f64) -> Result<(), GridError> {
    if m.is_finite() && m >= 0.0 {
        Ok(())
    } else {
        Err(GridError::CostMultiplier(m))
    }
}

impl Grid {
    /// `len` values given for this grid's cells, one each.
    fn check_cells(&self, len: usize) -> Result<(), GridError> {
        if len == self.len() {
            Ok(())
        } else {
            Err(GridError::DataLength {
                expected: self.len() as u64,
                actual: len as u64,
            })
        }
    }
}

fn check_size(width: u32, height: u32) -> Result<u64, GridError> {
    let cells = width as u64 * height as u64;
    if cells == 0 {
        return Err(GridError::Empty { width, height });
    }
    if cells > MAX_CELLS {
        return Err(GridError::TooLarge {
            cells,
            max: MAX_CELLS,
        });
    }
    Ok(cells)
}

#[cfg(test)]
mod tests;
