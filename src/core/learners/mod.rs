//! The learners: one episode of each, from start until the goal, the step cap or cancellation.
//!
//! - [`qlearning`]: the paper's baselines, Q-learning (formula 1) with Boltzmann or segmented
//!   epsilon-greedy selection.
//! - [`tql`]: tentative Q-learning (formulas 2-4).
//! - [`lookahead`]: deep tentative tests over a rolling window (extension `lookahead`).
//!
//! The rolling-window transfer that turns TQL into TQL-RWKT lives in [`crate::core::transfer`].

mod guide;
mod keys;
pub mod lookahead;
pub mod qlearning;
pub mod tql;

use super::cell::CellId;

/// What one episode did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EpisodeTrace {
    /// Moves made (refused moves count: the robot spent the step).
    pub steps: u64,
    /// Whether the goal was reached.
    pub reached: bool,
    /// Whether the stop callback asked to end learning.
    pub cancelled: bool,
}

/// How often, in moves, a long episode asks the stop callback.
pub(crate) const STOP_POLL_STEPS: u64 = 1024;

/// The loop-erased trajectory of an episode: a valid, loop-free path from its first cell.
///
/// Dense position index per cell, so each recorded move costs O(1) amortised.
#[derive(Clone, Debug)]
pub struct LoopErasedPath {
    position: Vec<u32>,
    path: Vec<CellId>,
}

const NOT_ON_PATH: u32 = u32::MAX;

impl LoopErasedPath {
    /// A recorder for a grid of `cells` cells.
    pub fn new(cells: usize) -> Self {
        LoopErasedPath {
            position: vec![NOT_ON_PATH; cells],
            path: Vec::new(),
        }
    }

    /// Forgets the path and starts again at `start`.
    pub fn restart(&mut self, start: CellId) {
        for c in self.path.drain(..) {
            self.position[c.index()] = NOT_ON_PATH;
        }
        self.push(start);
    }

    /// Records that the robot is now at `cell`, cutting any loop this closes.
    pub fn push(&mut self, cell: CellId) {
        let at = self.position[cell.index()];
        if at != NOT_ON_PATH {
            for c in self.path.drain(at as usize + 1..) {
                self.position[c.index()] = NOT_ON_PATH;
            }
            return;
        }
        self.position[cell.index()] = self.path.len() as u32;
        self.path.push(cell);
    }

    /// The path so far.
    pub fn path(&self) -> &[CellId] {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loops_are_erased() {
        let mut p = LoopErasedPath::new(10);
        p.restart(CellId(0));
        for c in [1, 2, 3, 1, 4, 5, 4, 6] {
            p.push(CellId(c));
        }
        let ids: Vec<u32> = p.path().iter().map(|c| c.0).collect();
        assert_eq!(ids, vec![0, 1, 4, 6]);
        p.restart(CellId(9));
        assert_eq!(p.path(), &[CellId(9)]);
    }
}
