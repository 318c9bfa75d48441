//! What a look-ahead search reads of the table for each cell it reaches: the cell's estimate
//! (its heuristic) and whether it lies on, or next to, a kept path's exact tail.
//!
//! A fresh plan's first search runs on a table that holds nothing but its prior, so every
//! estimate is the prior's `V0` and no cell is exact. Read through the table, each reached
//! cell cost a page lookup for a kept value, a bit lookup for a written row and two for the
//! exact marks before the prior was computed; [`PriorGuide`] computes `V0` alone, and the
//! search is compiled once for each guide.

use crate::core::cell::CellId;
use crate::core::prior::ObstacleFreePrior;
use crate::core::qtable::QTable;

/// Rank of a cell on a kept path's exact tail ([`QTable::is_exact`]).
pub(super) const RANK_EXACT: u32 = 3 << super::keys::DEPTH_BITS;
/// Rank of a cell next to one ([`QTable::is_near_exact`]).
pub(super) const RANK_NEAR: u32 = 2 << super::keys::DEPTH_BITS;

/// The table as a search reads it.
pub(super) trait Guide {
    /// The cell's estimate of its value (0 at the goal): an upper bound when the table is
    /// optimistic, so the search may take it as its heuristic.
    fn estimate(&self, cell: CellId) -> f64;
    /// Whether the cell's value is exact on this map (a kept path's tail): it ends a search
    /// as the goal does.
    fn is_exact(&self, cell: CellId) -> bool;
    /// The cell's tie-break rank: [`RANK_EXACT`], [`RANK_NEAR`] or 0.
    fn rank(&self, cell: CellId) -> u32;
}

/// Every read through the table.
pub(super) struct TableGuide<'a> {
    pub(super) q: &'a QTable,
    pub(super) goal: CellId,
}

impl Guide for TableGuide<'_> {
    #[inline]
    fn estimate(&self, cell: CellId) -> f64 {
        if cell == self.goal {
            0.0
        } else {
            self.q.state_value(cell)
        }
    }

    #[inline]
    fn is_exact(&self, cell: CellId) -> bool {
        self.q.is_exact(cell)
    }

    #[inline]
    fn rank(&self, cell: CellId) -> u32 {
        if self.q.is_exact(cell) {
            RANK_EXACT
        } else if self.q.is_near_exact(cell) {
            RANK_NEAR
        } else {
            0
        }
    }
}

/// A table holding its prior alone ([`QTable::pristine_prior`]): `V0` computed, nothing
/// exact. Reads what [`TableGuide`] would on such a table, without the lookups.
pub(super) struct PriorGuide<'a> {
    pub(super) prior: &'a ObstacleFreePrior,
    pub(super) goal: CellId,
}

impl Guide for PriorGuide<'_> {
    #[inline]
    fn estimate(&self, cell: CellId) -> f64 {
        if cell == self.goal {
            0.0
        } else {
            self.prior.v0_cell(cell)
        }
    }

    #[inline]
    fn is_exact(&self, _cell: CellId) -> bool {
        false
    }

    #[inline]
    fn rank(&self, _cell: CellId) -> u32 {
        0
    }
}
