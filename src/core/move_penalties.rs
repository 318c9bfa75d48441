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
use super::qtable::PAGE_CELLS;

/// How many times `unit` was added to each move of unwritten rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MovePenalties {
    actions: usize,
    /// The addition counted (formula 5's `r_b`); 0 before the first.
    unit: f64,
    pages: Vec<Option<Box<[u8]>>>,
    /// Pages allocated: while none is, every read returns at once.
    any: usize,
}

impl MovePenalties {
    /// None yet, for `cells` cells of `actions` actions.
    pub fn new(cells: usize, actions: usize) -> Self {
        MovePenalties {
            actions,
            unit: 0.0,
            pages: vec![None; cells.div_ceil(PAGE_CELLS)],
            any: 0,
        }
    }

    /// Counts `delta` once more on `cell`'s move `action`; false when it cannot be counted (a
    /// different or non-negative addition, or a full count): the caller writes the row.
    pub fn add(&mut self, cell: CellId, action: usize, delta: f64) -> bool {
        if delta >= 0.0 || (self.unit != 0.0 && self.unit != delta) {
            return false;
        }
        let i = cell.index();
        let Some(slot) = self.pages.get_mut(i / PAGE_CELLS) else {
            return false;
        };
        let actions = self.actions;
        let page = slot.get_or_insert_with(|| {
            self.any += 1;
            vec![0; PAGE_CELLS * actions].into_boxed_slice()
        });
        let count = &mut page[(i % PAGE_CELLS) * actions + action];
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
        if self.any == 0 {
            return 0.0;
        }
        let i = cell.index();
        match self.pages.get(i / PAGE_CELLS).and_then(Option::as_deref) {
            Some(page) => page[(i % PAGE_CELLS) * self.actions + action] as f64 * self.unit,
            None => 0.0,
        }
    }

    /// Adds `cell`'s counted additions to its row's `values`.
    #[inline]
    pub fn add_to_row(&self, cell: CellId, values: &mut [f64]) {
        if self.any == 0 {
            return;
        }
        let i = cell.index();
        if let Some(page) = self.pages.get(i / PAGE_CELLS).and_then(Option::as_deref) {
            let start = (i % PAGE_CELLS) * self.actions;
            for (v, &n) in values.iter_mut().zip(&page[start..start + self.actions]) {
                *v += n as f64 * self.unit;
            }
        }
    }

    /// Forgets `cell`'s counts (its row was written with them, or reads the prior afresh).
    #[inline]
    pub fn clear(&mut self, cell: CellId) {
        if self.any == 0 {
            return;
        }
        let i = cell.index();
        if let Some(page) = self
            .pages
            .get_mut(i / PAGE_CELLS)
            .and_then(Option::as_deref_mut)
        {
            let start = (i % PAGE_CELLS) * self.actions;
            page[start..start + self.actions].fill(0);
        }
    }

    /// The cells with any count.
    pub fn cells(&self) -> Vec<CellId> {
        let mut cells = Vec::new();
        for (p, page) in self.pages.iter().enumerate() {
            let Some(page) = page.as_deref() else {
                continue;
            };
            for (r, row) in page.chunks(self.actions.max(1)).enumerate() {
                if row.iter().any(|&n| n > 0) {
                    cells.push(CellId((p * PAGE_CELLS + r) as u32));
                }
            }
        }
        cells
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.any * PAGE_CELLS * self.actions
            + self.pages.len() * std::mem::size_of::<Option<Box<[u8]>>>()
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
