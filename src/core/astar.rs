//! The tuned reference A*: what every "x A*" figure is measured against.
//!
//! Tuned for grids as a robot planner's A* is: flat arrays indexed by cell (cost so far, parent
//! move, a generation stamp per cell so a query clears nothing), the grid's precomputed move
//! table, a binary heap of plain `(f, g, cell)` entries with lazy deletion, no hashing and no
//! allocation per expansion; the scratch is kept between queries on one map. Same moves and costs
//! as the learners ([`crate::core::grid`]): octile lengths without corner cutting, times each
//! entered cell's cost factor. The heuristic is the octile (4-connected: Manhattan) distance,
//! admissible since every factor is at least 1; ties in `f` go to the larger `g`. `f` is
//! compared to [`F_QUANTUM`]: octile sums taken along different routes differ in their last
//! bits, and compared exactly that noise, not `g`, breaks the ties of a plateau of equally good
//! cells, so the search spreads over the plateau (on the Nav2 depot, 20 queries expanded
//! 172,611 cells compared exactly).
//!
//! [`F_QUANTUM`]: F_QUANTUM

use crate::core::actions::OPPOSITE;
use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use crate::core::path::Path;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A found path, its cost and the search's effort.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The cells, start first.
    pub path: Path,
    /// Its cost (sum of move costs, in cells).
    pub cost: f64,
    /// Cells expanded.
    pub expanded: usize,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    /// `f` to [`F_QUANTUM`] ([`order_of`]).
    f: i64,
    g: f64,
    cell: u32,
}

/// Steps of `f` per cell the order tells apart: 2^24, about 6e-8 of a cell. The path found
/// costs the optimum to one quantum.
pub const F_QUANTUM: f64 = (1u64 << 24) as f64;

/// `f` as an ordered integer, monotone, ties within [`F_QUANTUM`].
#[inline]
fn order_of(f: f64) -> i64 {
    (f * F_QUANTUM) as i64
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    /// The heap pops the largest: the smallest `f`, then the largest `g`.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .cmp(&self.f)
            .then(self.g.total_cmp(&other.g))
            .then(other.cell.cmp(&self.cell))
    }
}

/// Per-cell memory of the search, reused by every query on grids of one size.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    generation: u32,
    stamp: Vec<u32>,
    g: Vec<f64>,
    /// The move that reached the cell; `CLOSED` set once expanded.
    parent: Vec<u8>,
    heap: BinaryHeap<Node>,
}

const CLOSED: u8 = 0x80;

impl Scratch {
    /// Bytes per cell of the arrays.
    pub const BYTES_PER_CELL: usize = 4 + 8 + 1;

    fn begin(&mut self, cells: usize) {
        if self.stamp.len() != cells {
            self.stamp = vec![0; cells];
            self.g = vec![0.0; cells];
            self.parent = vec![0; cells];
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        self.heap.clear();
    }
}

/// A cheapest path from `start` to `goal`, or `None` when there is none (or either is blocked).
pub fn search(grid: &Grid, start: CellId, goal: CellId, scratch: &mut Scratch) -> Option<Found> {
    if grid.is_blocked(start) || grid.is_blocked(goal) {
        return None;
    }
    let moves = grid.moves();
    let actions = moves.actions();
    let width = grid.width() as i64;
    let (gx, gy) = (goal.0 as i64 % width, goal.0 as i64 / width);
    let eight = actions == 8;
    let h = |c: u32| {
        let (dx, dy) = (
            (c as i64 % width - gx).unsigned_abs() as f64,
            (c as i64 / width - gy).unsigned_abs() as f64,
        );
        if eight {
            dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
        } else {
            dx + dy
        }
    };
    scratch.begin(grid.len());
    let generation = scratch.generation;
    let s = start.index();
    scratch.stamp[s] = generation;
    scratch.g[s] = 0.0;
    scratch.parent[s] = 0;
    scratch.heap.push(Node {
        f: order_of(h(start.0)),
        g: 0.0,
        cell: start.0,
    });
    let mut expanded = 0;
    while let Some(node) = scratch.heap.pop() {
        let c = node.cell as usize;
        if scratch.parent[c] & CLOSED != 0 || node.g > scratch.g[c] {
            continue;
        }
        if node.cell == goal.0 {
            return Some(Found {
                path: walk_back(grid, scratch, start, goal),
                cost: node.g,
                expanded,
            });
        }
        scratch.parent[c] |= CLOSED;
        expanded += 1;
        for a in 0..actions {
            let n = moves.get(CellId(node.cell), a);
            if n >= REFUSED {
                continue;
            }
            let ni = n as usize;
            let g = node.g + grid.move_cost(a, CellId(n));
            if scratch.stamp[ni] == generation {
                if scratch.parent[ni] & CLOSED != 0 || g >= scratch.g[ni] {
                    continue;
                }
            } else {
                scratch.stamp[ni] = generation;
            }
            scratch.g[ni] = g;
            scratch.parent[ni] = a as u8;
            scratch.heap.push(Node {
                f: order_of(g + h(n)),
                g,
                cell: n,
            });
        }
    }
    None
}

fn walk_back(grid: &Grid, scratch: &Scratch, start: CellId, goal: CellId) -> Path {
    let moves = grid.moves();
    let mut cells = vec![goal];
    let mut c = goal;
    while c != start {
        let a = (scratch.parent[c.index()] & !CLOSED) as usize;
        let back = moves.get(c, OPPOSITE[a]);
        c = CellId(back);
        cells.push(c);
    }
    cells.reverse();
    Path::new(cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::cell::Coord;

    #[test]
    fn octile_costs_and_no_corner_cutting() {
        let g = Grid::from_blocked(5, 5, vec![false; 25], Connectivity::Eight).unwrap();
        let goal = g.cell(Coord::new(4, 2)).unwrap();
        let found = search(&g, CellId(0), goal, &mut Scratch::default()).unwrap();
        assert!((found.cost - (2.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-12);
        // A 2x2 with one corner blocked: the diagonal would cut it, so two axis moves.
        let g =
            Grid::from_blocked(2, 2, vec![false, true, false, false], Connectivity::Eight).unwrap();
        let found = search(&g, CellId(0), CellId(3), &mut Scratch::default()).unwrap();
        assert_eq!(found.cost, 2.0);
        assert_eq!(found.path.cells(), &[CellId(0), CellId(2), CellId(3)]);
    }
}
