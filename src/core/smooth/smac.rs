//! Nav2 Smac Planner 2D's smoother (the `smac` section of [`super`]'s docs).
//!
//! Smac's `smoothImpl` updates `new_path` in place, checks every interior point after each
//! sweep and copies the path to `last_path` when the sweep is admitted. The results here are
//! Smac's to the bit (`tests/smoothing.rs` pins them to that literal sweep-by-sweep version),
//! made with the same arithmetic in the same order, but:
//! - A sweep writes into a second buffer (reading the point before from it, the point after
//!   and the point itself from the last admitted path: the same in-place order), which becomes
//!   the last admitted path by a swap when the sweep is admitted; a refused sweep leaves the
//!   last admitted path as it was. The buffers are reused over every sweep and pass.
//! - A sweep is one tight loop without a map lookup: each point waits for the one before it
//!   (Gauss-Seidel: a multiplication and an addition), and the rest of the point's work, the
//!   refusal test included, fits in that wait. A point is looked up on the map only when it
//!   has left the cell it was last checked on: an admitted sweep has no interior point on a
//!   refused cell, so a point still on its cell of then cannot be refused now. Every point is
//!   looked up on the first sweep, since the grid path given may cross refused cells.

use super::{
    refused, Point, Smoothed, MAX_ITERATIONS, MIN_SMOOTHED_POSES, REFINEMENT_NUM, TOLERANCE,
    W_DATA, W_SMOOTH,
};
use crate::core::cell::Coord;
use crate::core::grid::Grid;

/// How one Smac pass ended.
enum Pass {
    /// The change fell below the tolerance: refinement may follow.
    Converged,
    /// The iteration bound, or a refused sweep: smoothing ends.
    Stopped {
        /// Whether a refused point stopped it.
        refused: bool,
    },
}

/// The smoothed span in the buffers its sweeps use, reused over every sweep and pass.
struct Sweeps {
    /// The pass's input (Smac's `x_i`).
    data: Vec<Point>,
    /// The last admitted sweep (`last_path`).
    last: Vec<Point>,
    /// The sweep being made (`new_path`); its ends are the span's, as in `last`.
    new: Vec<Point>,
    /// The lower corner of the cell each point was last checked on (NaN: not yet checked).
    edge: Vec<Point>,
}

/// Smooths `path` as Smac does, in place where it is smoothed (module docs of [`super`]).
pub(super) fn smac(grid: &Grid, mut path: Vec<Point>) -> Smoothed {
    let unsmoothed = |points| Smoothed {
        points,
        sweeps: 0,
        refused: false,
    };
    // The span between the leading and trailing runs of refused points (an escape from the
    // inscribed band), their innermost points its fixed ends (module docs of [`super`]).
    let free = |p: &Point| !refused_point(grid, *p);
    let (Some(first), Some(last)) = (path.iter().position(free), path.iter().rposition(free))
    else {
        return unsmoothed(path);
    };
    let (from, to) = (first.saturating_sub(1), (last + 1).min(path.len() - 1));
    if to + 1 - from < MIN_SMOOTHED_POSES {
        return unsmoothed(path);
    }
    let span = &mut path[from..=to];
    let unchecked = Point {
        x: f64::NAN,
        y: f64::NAN,
    };
    let mut sw = Sweeps {
        data: span.to_vec(),
        last: span.to_vec(),
        new: span.to_vec(),
        edge: vec![unchecked; span.len()],
    };
    let mut sweeps = 0;
    let mut refused = false;
    for _ in 0..=REFINEMENT_NUM {
        // A pass smooths the last one's output.
        sw.data.clone_from(&sw.last);
        let (pass, n) = sw.pass(grid);
        sweeps += n;
        if let Pass::Stopped { refused: r } = pass {
            refused = r;
            break;
        }
    }
    span.copy_from_slice(&sw.last);
    Smoothed {
        points: path,
        sweeps,
        refused,
    }
}

impl Sweeps {
    /// One `smoothImpl` pass from `data`: leaves its path in `last` and says how it ended and
    /// how many sweeps it admitted.
    fn pass(&mut self, grid: &Grid) -> (Pass, u32) {
        let mut its = 0;
        let mut admitted = 0;
        let mut change = TOLERANCE;
        while change >= TOLERANCE {
            its += 1;
            if its >= MAX_ITERATIONS {
                return (Pass::Stopped { refused: false }, admitted);
            }
            let left;
            (change, left) = self.sweep();
            if left && self.refused(grid) {
                return (Pass::Stopped { refused: true }, admitted);
            }
            std::mem::swap(&mut self.last, &mut self.new);
            admitted += 1;
        }
        (Pass::Converged, admitted)
    }

