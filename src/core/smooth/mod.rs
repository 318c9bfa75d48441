//! Smoothing a grid path into continuous points, for the path a robot is handed. The grid path
//! (its cells, moves and cost) stays what the planner reports; only the published poses change.
//!
//! Points are in cell coordinates: cell `(x, y)` covers `[x, x + 1) x [y, y + 1)` and its centre
//! is `(x + 0.5, y + 0.5)`, as Costmap2D's `worldToMapContinuous` has them before the origin and
//! resolution; a point lands in the cell `(floor(x), floor(y))` (`worldToMap`).
//!
//! # `smac`: Nav2 Smac Planner 2D's smoother
//!
//! From navigation2's `nav2_smac_planner/src/smoother.cpp` (`Smoother::smooth`, `smoothImpl`) with
//! the 2D planner's settings (`smac_planner_2d_impl.hpp`: `holonomic_ = true`, the default
//! `SmootherParams` of `types.hpp`):
//! - Holonomic, so the whole path is one segment (`findDirectionalPathSegments`), smoothed only
//!   when it has more than 11 poses (`end - start > 10`); no boundary conditions (those are for
//!   non-holonomic planners), start and goal never move.
//! - A pass is gradient descent, in place (Gauss-Seidel: point `i - 1` already moved this sweep):
//!   for every interior point and each of x and y,
//!   `y_i += w_data (x_i - y_i) + w_smooth (y_{i+1} + y_{i-1} - 2 y_i)`, with `x_i` the pass's
//!   input, `w_data` 0.2, `w_smooth` 0.3, until the sweep's summed absolute change falls below
//!   `tolerance` 1e-10.
//! - After each sweep every interior point's cell is checked; one refused cell reverts the whole
//!   sweep and ends smoothing with the path as it was before it (`path = last_path`). Smac
//!   refuses a cost above 252 except NO_INFORMATION (`cost > MAX_NON_OBSTACLE_COST && cost !=
//!   UNKNOWN_COST`), with no footprint for a round robot. In this grid's terms a point is refused
//!   on a cell that is blocked for the planner (lethal, and unknown unless `allow_unknown`: so
//!   stricter than Smac, which lets a point onto unknown space the planner may not cross) or
//!   inscribed (OccupancyGrid value 99, free only when `occupied_threshold` is 100, and then seen
//!   only on a costed grid: a grid without costs keeps no values), or off the map.
//! - `max_iterations` 1000: the sweep counter is checked before each sweep and at 1000 the pass
//!   stops with the last admitted path (999 sweeps at most).
//! - `do_refinement` with `refinement_num` 2: a pass that converged is followed by another whose
//!   input is its output, up to two more; a pass that stopped (collision or iterations) ends it.
//! - A start or goal inside the inscribed band (the planner escapes it, `core::escape`) puts the
//!   path's first or last few points on refused cells, and Smac's rule would then refuse the
//!   very first sweep and hand the path on wholly unsmoothed. Here the span between the leading
//!   and the trailing run of refused points is what is smoothed, as above, with the innermost
//!   point of each run as its fixed end (the start or goal when it is not refused); the runs,
//!   the escape's band cells, stay on their centres. Smac never checks the ends, so a path with
//!   no such run, or whose start or goal alone is refused, is smoothed whole, as Smac does; the
//!   span is smoothed when it has more than 11 poses, and a refused point inside it still
//!   refuses the sweep.
//! - Smac also stops at `max_planning_time`; the core has no clock, and the iteration bound
//!   already bounds the work (3 x 999 sweeps of the path).
//!
//! The orientations Smac gives (`updateApproximatePathOrientations`: each pose faces the next,
//! overlapping poses keep theirs, the last takes the goal's yaw) are the output's business:
//! `ros::convert::path_msg` gives every pose that heading, also on paths too short to smooth.
//!
//! # `any_angle`: line-of-sight shortcuts
//!
//! Theta*'s idea applied to the found path (string pulling): from each kept cell the path runs
//! straight to the farthest later cell of the path that it sees, checked cell by cell along the
//! segment between their centres. A segment is refused when it crosses, or passes through a
//! corner of, a cell refused as above, or when its cost integrated along it (length in each cell
//! times the cell's cost factor) exceeds the grid path's between the same cells integrated the
//! same way (each move's length split evenly between its two cells), so a shortcut never trades
//! cost for length. The segments are then sampled evenly at most one cell apart, as Nav2's Theta*
//! planner interpolates its path at the costmap's resolution (`linearInterpolation`).

use crate::core::cell::{CellId, Coord};
use crate::core::grid::Grid;
use crate::core::params::ParamError;

mod any_angle;
mod smac;

/// Grids and paths the two smoothers' tests share.
#[cfg(test)]
mod test_grids {
    use crate::core::actions::Connectivity;
    use crate::core::cell::{CellId, Coord};
    use crate::core::grid::Grid;

    /// A free `w` x `h` 8-connected grid.
    pub(super) fn open(w: u32, h: u32) -> Grid {
        Grid::from_blocked(w, h, vec![false; (w * h) as usize], Connectivity::Eight).unwrap()
    }

