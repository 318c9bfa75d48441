//! Line-of-sight shortcuts (the `any_angle` section of [`super`]'s docs).

use super::{refused, Point};
use crate::core::cell::{CellId, Coord};
use crate::core::grid::Grid;

/// The cells of the segment between the centres of `a` and `b` with the length of the segment in
/// each (in cells); cells it touches only at a corner come with length 0. `visit` returns false
/// to stop; so does this function then.
fn trace(a: Coord, b: Coord, mut visit: impl FnMut(Coord, f64) -> bool) -> bool {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let (nx, ny) = (dx.abs(), dy.abs());
    let (sx, sy) = (dx.signum(), dy.signum());
    let total = ((dx * dx + dy * dy) as f64).sqrt();
    // Boundary m (1-based) along x is crossed at t = (2m - 1) / (2 nx); compared exactly in
    // integers as (2m - 1) ny against (2n - 1) nx.
    let (mut m, mut k) = (1i64, 1i64);
    let mut cell = a;
    let mut t_prev = 0.0;
    loop {
        let x_left = m <= nx;
        let y_left = k <= ny;
        if !x_left && !y_left {
            return visit(cell, (1.0 - t_prev) * total);
        }
        let order = match (x_left, y_left) {
            (true, false) => std::cmp::Ordering::Less,
            (false, true) => std::cmp::Ordering::Greater,
            _ => ((2 * m - 1) * ny).cmp(&((2 * k - 1) * nx)),
        };
        let t = match order {
            std::cmp::Ordering::Greater => (2 * k - 1) as f64 / (2 * ny) as f64,
            _ => (2 * m - 1) as f64 / (2 * nx) as f64,
        };
        if !visit(cell, (t - t_prev) * total) {
            return false;
        }
        t_prev = t;
        match order {
            std::cmp::Ordering::Less => {
                cell.x += sx;
                m += 1;
            }
            std::cmp::Ordering::Greater => {
                cell.y += sy;
                k += 1;
            }
            std::cmp::Ordering::Equal => {
                // Through a corner: the two cells beside it are touched, as a diagonal move's.
                let sides = [
                    Coord::new(cell.x + sx, cell.y),
                    Coord::new(cell.x, cell.y + sy),
                ];
                if !sides.into_iter().all(|s| visit(s, 0.0)) {
                    return false;
                }
                cell.x += sx;
                cell.y += sy;
                m += 1;
                k += 1;
            }
        }
    }
}

/// The cost of the segment between the centres of `a` and `b`, integrated along it; `None` when
/// it touches a refused cell.
fn segment_cost(grid: &Grid, a: Coord, b: Coord) -> Option<f64> {
    let mut cost = 0.0;
    let clear = trace(a, b, |c, len| {
        if refused(grid, c) {
            return false;
        }
        if let Some(id) = grid.cell(c) {
            cost += len * grid.cost_factor(id);
        }
        true
    });
    clear.then_some(cost)
}

/// Relative slack when comparing a shortcut's cost with the grid path's (rounding only).
const COST_SLACK: f64 = 1e-9;

pub(super) fn any_angle(grid: &Grid, cells: &[CellId]) -> Vec<Point> {
    let coords: Vec<Coord> = cells.iter().map(|&c| grid.coord(c)).collect();
    let Some(&first) = coords.first() else {
        return Vec::new();
    };
    // The grid path's cost integrated along its polyline, from its start to each cell.
    let mut along = Vec::with_capacity(cells.len());
    along.push(0.0);
    for w in cells.windows(2) {
        let (p, q) = (coords[along.len() - 1], coords[along.len()]);
        let len = (((p.x - q.x).pow(2) + (p.y - q.y).pow(2)) as f64).sqrt();
        let step = 0.5 * len * (grid.cost_factor(w[0]) + grid.cost_factor(w[1]));
        along.push(along[along.len() - 1] + step);
    }
    let mut kept = vec![0];
    let mut anchor = 0;
    while anchor + 1 < coords.len() {
        let mut reach = anchor + 1;
        for j in anchor + 2..coords.len() {
            let budget = along[j] - along[anchor];
            match segment_cost(grid, coords[anchor], coords[j]) {
                Some(c) if c <= budget * (1.0 + COST_SLACK) => reach = j,
                _ => break,
            }
        }
        kept.push(reach);
        anchor = reach;
    }
    // Nav2's `linearInterpolation`: floor(d) - 1 points a cell apart after each kept cell, so a
    // single move adds none (a point at a diagonal move's corner would stand on a side cell).
    let mut out = vec![Point::centre(first)];
    for w in kept.windows(2) {
        let (a, b) = (Point::centre(coords[w[0]]), Point::centre(coords[w[1]]));
        let d = a.distance(b);
        for k in 1..d.floor() as usize {
            let t = k as f64 / d;
            out.push(Point {
                x: a.x + t * (b.x - a.x),
                y: a.y + t * (b.y - a.y),
            });
        }
        out.push(b);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::test_grids::{cells, open};
    use super::super::{length, refused, smooth, Point, Smoother};
    use super::*;
    use crate::core::actions::Connectivity;

    #[test]
    fn a_segment_is_traced_through_every_cell_it_crosses_with_its_lengths() {
        let mut seen = Vec::new();
        trace(Coord::new(0, 0), Coord::new(3, 1), |c, l| {
            seen.push((c, l));
            true
        });
        let total: f64 = seen.iter().map(|s| s.1).sum();
        assert!((total - 10f64.sqrt()).abs() < 1e-12);
        let at: Vec<Coord> = seen.iter().map(|s| s.0).collect();
        // (0.5, 0.5) -> (3.5, 1.5) crosses x = 1 at y 0.67 and meets the corner (2, 1): the
        // cells beside it, (2, 0) and (1, 1), are touched with length 0.
        let expected = [(0, 0), (1, 0), (2, 0), (1, 1), (2, 1), (3, 1)];
        assert_eq!(at, expected.map(|(x, y)| Coord::new(x, y)).to_vec());
        assert_eq!((seen[2].1, seen[3].1), (0.0, 0.0));
    }

    #[test]
    fn any_angle_cuts_the_staircase_on_open_ground_but_not_through_walls() {
        let g = open(10, 10);
        let path = cells(&g, &[(0, 0), (1, 1), (2, 1), (3, 1), (4, 2)]);
        let p = smooth(&g, &path, Smoother::AnyAngle).points;
        assert_eq!(p.first(), Some(&Point::centre(Coord::new(0, 0))));
        assert_eq!(p.last(), Some(&Point::centre(Coord::new(4, 2))));
        assert!((length(&p) - 20f64.sqrt()).abs() < 1e-9);
        let mut blocked = vec![false; 100];
        blocked[10 + 2] = true; // (2, 1) sits on the straight line
        let walled = Grid::from_blocked(10, 10, blocked, Connectivity::Eight).unwrap();
        let around = cells(
            &walled,
            &[(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 1), (4, 2)],
        );
        let p = smooth(&walled, &around, Smoother::AnyAngle).points;
        assert!(p.iter().all(|q| !refused(&walled, q.cell())));
    }
}
