//! Paths and their validation.

use crate::core::cell::CellId;
use crate::core::grid::Grid;

/// Relative cost difference within which a robot's kept path counts as still optimal (the
/// replans return it unchanged, so that equally cheap paths do not flip, navigation2 #2381).
pub const KEEP_TOLERANCE: f64 = 1e-6;

/// A sequence of cells from start to goal, each one legal move from the last.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Path {
    cells: Vec<CellId>,
}

/// Why a sequence of cells is not a valid path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathDefect {
    /// No cells at all.
    #[error("the path is empty")]
    Empty,
    /// The first cell is not the start, or the last not the goal.
    #[error("the path does not run from the start to the goal")]
    WrongEnds,
    /// A cell outside the grid.
    #[error("cell {0} is outside the map")]
    OutOfBounds(u32),
    /// A blocked cell.
    #[error("cell {0} is blocked")]
    Blocked(u32),
    /// Two consecutive cells are not one legal move apart.
    #[error("cells {0} and {1} are not one legal move apart")]
    Gap(u32, u32),
    /// A cell appears twice.
    #[error("cell {0} appears twice")]
    Loop(u32),
}

impl Path {
    /// A path from its cells (not checked: see [`Path::validate`]).
    pub fn new(cells: Vec<CellId>) -> Self {
        Path { cells }
    }

    /// The rest of the path from `start` when it runs to `goal` (the kept path of a robot at
    /// `start`), in the path's own memory.
    pub fn into_suffix(mut self, start: CellId, goal: CellId) -> Option<Path> {
        let at = self.cells.iter().position(|&c| c == start)?;
        if self.cells.last() != Some(&goal) {
            return None;
        }
        self.cells.drain(..at);
        Some(self)
    }

    /// The cells, start first.
    pub fn cells(&self) -> &[CellId] {
        &self.cells
    }

    /// Number of moves (cells minus one).
    pub fn moves(&self) -> usize {
        self.cells.len().saturating_sub(1)
    }

    /// The path's cost on `grid`: each move's length times the entered cell's cost factor
    /// ([`crate::core::grid`]). Consecutive cells that are no legal move apart cost infinity.
    pub fn cost(&self, grid: &Grid) -> f64 {
        let moves = grid.moves();
        self.cells
            .windows(2)
            .map(|pair| {
                moves
                    .action_between(pair[0], pair[1])
                    .map_or(f64::INFINITY, |a| grid.move_cost(a, pair[1]))
            })
            .sum()
    }

    /// The path's Euclidean length in cells (moves of 1 and sqrt(2)), whatever the costs.
    pub fn length(&self, grid: &Grid) -> f64 {
        self.cells
            .windows(2)
            .map(|pair| {
                let (a, b) = (grid.coord(pair[0]), grid.coord(pair[1]));
                (((a.x - b.x).pow(2) + (a.y - b.y).pow(2)) as f64).sqrt()
            })
            .sum()
    }

    /// Checks that the path is contiguous, in bounds, obstacle-free, loop-free, from `start` to `goal`.
    pub fn validate(&self, grid: &Grid, start: CellId, goal: CellId) -> Result<(), PathDefect> {
        let (first, last) = match (self.cells.first(), self.cells.last()) {
            (Some(f), Some(l)) => (*f, *l),
            _ => return Err(PathDefect::Empty),
        };
        if first != start || last != goal {
            return Err(PathDefect::WrongEnds);
        }
        let mut seen = vec![false; grid.len()];
        for (i, &c) in self.cells.iter().enumerate() {
            if c.index() >= grid.len() {
                return Err(PathDefect::OutOfBounds(c.0));
            }
            if grid.is_blocked(c) {
                return Err(PathDefect::Blocked(c.0));
            }
            if std::mem::replace(&mut seen[c.index()], true) {
                return Err(PathDefect::Loop(c.0));
            }
            if i > 0 {
                let prev = self.cells[i - 1];
                if !grid.neighbours(prev).any(|n| n == c) {
                    return Err(PathDefect::Gap(prev.0, c.0));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;

    #[test]
    fn defects_are_named() {
        let g = Grid::from_blocked(3, 1, vec![false, true, false], Connectivity::Four).unwrap();
        let p = |v: &[u32]| Path::new(v.iter().map(|&i| CellId(i)).collect());
        assert_eq!(
            p(&[]).validate(&g, CellId(0), CellId(2)),
            Err(PathDefect::Empty)
        );
        assert_eq!(
            p(&[0, 2]).validate(&g, CellId(0), CellId(2)),
            Err(PathDefect::Gap(0, 2))
        );
        assert_eq!(
            p(&[0, 1, 2]).validate(&g, CellId(0), CellId(2)),
            Err(PathDefect::Blocked(1))
        );
        let open = Grid::from_blocked(3, 1, vec![false; 3], Connectivity::Four).unwrap();
        assert_eq!(
            p(&[0, 1, 0, 1, 2]).validate(&open, CellId(0), CellId(2)),
            Err(PathDefect::Loop(0))
        );
        assert_eq!(p(&[0, 1, 2]).validate(&open, CellId(0), CellId(2)), Ok(()));
    }
}
