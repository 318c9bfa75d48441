//! Reading a path out of the values: the cheapest move from each cell, ties to the kept path.

use super::{add, GoalValues, NONE, NO_MOVE, UNIT};
use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use crate::core::path::Path;

impl GoalValues {
    /// The cheapest path from `start` read from the values: the cheapest move (`c + g`) at
    /// each cell, ties to `prefer`'s next cell (the kept path) when it is one of them.
    pub fn path(&self, grid: &Grid, start: CellId, prefer: Option<&[CellId]>) -> Option<Path> {
        if self.is_compact() {
            return self.compact_path(grid, start);
        }
        if self.g.get(start.index()).is_none_or(|&g| g == NONE) {
            return None;
        }
        // The recorded moves are the same reading, when nothing changed since and no kept
        // path through the start asks for its ties.
        let kept = prefer.and_then(|p| Some(&p[p.iter().position(|&c| c == start)?..]));
        match kept {
            // A kept path as cheap as the start's exact value is one of the cheapest: it comes
            // back as it is, one cost a cell, instead of read again from eight neighbours.
            Some(kept) if self.costs_the_value(grid, kept) => {
                return Some(Path::new(kept.to_vec()));
            }
            None if !self.next.is_empty() => return self.recorded_path(grid, start),
            _ => {}
        }
        let moves = grid.moves();
        let table = &self.costs;
        let mut cells = vec![start];
        let mut at = start;
        let mut along = prefer.and_then(|p| p.iter().position(|&c| c == start));
        while at != self.goal {
            if cells.len() > self.g.len() {
                return None;
            }
            let mut best = (NONE, u32::MAX);
            let mut costs = [NONE; 8];
            for (a, slot) in costs.iter_mut().enumerate().take(self.actions) {
                let n = moves.get(at, a);
                if n >= REFUSED {
                    continue;
                }
                *slot = add(table.get(grid, a, CellId(n)), self.g[n as usize]);
                if *slot < best.0 {
                    best = (*slot, n);
                }
            }
            if best.0 == NONE {
                return None;
            }
            let kept_next = along
                .zip(prefer)
                .and_then(|(i, p)| p.get(i + 1).copied())
                .filter(|&next| {
                    (0..self.actions).any(|a| moves.get(at, a) == next.0 && costs[a] == best.0)
                });
            let next = match kept_next {
                Some(n) => {
                    along = along.map(|i| i + 1);
                    n
                }
                None => {
                    along = None;
                    CellId(best.1)
                }
            };
            cells.push(next);
            at = next;
        }
        Some(Path::new(cells))
    }

    /// Whether `cells` (from a cell with a value) is a path to the goal of legal moves costing
    /// exactly that cell's value: then, the values being exact there, it is a cheapest path,
    /// and every move along it is one of the cheapest the values would read.
    pub(super) fn costs_the_value(&self, grid: &Grid, cells: &[CellId]) -> bool {
        let Some(&first) = cells.first() else {
            return false;
        };
        self.g[first.index()] != NONE && self.fixed_cost(grid, cells) == Some(self.g[first.index()])
    }

    /// What `cells` cost on `grid` in fixed point, when they are a path to the goal of legal
    /// moves.
    pub(super) fn fixed_cost(&self, grid: &Grid, cells: &[CellId]) -> Option<u64> {
        if cells.last() != Some(&self.goal) {
            return None;
        }
        let moves = grid.moves();
        let mut sum = 0u64;
        for step in cells.windows(2) {
            let (at, next) = (step[0], step[1]);
            let a = moves.action_between(at, next)?;
            sum += self.costs.get(grid, a, next);
        }
        Some(sum)
    }

    /// The path along the recorded moves ([`GoalValues::record_moves`]), read ahead
    /// ([`GoalValues::read_ahead`]).
    pub(super) fn recorded_path(&self, grid: &Grid, start: CellId) -> Option<Path> {
        // The recorded moves were legal on this map (they are dropped on any change), so a
        // move's target is the cell's index plus the move's offset: one read a cell, not two.
        let moves = grid.moves();
        let mut cells =
            Vec::with_capacity(self.heuristic(start, self.goal) as usize / UNIT as usize + 2);
        cells.push(start);
        let mut at = start.0 as i64;
        let mut ahead = 0u8;
        let len = self.next.len() as i64;
        while at != i64::from(self.goal.0) {
            let a = self.next[at as usize];
            if a == NO_MOVE || cells.len() > self.next.len() {
                return None;
            }
            let s = moves.offset(usize::from(a));
            ahead ^= self.read_ahead(at, s, len);
            at += s;
            cells.push(CellId(at as u32));
        }
        std::hint::black_box(ahead);
        Some(Path::new(cells))
    }

    /// Reads the recorded moves a few moves ahead of `at` in the direction `step` (an index
    /// offset) and returns them folded, for a walk along the moves to pass to `black_box`.
    /// Each read of a walk waits for the last (a cell's move says where the next is), and a
    /// second after the last request the moves are cold: a cache miss a map row the path
    /// crosses. Reads ahead, independent of the chain, put several of those misses in flight
    /// at once, and paths run straight for a while. `bench --day` on the Nav2 depot's costmap,
    /// the replan of a request to a cached goal (paths of 253 cells at the median): 22.6-26.8 us
    /// without, 17.1-18.0 us reading 8 moves ahead, 15.2-15.8 us reading 4, 8 and 12 ahead
    /// (medians of 180 requests, two runs each); on the AWS warehouse's, 31.2-31.6 us without,
    /// 18.2-22.4 us with (4, 8 and 12).
    #[inline]
    pub(super) fn read_ahead(&self, at: i64, step: i64, len: i64) -> u8 {
        let mut folded = 0;
        for k in READ_AHEAD {
            let far = at + k * step;
            if (0..len).contains(&far) {
                folded ^= self.next[far as usize];
            }
        }
        folded
    }
}

/// How many moves ahead [`GoalValues::read_ahead`] reads.
const READ_AHEAD: [i64; 3] = [4, 8, 12];
