//! Reading the table: a row, its best value and action, and the values a search or a TQL
//! step reads of a cell. A table with a prior computes an unwritten row from its successors'
//! state values (else the prior's `V0`) and formula 5's counted additions.

use super::rows::{argmax_first, argmax_random, row_max, Row};
use super::{copy_row, QTable};
use crate::core::cell::CellId;
use rand::Rng;

impl QTable {
    /// [`QTable::max`], remembering the largest value of an unwritten row until a state value
    /// changes: TQL's tests read the best value of each neighbour's row, and neighbouring cells
    /// share most neighbours, so a walk would otherwise compute each row several times.
    #[inline]
    pub fn max_remembered(&mut self, cell: CellId) -> f64 {
        if self.pending(cell).is_none() {
            return self.max(cell);
        }
        let i = cell.index();
        let epoch = self.epoch;
        if let Some(&[(v, e)]) = self.memo.get(i) {
            if e == epoch {
                return v;
            }
        }
        let v = row_max(&self.row(cell));
        if let Some(slot) = self.memo.get_or_insert(i) {
            slot[0] = (v, epoch);
        }
        v
    }

    /// The value an unwritten row of `cell` is computed from, as its best in one read: the
    /// state value a search left (else the prior's `V0`), when the row is unwritten and holds no
    /// counted formula 5 additions; `None` otherwise (a written row, or one with additions, is
    /// read with [`QTable::max_remembered`]). On an optimistic table it is at least the row's
    /// best, and equal to it where the search's values are exact (a found path's cells).
    #[inline]
    pub fn unwritten_value(&self, cell: CellId) -> Option<f64> {
        let prior = self.pending(cell)?;
        if self.penalties.any_on(cell) {
            return None;
        }
        Some(self.successor_estimate(prior, cell, prior.coord(cell)))
    }

    /// The prior's `V0` of `cell` (0 at the goal), an upper bound of its value on any map;
    /// `None` for a table without a prior.
    pub fn prior_value(&self, cell: CellId) -> Option<f64> {
        let prior = self.prior.as_deref()?;
        Some(if cell == prior.goal() {
            0.0
        } else {
            prior.v0_cell(cell)
        })
    }

    /// The best estimate of `cell`'s value in one read where possible: a written row's largest
    /// value, a kept state value, else the prior's `V0` (each an upper bound of the row's largest
    /// value when the table is optimistic, so a search may take it as its heuristic).
    #[inline]
    pub fn state_value(&self, cell: CellId) -> f64 {
        let Some(prior) = self.prior.as_deref() else {
            return self.best[cell.index()] as f64;
        };
        if cell == prior.goal() {
            return 0.0;
        }
        let kept = self.kept_value(cell);
        match self.pending(cell) {
            Some(_) => kept.unwrap_or_else(|| prior.v0_cell(cell)),
            None => {
                let row = self.stored(cell).map_or(0.0, row_max);
                kept.map_or(row, |k| k.min(row))
            }
        }
    }

    /// The action values of `cell`.
    #[inline]
    pub fn row(&self, cell: CellId) -> Row {
        let mut row = Row {
            values: [0.0; 8],
            len: self.actions,
        };
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            for (out, v) in row
                .values
                .iter_mut()
                .zip(&self.dense[start..start + self.actions])
            {
                *out = *v as f64;
            }
            return row;
        }
        match self.pending(cell) {
            Some(p) => {
                let at = p.coord(cell);
                let own = self.kept_value(cell);
                for a in 0..self.actions {
                    row.values[a] =
                        p.value_with(cell, at, a, own, |c, to| self.successor_estimate(p, c, to));
                }
                self.penalties
                    .add_to_row(cell, &mut row.values[..self.actions]);
            }
            None => {
                if let Some(stored) = self.stored(cell) {
                    copy_row(&mut row.values[..self.actions], stored);
                }
            }
        }
        row
    }

    /// [`QTable::row`] and, for each action, what [`QTable::unwritten_value`] gives its
    /// successor (`None` where that is none, or where the row is written, or the move stays
    /// or ends at the goal). An unwritten row is built from its successors' values, and a TQL
    /// step bootstraps each test from the same values: read together, they are read once.
    #[inline]
    pub fn row_with_successor_values(&self, cell: CellId) -> (Row, [Option<f64>; 8]) {
        let mut successors = [None; 8];
        let Some(p) = self.pending(cell) else {
            return (self.row(cell), successors);
        };
        let mut row = Row {
            values: [0.0; 8],
            len: self.actions,
        };
        let at = p.coord(cell);
        let own = self.kept_value(cell);
        for (a, known) in successors.iter_mut().enumerate().take(self.actions) {
            let read = std::cell::Cell::new(None);
            row.values[a] = p.value_with(cell, at, a, own, |c, to| {
                let v = self.successor_estimate(p, c, to);
                read.set(Some((c, v)));
                v
            });
            *known = read
                .get()
                .filter(|&(c, _)| {
                    c != cell && self.pending(c).is_some() && !self.penalties.any_on(c)
                })
                .map(|(_, v)| v);
        }
        self.penalties
            .add_to_row(cell, &mut row.values[..self.actions]);
        (row, successors)
    }

    /// `max_a Q(cell, a)`.
    #[inline]
    pub fn max(&self, cell: CellId) -> f64 {
        if self.prior.is_none() {
            return self.best[cell.index()] as f64;
        }
        row_max(&self.row(cell))
    }

    /// The best action of `cell`, the lowest index among exact ties (deterministic).
    #[inline]
    pub fn argmax_first(&self, cell: CellId) -> usize {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            return argmax_first(&self.dense[start..start + self.actions]);
        }
        argmax_first(&self.row(cell))
    }

    /// The best action of `cell`, ties broken uniformly at random.
    #[inline]
    pub fn argmax_random(&self, cell: CellId, rng: &mut impl Rng) -> usize {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            return argmax_random(&self.dense[start..start + self.actions], rng);
        }
        argmax_random(&self.row(cell), rng)
    }
}