    /// The cells at `coords`.
    pub(super) fn cells(g: &Grid, coords: &[(i64, i64)]) -> Vec<CellId> {
        coords
            .iter()
            .map(|&(x, y)| g.cell(Coord::new(x, y)).unwrap())
            .collect()
    }
}

/// A point in cell coordinates (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Along the columns.
    pub x: f64,
    /// Along the rows.
    pub y: f64,
}

impl Point {
    /// The centre of cell `c`.
    pub fn centre(c: Coord) -> Point {
        Point {
            x: c.x as f64 + 0.5,
            y: c.y as f64 + 0.5,
        }
    }

    /// The cell the point lands in.
    pub fn cell(self) -> Coord {
        Coord::new(self.x.floor() as i64, self.y.floor() as i64)
    }

    fn distance(self, o: Point) -> f64 {
        (self.x - o.x).hypot(self.y - o.y)
    }
}

/// How a grid path becomes the published points (setting `smoother`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Smoother {
    /// The cell centres, as planned.
    None,
    /// Nav2 Smac Planner 2D's smoother (module docs).
    Smac,
    /// Line-of-sight shortcuts that never raise the cost (module docs).
    AnyAngle,
}

impl Smoother {
    /// Every smoother.
    pub const ALL: [Smoother; 3] = [Smoother::None, Smoother::Smac, Smoother::AnyAngle];

    /// The setting's value.
    pub fn name(self) -> &'static str {
        match self {
            Smoother::None => "none",
            Smoother::Smac => "smac",
            Smoother::AnyAngle => "any_angle",
        }
    }

    /// The smoother called `name`.
    pub fn from_name(name: &str) -> Result<Smoother, ParamError> {
        Smoother::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| ParamError::UnknownName("smoother", name.to_string()))
    }
}

/// Smac's `w_data`.
pub const W_DATA: f64 = 0.2;
/// Smac's `w_smooth`.
pub const W_SMOOTH: f64 = 0.3;
/// Smac's `tolerance`.
pub const TOLERANCE: f64 = 1e-10;
/// Smac's `max_iterations`.
pub const MAX_ITERATIONS: u32 = 1000;
/// Smac's `refinement_num` (with `do_refinement` true).
pub const REFINEMENT_NUM: u32 = 2;
/// Fewest poses Smac smooths (`end - start > 10`).
pub const MIN_SMOOTHED_POSES: usize = 12;
/// The OccupancyGrid value of INSCRIBED_INFLATED_OBSTACLE (253) in Nav2's translation.
const INSCRIBED_VALUE: u8 = 99;

/// What smoothing produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothed {
    /// The points, start and goal at their cells' centres.
    pub points: Vec<Point>,
    /// Sweeps admitted, over every pass (`smac`).
    pub sweeps: u32,
    /// Whether a sweep was refused for a point on a refused cell (`smac`), which ended smoothing.
    pub refused: bool,
}

/// Whether a point on `cell` is refused (module docs): off the map, blocked or inscribed.
pub fn refused(grid: &Grid, cell: Coord) -> bool {
    grid.cell(cell)
        .is_none_or(|id| grid.is_blocked(id) || grid.cost_value(id) >= INSCRIBED_VALUE)
}

/// `cells` (a path on `grid`, each one move from the last) as `smoother` makes it.
pub fn smooth(grid: &Grid, cells: &[CellId], smoother: Smoother) -> Smoothed {
    let centres: Vec<Point> = cells
        .iter()
        .map(|&c| Point::centre(grid.coord(c)))
        .collect();
    match smoother {
        Smoother::None => Smoothed {
            points: centres,
            sweeps: 0,
            refused: false,
        },
        Smoother::Smac => smac::smac(grid, centres),
        Smoother::AnyAngle => Smoothed {
            points: any_angle::any_angle(grid, cells),
            sweeps: 0,
            refused: false,
        },
    }
}

/// Several legs, each smoothed on its own with its ends fixed (Nav2's planner server plans and
/// smooths each leg of `compute_path_through_poses` apart), joined without the repeated pose.
pub fn smooth_legs(grid: &Grid, legs: &[&[CellId]], smoother: Smoother) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::new();
    for leg in legs {
        let skip = usize::from(!out.is_empty() && !leg.is_empty());
        out.extend(smooth(grid, leg, smoother).points.into_iter().skip(skip));
    }
    out
}

/// The length of a polyline, in cells.
pub fn length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Successive displacements that turn by more than 90 degrees (a negative dot product, Nav2's
/// cusp test in `findDirectionalPathSegments`); displacements shorter than 1e-9 are skipped.
pub fn reversals(points: &[Point]) -> usize {
    let steps: Vec<(f64, f64)> = points
        .windows(2)
        .map(|w| (w[1].x - w[0].x, w[1].y - w[0].y))
        .filter(|(dx, dy)| dx.hypot(*dy) > 1e-9)
        .collect();
    steps
        .windows(2)
        .filter(|s| s[0].0 * s[1].0 + s[0].1 * s[1].1 < 0.0)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Smoother::ALL {
            assert_eq!(Smoother::from_name(s.name()), Ok(s));
        }
        assert!(Smoother::from_name("bezier").is_err());
    }
}
