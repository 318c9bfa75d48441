//! The dense Q-table: one row of action values per cell.

use super::cell::CellId;
use rand::Rng;

/// Q-values stored row-major as `f32` (`cell * actions + action`); all start at 0, as in the paper.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    actions: usize,
    values: Vec<f32>,
}

impl QTable {
    /// A table of zeros for `cells` cells with `actions` actions each.
    pub fn new(cells: usize, actions: usize) -> Self {
        QTable {
            actions,
            values: vec![0.0; cells * actions],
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

    /// Bytes held by the values.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f32>()
    }

    /// `Q(cell, action)`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> f64 {
        self.values[cell.index() * self.actions + action] as f64
    }

    /// Sets `Q(cell, action)`.
    #[inline]
    pub fn set(&mut self, cell: CellId, action: usize, value: f64) {
        self.values[cell.index() * self.actions + action] = value as f32;
    }

    /// The action values of `cell`.
    #[inline]
    pub fn row(&self, cell: CellId) -> &[f32] {
        let start = cell.index() * self.actions;
        &self.values[start..start + self.actions]
    }

    /// `max_a Q(cell, a)`.
    #[inline]
    pub fn max(&self, cell: CellId) -> f64 {
        self.row(cell)
            .iter()
            .copied()
            .fold(f32::NEG_INFINITY, f32::max) as f64
    }

    /// The best action of `cell`, the lowest index among exact ties (deterministic).
    #[inline]
    pub fn argmax_first(&self, cell: CellId) -> usize {
        let row = self.row(cell);
        let mut best = 0;
        for (a, v) in row.iter().enumerate().skip(1) {
            if *v > row[best] {
                best = a;
            }
        }
        best
    }

    /// The best action of `cell`, ties broken uniformly at random.
    #[inline]
    pub fn argmax_random(&self, cell: CellId, rng: &mut impl Rng) -> usize {
        let row = self.row(cell);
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
    }
}
