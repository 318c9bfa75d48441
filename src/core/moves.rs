//! What every move of a grid does, computed once per grid and shared by every query on it.
//!
//! The table is dense (`cell * actions + action`) and reference-counted, so each learning run,
//! and the obstacle-free prior, read it without rebuilding it: a planner serving many goals on
//! one map pays for it once, as a costmap is prepared once for many plans.

use crate::core::cell::CellId;
use crate::core::grid::Grid;
use std::sync::Arc;

/// Move-table entry of a move off the map.
pub const OFF_MAP: u32 = u32::MAX;
/// Move-table entry of a move into an obstacle (or cutting past one).
pub const REFUSED: u32 = u32::MAX - 1;

/// The target cell of every move, or [`OFF_MAP`] / [`REFUSED`].
#[derive(Clone, Debug, PartialEq)]
pub struct MoveTable {
    actions: usize,
    entries: Arc<[u32]>,
}

impl MoveTable {
    /// The table of `grid`'s moves.
    pub fn build(grid: &Grid) -> Self {
        let actions = grid.connectivity().action_count();
        let mut entries = Vec::with_capacity(grid.len() * actions);
        for c in 0..grid.len() as u32 {
            for a in 0..actions {
                entries.push(match grid.target(CellId(c), a) {
                    None => OFF_MAP,
                    Some(_) => grid.can_move(CellId(c), a).map_or(REFUSED, |n| n.0),
                });
            }
        }
        MoveTable {
            actions,
            entries: entries.into(),
        }
    }

    /// Actions per cell.
    #[inline]
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// The entry of `action` from `cell`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> u32 {
        self.entries[cell.index() * self.actions + action]
    }
}

/// Connected-component labels of the free cells (blocked cells: [`NO_COMPONENT`]).
pub const NO_COMPONENT: u32 = u32::MAX;

/// Labels every free cell with its component under `moves`, by breadth-first search.
pub fn components(grid: &Grid, moves: &MoveTable) -> Vec<u32> {
    let mut label = vec![NO_COMPONENT; grid.len()];
    let mut queue = Vec::new();
    let mut next = 0u32;
    for seed in 0..grid.len() {
        if label[seed] != NO_COMPONENT || grid.is_blocked(CellId(seed as u32)) {
            continue;
        }
        label[seed] = next;
        queue.clear();
        queue.push(seed as u32);
        while let Some(c) = queue.pop() {
            for a in 0..moves.actions() {
                let n = moves.get(CellId(c), a);
                if n < REFUSED && label[n as usize] == NO_COMPONENT {
                    label[n as usize] = next;
                    queue.push(n);
                }
            }
        }
        next += 1;
    }
    label
}
