//! Reading what a learning run settled on: the greedy path of a table, and whether a walked
//! path has zero Bellman residual (the default profile's convergence test).

use crate::core::cell::CellId;
use crate::core::env::Env;
use crate::core::grid::Grid;
use crate::core::path::Path;
use crate::core::qtable::QTable;

/// Reusable visited marks for reading greedy paths (a stamp per cell, so no clearing).
pub(crate) struct GreedyScratch {
    stamp: Vec<u32>,
    current: u32,
}

impl GreedyScratch {
    pub(crate) fn new(cells: usize) -> Self {
        GreedyScratch {
            stamp: vec![0; cells],
            current: 0,
        }
    }

    /// The greedy path from `start`, or `None` when it loops or runs into a refused move.
    pub(crate) fn path(
        &mut self,
        grid: &Grid,
        q: &QTable,
        start: CellId,
        goal: CellId,
    ) -> Option<Path> {
        self.current = self.current.wrapping_add(1);
        if self.current == 0 {
            self.stamp.fill(0);
            self.current = 1;
        }
        let mut cells = vec![start];
        let mut c = start;
        self.stamp[c.index()] = self.current;
        while c != goal {
            c = grid.can_move(c, q.argmax_first(c))?;
            if self.stamp[c.index()] == self.current {
                return None;
            }
            self.stamp[c.index()] = self.current;
            cells.push(c);
        }
        Some(Path::new(cells))
    }
}

/// Whether every move of `path` is greedy (its value the best of its cell, ties allowed) and has
/// zero Bellman residual in the stored values: `Q(s, a) = r + gamma * max Q(s', .)`. Zero tables
/// store `f32` and are compared in it exactly. Tables with a prior store `f64` and are compared
/// to [`RESIDUAL_TOLERANCE`] relative: their unwritten rows are sums of state values and costs
/// taken in another order than a written row's, which differ in the last bits.
pub(crate) fn is_settled(env: &Env<'_>, q: &QTable, path: &[CellId], gamma: f64) -> bool {
    path.windows(2).all(|pair| {
        let Some(a) = (0..env.actions()).find(|&a| env.step(pair[0], a).next == pair[1]) else {
            return false;
        };
        let t = env.step(pair[0], a);
        let expected = if t.terminal {
            t.reward
        } else {
            t.reward + gamma * q.max(t.next)
        };
        let value = q.get(pair[0], a);
        if !q.has_prior() {
            return value == q.max(pair[0]) && (expected as f32) as f64 == value;
        }
        let tolerance = RESIDUAL_TOLERANCE * value.abs().max(1.0);
        value >= q.max(pair[0]) - tolerance && (expected - value).abs() <= tolerance
    })
}

/// Relative tolerance of the Bellman residual in `f64` tables: far below any cost difference of
/// two paths (a path's cost is a sum of 1, sqrt(2) and cost factors), far above rounding.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;
