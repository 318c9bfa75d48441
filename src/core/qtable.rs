//! The dense Q-table: one row of action values per cell.

use super::cell::CellId;
use super::prior::ObstacleFreePrior;
use rand::Rng;
use std::sync::Arc;

/// Rows per page of storage.
pub const PAGE_CELLS: usize = 256;

/// Q-values stored row-major as `f32` (`cell * actions + action`). They start at 0, as in the
/// paper, in one dense array (the paper's learners touch most of the map), or at an
/// [`ObstacleFreePrior`] that is read for every row not yet written (one bit per cell says which),
/// stored in pages of [`PAGE_CELLS`] rows allocated on their first write: a query then costs
/// memory and time for the cells learning touches, not for the map.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    actions: usize,
    cells: usize,
    /// Zero tables: every row, dense.
    dense: Vec<f32>,
    /// Zero tables: each row's largest value, kept with every write (successor bootstraps then
    /// read one value instead of a row).
    best: Vec<f32>,
    /// Tables with a prior: the pages written so far.
    pages: Vec<Option<Box<[f32]>>>,
    prior: Option<Arc<ObstacleFreePrior>>,
    /// One bit per cell: the row holds its own values (only with a prior).
    written: Vec<u64>,
}

/// One row of action values, by value (a prior row is computed, not stored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    values: [f32; 8],
    len: usize,
}

impl std::ops::Deref for Row {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.values[..self.len]
    }
}

impl QTable {
    /// A table of zeros for `cells` cells with `actions` actions each.
    pub fn new(cells: usize, actions: usize) -> Self {
        QTable {
            actions,
            cells,
            dense: vec![0.0; cells * actions],
            best: vec![0.0; cells],
            pages: Vec::new(),
            prior: None,
            written: Vec::new(),
        }
    }

    /// A table that reads `prior` until a row is written.
    pub fn with_prior(cells: usize, actions: usize, prior: ObstacleFreePrior) -> Self {
        QTable {
            actions,
            cells,
            dense: Vec::new(),
            best: Vec::new(),
            pages: vec![None; cells.div_ceil(PAGE_CELLS)],
            prior: Some(Arc::new(prior)),
            written: vec![0; cells.div_ceil(64)],
        }
    }

    /// Actions per cell.
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Bytes held: the allocated pages, the page index and the written-row bits.
    pub fn bytes(&self) -> usize {
        let page = PAGE_CELLS * self.actions * std::mem::size_of::<f32>();
        (self.dense.len() + self.best.len()) * std::mem::size_of::<f32>()
            + self.pages.iter().flatten().count() * page
            + self.pages.len() * std::mem::size_of::<Option<Box<[f32]>>>()
            + self.written.len() * 8
    }

    /// The stored row of `cell`, if its page exists.
    #[inline]
    fn stored(&self, cell: CellId) -> Option<&[f32]> {
        let i = cell.index();
        if self.prior.is_none() {
            let start = i * self.actions;
            return self.dense.get(start..start + self.actions);
        }
        let page = self.pages[i / PAGE_CELLS].as_deref()?;
        let start = (i % PAGE_CELLS) * self.actions;
        Some(&page[start..start + self.actions])
    }

    /// The stored row of `cell` in a table with a prior, its page allocated (zeros) if need be.
    #[inline]
    fn stored_mut(&mut self, cell: CellId) -> &mut [f32] {
        let i = cell.index();
        let actions = self.actions;
        let page = self.pages[i / PAGE_CELLS]
            .get_or_insert_with(|| vec![0.0; PAGE_CELLS * actions].into_boxed_slice());
        let start = (i % PAGE_CELLS) * actions;
        &mut page[start..start + actions]
    }

    /// The prior to read for `cell`, if its row is not written yet.
    #[inline]
    fn pending(&self, cell: CellId) -> Option<&ObstacleFreePrior> {
        let prior = self.prior.as_deref()?;
        let i = cell.index();
        (self.written[i / 64] >> (i % 64) & 1 == 0).then_some(prior)
    }

