//! The dense Q-table: one row of action values per cell.

use super::cell::CellId;
use super::prior::ObstacleFreePrior;
use rand::Rng;
use std::sync::Arc;

/// Q-values stored row-major as `f32` (`cell * actions + action`). They start at 0, as in the
/// paper, or at an [`ObstacleFreePrior`] that is read for every row not yet written (one bit per
/// cell says which), so only the rows learning touches are ever computed.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    actions: usize,
    values: Vec<f32>,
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
            values: vec![0.0; cells * actions],
            prior: None,
            written: Vec::new(),
        }
    }

    /// A table that reads `prior` until a row is written.
    pub fn with_prior(cells: usize, actions: usize, prior: ObstacleFreePrior) -> Self {
        QTable {
            actions,
            values: vec![0.0; cells * actions],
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
        self.values.len() / self.actions.max(1)
    }

    /// Bytes held by the values (and the written-row bits).
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f32>() + self.written.len() * 8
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
        match self.pending(cell) {
            Some(p) => p.value(cell, action) as f64,
            None => self.values[cell.index() * self.actions + action] as f64,
        }
    }

    /// Sets `Q(cell, action)`.
    #[inline]
    pub fn set(&mut self, cell: CellId, action: usize, value: f64) {
        let start = cell.index() * self.actions;
        if self.pending(cell).is_some() {
            if let Some(p) = self.prior.clone() {
                p.row(cell, &mut self.values[start..start + self.actions]);
            }
            let i = cell.index();
            self.written[i / 64] |= 1 << (i % 64);
        }
        self.values[start + action] = value as f32;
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
                let start = cell.index() * self.actions;
                row.values[..self.actions].copy_from_slice(&self.values[start..start + self.actions]);
            }
        }
        row
    }

    /// `max_a Q(cell, a)`.
    #[inline]
    pub fn max(&self, cell: CellId) -> f64 {
        self.with_row(cell, |row| row.iter().copied().fold(f32::NEG_INFINITY, f32::max)) as f64
    }

    /// Runs `f` on the row of `cell`, stored or computed from the prior.
    #[inline]
    fn with_row<T>(&self, cell: CellId, f: impl FnOnce(&[f32]) -> T) -> T {
        if self.prior.is_some() {
            f(&self.row(cell))
        } else {
            let start = cell.index() * self.actions;
            f(&self.values[start..start + self.actions])
        }
    }

    /// The best action of `cell`, the lowest index among exact ties (deterministic).
    #[inline]
    pub fn argmax_first(&self, cell: CellId) -> usize {
        self.with_row(cell, |row| {
            let mut best = 0;
            for (a, v) in row.iter().enumerate().skip(1) {
                if *v > row[best] {
                    best = a;
                }
            }
            best
        })
    }

    /// The best action of `cell`, ties broken uniformly at random.
    #[inline]
    pub fn argmax_random(&self, cell: CellId, rng: &mut impl Rng) -> usize {
        self.with_row(cell, |row| {
            let best = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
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
        })
    }
}