    /// One sweep from `last` into `new`: Smac's update (module docs of [`super`]) of each
    /// interior point in order, the point before (just updated) added last so that the rest
    /// does not wait for it (the same sum, rounded in another order than Smac's). Returns the
    /// summed absolute change and whether a point left the cell it was last checked on.
    fn sweep(&mut self) -> (f64, bool) {
        let n = self.last.len();
        let mut before = self.new[0];
        let mut change = 0.0;
        let mut left = false;
        let points = self.new[1..n - 1]
            .iter_mut()
            .zip(self.last.windows(2).skip(1))
            .zip(self.data[1..n - 1].iter().zip(&self.edge[1..n - 1]));
        for ((new, last), (d, edge)) in points {
            let (o, next) = (last[0], last[1]);
            let x =
                o.x + W_DATA * (d.x - o.x) + W_SMOOTH * (next.x - 2.0 * o.x) + W_SMOOTH * before.x;
            let y =
                o.y + W_DATA * (d.y - o.y) + W_SMOOTH * (next.y - 2.0 * o.y) + W_SMOOTH * before.y;
            change += (x - o.x).abs() + (y - o.y).abs();
            before = Point { x, y };
            *new = before;
            // No branch: a point rarely leaves its cell.
            left |= !on_cell(before, *edge);
        }
        (change, left)
    }

    /// Whether a point of `new` is refused; looks up only points off the cell they were last
    /// checked on (module docs), and notes the cell of each point it looks up and admits.
    fn refused(&mut self, grid: &Grid) -> bool {
        let n = self.new.len();
        for (&p, edge) in self.new[1..n - 1].iter().zip(&mut self.edge[1..n - 1]) {
            if on_cell(p, *edge) {
                continue;
            }
            if refused_point(grid, p) {
                return true;
            }
            // Not refused, so on the map: truncation is the floor.
            *edge = Point {
                x: (p.x as i64) as f64,
                y: (p.y as i64) as f64,
            };
        }
        false
    }
}

/// Whether `p` lies on the cell whose lower corner is `edge` (false for a NaN corner).
#[inline]
fn on_cell(p: Point, edge: Point) -> bool {
    (edge.x <= p.x) & (p.x < edge.x + 1.0) & (edge.y <= p.y) & (p.y < edge.y + 1.0)
}

/// [`refused`] for the cell a point lands in; truncation is the floor here, since a point left
/// of or below the map is refused first.
#[inline]
fn refused_point(grid: &Grid, p: Point) -> bool {
    if !(p.x >= 0.0 && p.y >= 0.0) {
        return true;
    }
    refused(grid, Coord::new(p.x as i64, p.y as i64))
}

#[cfg(test)]
mod tests {
    use super::super::test_grids::{cells, open};
    use super::super::{length, smooth, Smoother};
    use super::*;
    use crate::core::actions::Connectivity;

    #[test]
    fn smac_keeps_the_ends_and_leaves_short_paths_alone() {
        let g = open(20, 20);
        let short = cells(&g, &[(0, 0), (1, 1), (2, 1), (3, 1)]);
        let s = smooth(&g, &short, Smoother::Smac);
        assert_eq!(s.points, smooth(&g, &short, Smoother::None).points);
        let stair: Vec<(i64, i64)> = (0..16).map(|i| (i, i / 2)).collect();
        let path = cells(&g, &stair);
        let s = smooth(&g, &path, Smoother::Smac);
        assert_eq!(s.points.len(), path.len());
        assert_eq!(s.points[0], Point::centre(Coord::new(0, 0)));
        assert_eq!(s.points[15], Point::centre(Coord::new(15, 7)));
        assert!(!s.refused && s.sweeps > 0);
        let raw = smooth(&g, &path, Smoother::None).points;
        assert!(length(&s.points) < length(&raw));
    }

    #[test]
    fn a_smac_sweep_onto_a_blocked_cell_is_reverted_and_ends_smoothing() {
        // A U-turn around a wall (cells (1..=4, 1)): smoothing pulls the turn into the wall.
        let mut blocked = vec![false; 100];
        for x in 1..=4 {
            blocked[10 + x] = true;
        }
        let g = Grid::from_blocked(10, 10, blocked, Connectivity::Eight).unwrap();
        let mut coords: Vec<(i64, i64)> = (0..=5).map(|x| (x, 0)).collect();
        coords.push((5, 1));
        coords.extend((0..=5).rev().map(|x| (x, 2)));
        let path = cells(&g, &coords);
        let s = smooth(&g, &path, Smoother::Smac);
        assert!(s.refused);
        assert!(
            s.points.iter().all(|p| !refused(&g, p.cell())),
            "{:?}",
            s.points
        );
        assert_eq!(s.points[0], Point::centre(Coord::new(0, 0)));
        assert_eq!(s.points[12], Point::centre(Coord::new(0, 2)));
    }
}