    /// `Q(cell, action)`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> f64 {
        if self.prior.is_none() {
            return self.dense[cell.index() * self.actions + action] as f64;
        }
        match self.pending(cell) {
            Some(p) => p.value(cell, action) as f64,
            None => self.stored(cell).map_or(0.0, |row| row[action] as f64),
        }
    }

    /// Sets `Q(cell, action)`.
    #[inline]
    pub fn set(&mut self, cell: CellId, action: usize, value: f64) {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            self.dense[start + action] = value as f32;
            self.best[cell.index()] = row_max(&self.dense[start..start + self.actions]);
            return;
        }
        if self.pending(cell).is_some() {
            if let Some(p) = self.prior.clone() {
                p.row(cell, self.stored_mut(cell));
            }
            let i = cell.index();
            self.written[i / 64] |= 1 << (i % 64);
        }
        self.stored_mut(cell)[action] = value as f32;
    }

    /// The action values of `cell`.
    #[inline]
    pub fn row(&self, cell: CellId) -> Row {
        let mut row = Row {
            values: [0.0; 8],
            len: self.actions,
        };
        match self.pending(cell) {
            Some(p) => p.row(cell, &mut row.values[..self.actions]),
            None => {
                if let Some(stored) = self.stored(cell) {
                    row.values[..self.actions].copy_from_slice(stored);
                }
            }
        }
        row
    }

    /// `max_a Q(cell, a)`.
    #[inline]
    pub fn max(&self, cell: CellId) -> f64 {
        if self.prior.is_none() {
            return self.best[cell.index()] as f64;
        }
        self.with_row(cell, row_max) as f64
    }

    /// Runs `f` on the row of `cell`, stored or computed from the prior.
    #[inline(always)]
    fn with_row<T>(&self, cell: CellId, f: impl FnOnce(&[f32]) -> T) -> T {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            return f(&self.dense[start..start + self.actions]);
        }
        f(&self.row(cell))
    }

    /// The best action of `cell`, the lowest index among exact ties (deterministic).
    #[inline]
    pub fn argmax_first(&self, cell: CellId) -> usize {
        self.with_row(cell, argmax_first)
    }

    /// The best action of `cell`, ties broken uniformly at random.
    #[inline]
    pub fn argmax_random(&self, cell: CellId, rng: &mut impl Rng) -> usize {
        self.with_row(cell, |row| argmax_random(row, rng))
    }

    /// All values, row-major, and each row's largest, for a table without a prior (the
    /// learners' fast path). Whoever writes a value must update its row's largest.
    #[inline]
    pub fn dense_mut(&mut self) -> Option<(&mut [f32], &mut [f32])> {
        self.prior
            .is_none()
            .then_some((self.dense.as_mut_slice(), self.best.as_mut_slice()))
    }
}

/// The largest value of `row` (`-inf` for an empty row).
#[inline]
pub fn row_max(row: &[f32]) -> f32 {
    row.iter().copied().fold(f32::NEG_INFINITY, f32::max)
}

/// The index of the largest value of `row`, the lowest among exact ties.
#[inline]
pub fn argmax_first(row: &[f32]) -> usize {
    let mut best = 0;
    for (a, v) in row.iter().enumerate().skip(1) {
        if *v > row[best] {
            best = a;
        }
    }
    best
}

/// The index of the largest value of `row`, exact ties broken uniformly at random (the RNG is
/// drawn only when there is a tie).
#[inline]
pub fn argmax_random(row: &[f32], rng: &mut impl Rng) -> usize {
    let best = row_max(row);
    let ties = row.iter().filter(|v| **v == best).count();
    let mut pick = if ties > 1 {
        rng.random_range(0..ties)
    } else {
        0
    };
    for (a, v) in row.iter().enumerate() {
        if *v == best {
            if pick == 0 {
                return a;
            }
            pick -= 1;
        }
    }
    0
}
