//! The layer's move costs in fixed point: a table by move length and the entered cell's cost
//! value, for the grid's factors, so that reading a cost is a lookup.

use super::fixed;
use crate::core::cell::CellId;
use crate::core::grid::{Grid, MOVE_LENGTH};

/// Move costs in fixed point by move length and the entered cell's cost value.
#[derive(Clone, Debug)]
pub(super) struct FixedCosts {
    factors: [f64; 101],
    pub(super) table: [[u64; 101]; 2],
}

impl FixedCosts {
    pub(super) fn of(grid: &Grid) -> FixedCosts {
        let factors = *grid.cost_factors();
        let mut table = [[0u64; 101]; 2];
        for (length, row) in table.iter_mut().enumerate() {
            // Actions 0..4 are straight, 4..8 diagonal (MOVE_LENGTH's order).
            let a = if length == 0 { 0 } else { 4 };
            for (v, slot) in row.iter_mut().enumerate() {
                *slot = fixed(MOVE_LENGTH[a] * factors[v]);
            }
        }
        FixedCosts { factors, table }
    }

    /// The cost of the legal move `action` into `next`, as `fixed(grid.move_cost(..))`.
    #[inline]
    pub(super) fn get(&self, grid: &Grid, action: usize, next: CellId) -> u64 {
        self.table[usize::from(action >= 4)][grid.cost_value(next) as usize]
    }

    /// The cost of the move `action` into a cell of cost value `value`.
    #[inline]
    pub(super) fn by_value(&self, action: usize, value: u8) -> u64 {
        self.table[usize::from(action >= 4)][usize::from(value.min(100))]
    }

    /// Whether the table is `grid`'s (the same factors).
    pub(super) fn fits(&self, grid: &Grid) -> bool {
        self.factors == *grid.cost_factors()
    }

    /// Whether values computed under this table stay right on `grid` once its table is taken
    /// up and the cells whose cost changed are taken in: the same factors, or one of the two
    /// maps without costs. A map without costs reads every cell as value 0, which costs a plain
    /// move under any multiplier, so between it and a costed map the costs differ only on the
    /// cells whose value changed, and a change lists those. (Otherwise a map's first cost, or
    /// the last one leaving, as a person walks onto a map without costs and off it, dropped
    /// every layer.)
    pub(super) fn compatible(&self, grid: &Grid) -> bool {
        let uniform = |f: &[f64; 101]| f.iter().all(|&x| x == 1.0);
        let theirs = grid.cost_factors();
        self.factors == *theirs
            || (uniform(&self.factors) && theirs[0] == 1.0)
            || (uniform(theirs) && self.factors[0] == 1.0)
    }
}
