//! The reference planner: A* with the same moves, giving the optimal length every result is
//! reported against, and a connectivity check run before any learning.

use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::path::Path;

/// Whether `goal` can be reached from `start` by legal moves (the grid's component labels,
/// computed by one breadth-first pass over the map on first use and kept with the grid).
pub fn reachable(grid: &Grid, start: CellId, goal: CellId) -> bool {
    grid.connected(start, goal)
}

/// A shortest path in moves (every move costs 1, as every move earns the same step reward), or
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
        if eight {
            dx.max(dy)
        } else {
            dx + dy
        }
    };
    let (cells, _cost) = pathfinding::directed::astar::astar(
        &start,
        |c| grid.neighbours(*c).map(|n| (n, 1u64)).collect::<Vec<_>>(),
        heuristic,
        |c| *c == goal,
    )?;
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
    fn astar_counts_moves_for_both_connectivities() {
        for (conn, expected) in [(Connectivity::Four, 8), (Connectivity::Eight, 4)] {
            let g = Grid::from_blocked(5, 5, vec![false; 25], conn).unwrap();
            let goal = g.cell(Coord::new(4, 4)).unwrap();
            assert_eq!(astar(&g, CellId(0), goal).unwrap().moves(), expected);
        }
    }
}
