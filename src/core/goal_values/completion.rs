//! Completing a layer for the whole map (the goal-value cache, between requests), and the
//! cheapest moves recorded after it, so that a request from any start reads its path out a byte
//! a cell.

use super::{add, FixedCosts, GoalValues, Work, NONE, NO_MOVE};
use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use std::collections::BinaryHeap;

impl GoalValues {
    /// Computes every cell's value, not only those a start needs (the goal-value cache does this
    /// between requests, so that a request from any start reads its path out). A layer never
    /// completed is replaced by a Dijkstra search from the goal over every cell that reaches
    /// it (exact, as D* Lite's values, at a fraction of its cost a cell); a completed one
    /// processes the changes queued since until none is left. Returns the cells processed.
    pub fn complete(&mut self, grid: &Grid) -> u64 {
        if !self.costs.fits(grid) {
            self.costs = FixedCosts::of(grid);
            self.complete = false;
        }
        if self.complete {
            let mut work = Work::default();
            let _ = self.compute_until(grid, self.last, None, u64::MAX, &mut work);
            self.record_moves(grid);
            return work.processed;
        }
        self.g.fill(NONE);
        self.rhs.fill(NONE);
        self.queue.clear();
        self.k_m = 0;
        // Computed on `grid` as it is now.
        self.assume(grid);
        self.known.all();
        let goal = self.goal.index();
        self.g[goal] = 0;
        self.rhs[goal] = 0;
        let mut open: BinaryHeap<std::cmp::Reverse<(u64, u32)>> = BinaryHeap::new();
        open.push(std::cmp::Reverse((0, self.goal.0)));
        let mut processed = 0;
        let mut preds: Vec<(CellId, u64)> = Vec::with_capacity(8);
        while let Some(std::cmp::Reverse((gu, u))) = open.pop() {
            if gu > self.g[u as usize] {
                continue;
            }
            processed += 1;
            preds.clear();
            preds.extend(self.predecessors(grid, CellId(u)));
            for &(p, c) in &preds {
                let via = add(c, gu);
                if via < self.g[p.index()] {
                    self.g[p.index()] = via;
                    open.push(std::cmp::Reverse((via, p.0)));
                }
            }
        }
        // Every settled cell's lookahead is its value (Bellman's equation at the fixed point).
        self.rhs.copy_from_slice(&self.g);
        self.complete = true;
        self.record_moves(grid);
        processed
    }

    /// Records every cell's cheapest move from the values (first of the cheapest, as
    /// [`GoalValues::path`] reads them).
    fn record_moves(&mut self, grid: &Grid) {
        let moves = grid.moves();
        let mut next = vec![NO_MOVE; self.g.len()];
        for (c, slot) in next.iter_mut().enumerate() {
            if self.g[c] == NONE || c == self.goal.index() {
                continue;
            }
            let mut best = NONE;
            for a in 0..self.actions {
                let n = moves.get(CellId(c as u32), a);
                if n >= REFUSED {
                    continue;
                }
                let via = add(self.costs.get(grid, a, CellId(n)), self.g[n as usize]);
                if via < best {
                    best = via;
                    *slot = a as u8;
                }
            }
        }
        self.next = next;
    }

    /// Whether every cell's value was computed once (changes since may wait in the queue).
    pub fn was_completed(&self) -> bool {
        self.complete
    }

    /// Whether every cell's value is computed and no change waits in the queue.
    pub fn is_complete(&self) -> bool {
        self.complete
            && self
                .queue
                .iter()
                .all(|e| self.g[e.cell as usize] == self.rhs[e.cell as usize])
    }
}
