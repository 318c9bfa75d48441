//! The generic reference: the `pathfinding` crate's A* with the same moves and costs, kept as a
//! cross-check of the tuned one ([`crate::core::astar`], which every figure is measured
//! against), and the connectivity check run before any learning.

use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::path::Path;

/// Whether `goal` can be reached from `start` by legal moves (the grid's component labels,
/// computed by one breadth-first pass over the map on first use and kept with the grid).
pub fn reachable(grid: &Grid, start: CellId, goal: CellId) -> bool {
    grid.connected(start, goal)
}

/// Fixed-point scale of the generic A*'s integer costs (it needs an `Ord` cost).
const SCALE: f64 = 1e6;

/// A cheapest path (costs in fixed point, so ties within 1e-6 of a cell may go either way), or
/// `None` when there is none.
pub fn astar(grid: &Grid, start: CellId, goal: CellId) -> Option<Path> {
    if grid.is_blocked(start) || grid.is_blocked(goal) {
        return None;
    }
    let g = grid.coord(goal);
    let eight = grid.connectivity().action_count() == 8;
    let heuristic = |c: &CellId| {
        let p = grid.coord(*c);
        let (dx, dy) = ((p.x - g.x).unsigned_abs(), (p.y - g.y).unsigned_abs());
        let d = if eight {
            dx.max(dy) as f64 + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy) as f64
        } else {
            (dx + dy) as f64
        };
        (d * SCALE).floor() as u64
    };
    let successors = |c: &CellId| {
        (0..grid.connectivity().action_count())
            .filter_map(|a| {
                let n = grid.can_move(*c, a)?;
                Some((n, (grid.move_cost(a, n) * SCALE).round() as u64))
            })
            .collect::<Vec<_>>()
    };
    let (cells, _cost) =
        pathfinding::directed::astar::astar(&start, successors, heuristic, |c| *c == goal)?;
    Some(Path::new(cells))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::cell::Coord;

    #[test]
    fn a_wall_makes_the_goal_unreachable() {
        // 3x3 with the middle column blocked.
        let blocked = (0..9).map(|i| i % 3 == 1).collect();
        let g = Grid::from_blocked(3, 3, blocked, Connectivity::Four).unwrap();
        assert!(!reachable(&g, CellId(0), CellId(2)));
        assert!(astar(&g, CellId(0), CellId(2)).is_none());
    }

    #[test]
    fn astar_counts_moves_and_costs_for_both_connectivities() {
        for (conn, moves, cost) in [
            (Connectivity::Four, 8, 8.0),
            (Connectivity::Eight, 4, 4.0 * std::f64::consts::SQRT_2),
        ] {
            let g = Grid::from_blocked(5, 5, vec![false; 25], conn).unwrap();
            let goal = g.cell(Coord::new(4, 4)).unwrap();
            let p = astar(&g, CellId(0), goal).unwrap();
            assert_eq!(p.moves(), moves);
            assert!((p.cost(&g) - cost).abs() < 1e-12);
        }
    }
}
