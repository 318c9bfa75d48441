//! Nav2 Smac Planner 2D's smoother (the `smac` section of [`super`]'s docs).
//!
//! Smac's `smoothImpl` updates `new_path` in place, checks every interior point after each
//! sweep and copies the path to `last_path` when the sweep is admitted. Here the path is kept
//! as a structure of arrays ([`Axis`]) in buffers reused over every sweep and pass, and a sweep
//! is made in three tight loops, with the same arithmetic in the same order, so the results are
//! Smac's to the bit (`tests/smoothing.rs` pins them to the literal sweep-by-sweep version):
//! - the terms that need only the last admitted path and the pass's input (everything but the
//!   point before's), for every point at once: no point waits for another here;
//! - the point before's term, added in order (Gauss-Seidel: it is the one just computed), into
//!   a second buffer, which becomes the last admitted path when the sweep is admitted (a swap,
//!   not a copy), while the last admitted path stays as it was for a revert;
//! - the refusal check, only for points that left the cell they were last checked on: an
//!   admitted sweep has no interior point on a refused cell, so a point still on its cell of
//!   then cannot be refused now. Every point is checked once first, since the grid path given
//!   may cross refused cells.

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

/// One coordinate of the smoothed span, all points, in buffers reused over every sweep.
struct Axis {
    /// The pass's input (Smac's `x_i`).
    data: Vec<f64>,
    /// The last admitted sweep's points (`last_path`).
    last: Vec<f64>,
    /// The sweep being made (`new_path`); its ends are the fixed ends, as in `last`.
    new: Vec<f64>,
    /// Each interior point's update without the point before's term.
    part: Vec<f64>,
    /// The lower edge of the cell each point was last checked on (NaN: not yet checked).
    edge: Vec<f64>,
}

impl Axis {
    fn new(values: Vec<f64>) -> Axis {
        let n = values.len();
        Axis {
            data: values.clone(),
            new: values.clone(),
            last: values,
            part: vec![0.0; n],
            edge: vec![f64::NAN; n],
        }
    }

    /// A pass starts from the last one's output, which is also its input.
    fn start_pass(&mut self) {
        self.data.clone_from(&self.last);
        self.new.clone_from(&self.last);
    }

    /// `part[i] = y_i + w_data (x_i - y_i) + w_smooth (y_{i+1} - 2 y_i)` for every interior
    /// point, from the last admitted sweep: Smac's update but for `+ w_smooth y_{i-1}`, which
    /// [`sweep`] adds last.
    fn prepare(&mut self) {
        let n = self.last.len();
        let (old, next) = (&self.last[1..n - 1], &self.last[2..]);
        let (data, part) = (&self.data[1..n - 1], &mut self.part[1..n - 1]);
        for (((p, &o), &nx), &d) in part.iter_mut().zip(old).zip(next).zip(data) {
            *p = o + W_DATA * (d - o) + W_SMOOTH * (nx - 2.0 * o);
        }
    }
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
    let mut x = Axis::new(span.iter().map(|p| p.x).collect());
    let mut y = Axis::new(span.iter().map(|p| p.y).collect());
    let mut sweeps = 0;
    let mut refused = false;
    for _ in 0..=REFINEMENT_NUM {
        x.start_pass();
        y.start_pass();
        let (pass, n) = smac_pass(grid, &mut x, &mut y);
        sweeps += n;
        if let Pass::Stopped { refused: r } = pass {
            refused = r;
            break;
        }
    }
    for ((p, &px), &py) in span.iter_mut().zip(&x.last).zip(&y.last) {
        *p = Point { x: px, y: py };
    }
    Smoothed {
        points: path,
        sweeps,
        refused,
    }
}

/// One `smoothImpl` pass: leaves its path in `last` and says how it ended and how many sweeps
/// it admitted.
fn smac_pass(grid: &Grid, x: &mut Axis, y: &mut Axis) -> (Pass, u32) {
    let mut its = 0;
    let mut admitted = 0;
    let mut change = TOLERANCE;
    while change >= TOLERANCE {
        its += 1;
        if its >= MAX_ITERATIONS {
            return (Pass::Stopped { refused: false }, admitted);
        }
        x.prepare();
        y.prepare();
        change = sweep(x, y);
        if refused_sweep(grid, x, y) {
            return (Pass::Stopped { refused: true }, admitted);
        }
        std::mem::swap(&mut x.last, &mut x.new);
        std::mem::swap(&mut y.last, &mut y.new);
        admitted += 1;
    }
    (Pass::Converged, admitted)
}

/// Adds the point before's term to each interior point in order, into `new`; returns the
/// sweep's summed absolute change.
fn sweep(x: &mut Axis, y: &mut Axis) -> f64 {
    let n = x.last.len();
    let (mut before_x, mut before_y) = (x.new[0], y.new[0]);
    let mut change = 0.0;
    let points = x.new[1..n - 1]
        .iter_mut()
        .zip(&mut y.new[1..n - 1])
        .zip(x.part[1..n - 1].iter().zip(&y.part[1..n - 1]))
        .zip(x.last[1..n - 1].iter().zip(&y.last[1..n - 1]));
    for (((nx, ny), (px, py)), (ox, oy)) in points {
        let (vx, vy) = (px + W_SMOOTH * before_x, py + W_SMOOTH * before_y);
        change += (vx - ox).abs() + (vy - oy).abs();
        (*nx, *ny) = (vx, vy);
        (before_x, before_y) = (vx, vy);
    }
    change
}

/// Whether a point of `new` is refused; checks only points off the cell they were last checked
/// on (module docs), and notes the cell of each point it checks and admits.
fn refused_sweep(grid: &Grid, x: &mut Axis, y: &mut Axis) -> bool {
    let n = x.new.len();
    let on_their_cells = x.new[1..n - 1]
        .iter()
        .zip(&x.edge[1..n - 1])
        .zip(y.new[1..n - 1].iter().zip(&y.edge[1..n - 1]))
        .all(|((&px, &ex), (&py, &ey))| on_cell(px, ex) & on_cell(py, ey));
    if on_their_cells {
        return false;
    }
    for i in 1..n - 1 {
        let p = Point {
            x: x.new[i],
            y: y.new[i],
        };
        if on_cell(p.x, x.edge[i]) && on_cell(p.y, y.edge[i]) {
            continue;
        }
        if refused_point(grid, p) {
            return true;
        }
        // Not refused, so on the map: truncation is the floor.
        x.edge[i] = (p.x as i64) as f64;
        y.edge[i] = (p.y as i64) as f64;
    }
    false
}

/// Whether `v` lies on the cell whose lower edge is `edge` (false for a NaN edge).
#[inline]
fn on_cell(v: f64, edge: f64) -> bool {
    edge <= v && v < edge + 1.0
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
    use super::super::{length, smooth, Smoother};
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::cell::CellId;

    fn open(w: u32, h: u32) -> Grid {
        Grid::from_blocked(w, h, vec![false; (w * h) as usize], Connectivity::Eight).unwrap()
    }

    fn cells(g: &Grid, coords: &[(i64, i64)]) -> Vec<CellId> {
        coords
            .iter()
            .map(|&(x, y)| g.cell(Coord::new(x, y)).unwrap())
            .collect()
    }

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
