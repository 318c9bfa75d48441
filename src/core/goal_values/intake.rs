//! Taking a map change into the layer: the lookaheads the changed cells' costs reach are
//! brought up to date and the inconsistent cells queued.

use super::{add, GoalValues, BLOCKED, NONE};
use crate::core::cell::CellId;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;

/// What the layer's values assume of `c`: its cost value, or [`BLOCKED`].
#[inline]
pub(super) fn state_of(grid: &Grid, c: CellId) -> u8 {
    grid.state(c)
}

impl GoalValues {
    /// The cells of `change` that may hold a value here (a run of theirs known): about what
    /// taking the change in looks at. A cheap count (a bit a run of 8), to weigh an intake
    /// before paying for it.
    pub fn changed_with_values(&self, change: &MapChange) -> u64 {
        if self.g.is_empty() {
            return 0;
        }
        let count = |cells: &[CellId]| {
            cells
                .iter()
                .filter(|c| self.known.may_hold(c.index()))
                .count() as u64
        };
        count(change.raised())
            + count(change.lowered())
            + count(change.new_obstacles())
            + count(change.freed())
    }

    /// Takes in `change` (now `grid`, the robot at `start`) without replanning: a change the
    /// robot's plan does not need to answer (off its path) must still reach the layer, or the
    /// next replan would read values of a map that is gone. Returns the cells whose lookahead
    /// was recomputed.
    ///
    /// A cell's cost is paid on entering it, so a cost that changed touches only the moves
    /// into the cell, and only when its value is known (`g` finite: otherwise no lookahead
    /// reads it yet, and it is read with the new cost once it is computed): a fall lowers
    /// each predecessor's lookahead in one comparison, a rise recomputes those that went through
    /// the cell at its old cost (`rhs(p) == c_old(p, c) + g(c)`). A cell that
    /// became blocked or free also changes its own moves and the diagonals past it, so it and
    /// its eight neighbours are recomputed.
    pub fn absorb(&mut self, grid: &Grid, start: CellId, change: &MapChange) -> u64 {
        if self.floor {
            return self.absorb_floor(grid, start, change);
        }
        // A map that gained its first costs or lost its last ones: the grid's table from now
        // on, the old one for the costs the values were computed with (`fits` allowed it).
        let before = std::sync::Arc::clone(&self.costs);
        if !self.costs.fits(grid) {
            self.costs = std::sync::Arc::new(super::FixedCosts::of(grid));
        }
        self.k_m += self.heuristic(self.last, start);
        self.last = start;
        if !change.is_empty() {
            self.next = Vec::new();
        }
        let mut touched: Vec<u32> = Vec::new();
        let mut around: Vec<u32> = Vec::with_capacity(9);
        for &c in change.new_obstacles().iter().chain(change.freed()) {
            if !self.known.may_hold_around(c.index()) {
                continue;
            }
            around.clear();
            around.push(c.0);
            around.extend(
                (0..self.actions)
                    .filter_map(|a| grid.target(c, a))
                    .map(|n| n.0),
            );
            // The cell and its neighbours: its own moves, the moves into it and the diagonals
            // past it. Lookaheads read values: with none known there, none of those moves is
            // read by a known lookahead, and none changes.
            if around.iter().any(|&n| self.g[n as usize] != NONE) {
                // Marked once taken (a cell whose lookahead is recomputed anyway is skipped by
                // the loop below; unmarked after it): a list without repeats, not sorted.
                for &n in &around {
                    if !self.marks.get(n as usize) {
                        self.marks.set(n as usize, true);
                        touched.push(n);
                    }
                }
            }
        }
        let mut raised: Vec<u32> = Vec::new();
        for (&c, fell) in change
            .raised()
            .iter()
            .map(|c| (c, false))
            .chain(change.lowered().iter().map(|c| (c, true)))
        {
            if !self.known.may_hold(c.index()) {
                continue;
            }
            let gc = self.g[c.index()];
            // A cell that flipped (its moves in and out are all recomputed with its
            // neighbours'). With a value its assumed state is exact.
            let was = self.assumed[c.index()];
            if gc == NONE || (was == BLOCKED) != grid.is_blocked(c) {
                continue;
            }
            let mut preds = [(CellId(0), 0usize); 8];
            let mut n = 0;
            for pa in self.predecessor_moves(grid, c) {
                preds[n] = pa;
                n += 1;
            }
            for &(p, a) in &preds[..n] {
                if p == self.goal || self.marks.get(p.index()) {
                    continue;
                }
                if fell {
                    let via = add(self.costs.get(grid, a, c), gc);
                    if via < self.rhs[p.index()] {
                        self.rhs[p.index()] = via;
                        self.push(p, start);
                    }
                } else if self.rhs[p.index()] == add(before.by_value(a, was), gc) {
                    // Only a lookahead that went through `c` at its old cost can rise. Marked
                    // too: it is recomputed whole below, so nothing else here need touch it.
                    self.marks.set(p.index(), true);
                    raised.push(p.0);
                }
            }
        }
        for &c in touched.iter().chain(&raised) {
            self.marks.set(c as usize, false);
        }
        let count = touched.len() + raised.len();
        for c in touched.into_iter().chain(raised) {
            self.update(grid, CellId(c), start);
        }
        // A cell without a value takes its state when it gets one.
        for &c in change.raised().iter().chain(change.lowered()) {
            if self.known.may_hold(c.index()) && self.g[c.index()] != NONE {
                self.assumed[c.index()] = state_of(grid, c);
            }
        }
        count as u64
    }
}
