//! Formula 5's additions to rows that still read the prior, kept as counts beside them.
//!
//! On a live costmap every update brings new obstacles (people's discs), and formula 5 adds
//! `r_b` to each move into one. Most of those moves start from cells whose rows were never
//! written (a table with an [`crate::core::prior::ObstacleFreePrior`] reads them from the prior),
//! and writing one means computing all of its actions from the prior first: measured on the
//! Nav2 depot costmap with five people, 85% of formula 5's 0.2 ms an update. So an unwritten
//! row's additions are counted here instead (a byte per move, in pages allocated where people
//! walk) and read with the row: `Q(s, a)` is the same number either way, whenever it is read.
//! A row that gets written takes its additions with it.

use super::cell::CellId;
use super::qtable::Paged;

/// How many times `unit` was added to each move of unwritten rows.
#[derive(Clone, Debug, PartialEq)]
pub struct MovePenalties {
    /// The addition counted (formula 5's `r_b`); 0 before the first.
    unit: f64,
    counts: Paged<u8>,
}

impl Default for MovePenalties {
    fn default() -> Self {
        MovePenalties::new(0, 0)
    }
}

impl MovePenalties {
    /// None yet, for `cells` cells of `actions` actions.
    pub fn new(cells: usize, actions: usize) -> Self {
        MovePenalties {
            unit: 0.0,
            counts: Paged::new(cells, actions, 0),
        }
    }

    /// Counts `delta` once more on `cell`'s move `action`; false when it cannot be counted (a
    /// different or non-negative addition, or a full count): the caller writes the row.
    pub fn add(&mut self, cell: CellId, action: usize, delta: f64) -> bool {
        if delta >= 0.0 || (self.unit != 0.0 && self.unit != delta) {
            return false;
        }
        let Some(row) = self.counts.get_or_insert(cell.index()) else {
            return false;
        };
        let count = &mut row[action];
        if *count == u8::MAX {
            return false;
        }
        *count += 1;
        self.unit = delta;
        true
    }

    /// The additions counted on `cell`'s move `action`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> f64 {
        if self.counts.is_empty() {
            return 0.0;
        }
        match self.counts.get(cell.index()) {
            Some(row) => row[action] as f64 * self.unit,
            None => 0.0,
        }
    }

    /// Whether no addition was ever counted (one counted and cleared again still counts).
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// Whether any addition is counted on `cell`'s moves.
    #[inline]
    pub fn any_on(&self, cell: CellId) -> bool {
        !self.counts.is_empty()
            && self
                .counts
                .get(cell.index())
                .is_some_and(|row| row.iter().any(|&n| n > 0))
    }

    /// Adds `cell`'s counted additions to its row's `values`.
    #[inline]
    pub fn add_to_row(&self, cell: CellId, values: &mut [f64]) {
        if self.counts.is_empty() {
            return;
        }
        if let Some(row) = self.counts.get(cell.index()) {
            for (v, &n) in values.iter_mut().zip(row) {
                *v += n as f64 * self.unit;
            }
        }
    }

    /// Forgets `cell`'s counts (its row was written with them, or reads the prior afresh).
    #[inline]
    pub fn clear(&mut self, cell: CellId) {
        if self.counts.is_empty() {
            return;
        }
        if let Some(row) = self.counts.get_mut(cell.index()) {
            row.fill(0);
        }
    }

    /// The cells with any count.
    pub fn cells(&self) -> Vec<CellId> {
        let mut cells = Vec::new();
        self.counts.for_each(|i, row| {
            if row.iter().any(|&n| n > 0) {
                cells.push(CellId(i as u32));
            }
        });
        cells
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.counts.bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_add_up_and_clear_and_refuse_another_unit() {
        let mut p = MovePenalties::new(600, 8);
        let c = CellId(300);
        assert_eq!(p.get(c, 2), 0.0);
        assert!(p.add(c, 2, -5.0) && p.add(c, 2, -5.0) && p.add(c, 7, -5.0));
        assert_eq!(p.get(c, 2), -10.0);
        let mut row = [1.0; 8];
        p.add_to_row(c, &mut row);
        assert_eq!((row[2], row[7], row[0]), (-9.0, -4.0, 1.0));
        assert!(!p.add(c, 1, -4.0) && !p.add(c, 1, 3.0));
        assert_eq!(p.cells(), vec![c]);
        p.clear(c);
        assert_eq!(p.get(c, 2), 0.0);
        assert!(p.cells().is_empty());
    }
}
