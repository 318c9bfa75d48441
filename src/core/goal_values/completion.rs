//! Completing a layer for the whole map (the goal-value cache, between requests), and the
//! cheapest moves recorded after it, so that a request from any start reads its path out a byte
//! a cell.

use super::{add, FixedCosts, GoalValues, Work, NONE, NO_MOVE};
use crate::core::actions::OPPOSITE;
use crate::core::cell::CellId;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use crate::core::path::Path;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

impl GoalValues {
    /// Computes every cell's value, not only those a start needs (the goal-value cache does this
    /// between requests, so that a request from any start reads its path out). A layer never
    /// completed is replaced by a Dijkstra search from the goal over every cell that reaches
    /// it (exact, as D* Lite's values, at a fraction of its cost a cell); a completed one
    /// processes the changes queued since until none is left. Returns the cells processed.
    pub fn complete(&mut self, grid: &Grid) -> u64 {
        if self.is_compact() || self.g.len() != grid.len() {
            // Nothing but the moves is left: computed again from nothing.
            *self = GoalValues::with_ties(grid, self.goal, self.last, self.ties)
                .with_floor(self.floor_requested);
        }
        if !self.costs.fits(grid) {
            self.costs = std::sync::Arc::new(FixedCosts::of(grid));
            self.complete = false;
            self.floor = false;
        }
        if self.floor {
            // Floor values are exact on their floor map already; nothing waits.
            return 0;
        }
        if self.complete && !self.floor_requested {
            let mut work = Work::default();
            let _ = self.compute_until(grid, self.last, None, u64::MAX, &mut work);
            self.record_moves(grid);
            return work.processed;
        }
        self.g.fill(NONE);
        self.rhs.resize(self.g.len(), NONE);
        self.rhs.fill(NONE);
        self.queue.clear();
        self.k_m = 0;
        // Computed on `grid` as it is now.
        self.assume(grid);
        self.known.all();
        let goal = self.goal.index();
        self.g[goal] = 0;
        self.rhs[goal] = 0;
        let processed = match Buckets::for_costs(&self.costs) {
            Some(buckets) => self.settle_from_goal(grid, buckets),
            None => self.settle_from_goal(grid, Heap::default()),
        };
        // Every settled cell's lookahead is its value (Bellman's equation at the fixed point).
        self.rhs.copy_from_slice(&self.g);
        self.complete = true;
        if self.floor_requested {
            self.become_floor();
        }
        processed
    }

    /// Dijkstra's search from the goal over every cell that reaches it, with `g` at infinity
    /// but the goal's: each cell's value is set once it is final. Records each cell's cheapest
    /// move as it goes, as [`GoalValues::record_moves`] would after. Returns the cells settled.
    pub(super) fn settle_from_goal(&mut self, grid: &Grid, mut open: impl MonotoneQueue) -> u64 {
        let mut next = std::mem::take(&mut self.next);
        next.clear();
        next.resize(self.g.len(), NO_MOVE);
        let processed = self.settle_recording(grid, &mut open, &mut next);
        self.next = next;
        processed
    }

    fn settle_recording(
        &mut self,
        grid: &Grid,
        open: &mut impl MonotoneQueue,
        next: &mut [u8],
    ) -> u64 {
        if grid.is_blocked(self.goal) {
            // Nothing moves into a blocked cell.
            return 1;
        }
        let moves = grid.moves();
        let values = grid.cost_values();
        let mut processed = 0;
        open.push(0, self.goal.0);
        while let Some((gu, u)) = open.pop() {
            let at = u as usize;
            if gu > self.g[at] {
                continue;
            }
            processed += 1;
            // Between free cells a move is legal both ways (the same cells beside a diagonal),
            // so the cells that move into `u` are those `u` moves to. All of them enter `u`,
            // so two costs serve them.
            let value = values.get(at).copied().unwrap_or(0);
            let cost = [self.costs.by_value(0, value), self.costs.by_value(4, value)];
            for (b, p) in moves.legal_targets(at) {
                // `a` is the move from `p` into `u`.
                let a = OPPOSITE[b];
                let via = gu + cost[usize::from(a >= 4)];
                if via < self.g[p] {
                    self.g[p] = via;
                    next[p] = a as u8;
                    open.push(via, p as u32);
                } else if via == self.g[p] && (a as u8) < next[p] {
                    // Every move into `p` comes before `p` is settled (it is from a cell at
                    // least a move cheaper, so in a lower bucket): the first of the cheapest
                    // moves wins, as the values are read.
                    next[p] = a as u8;
                }
            }
        }
        processed
    }

    /// Records every cell's cheapest move from the values (first of the cheapest, as
    /// [`GoalValues::path`] reads them).
    pub(super) fn record_moves(&mut self, grid: &Grid) {
        let moves = grid.moves();
        let mut next = vec![NO_MOVE; self.g.len()];
        for (c, slot) in next.iter_mut().enumerate() {
            if self.g[c] == NONE || c == self.goal.index() {
                continue;
            }
            let mut best = NONE;
            for a in 0..self.actions {
                let n = moves.get(CellId(c as u32), a);
                if n >= REFUSED {
                    continue;
                }
                let via = add(self.costs.get(grid, a, CellId(n)), self.g[n as usize]);
                if via < best {
                    best = via;
                    *slot = a as u8;
                }
            }
        }
        self.next = next;
    }

    /// Keeps of a complete layer only its recorded moves, a byte a cell (the goal-value cache
    /// does this to the goals it used least before it drops any): a start on the same map still
    /// reads its cheapest path, but nothing can be repaired, so a changed map builds the layer
    /// again. Returns whether it was compacted (a layer not complete, or with no moves recorded,
    /// is left as it is).
    pub fn compact(&mut self) -> bool {
        let floor_gone = self.floor && !self.floor_exact();
        if self.is_compact() || !self.is_complete() || floor_gone || self.next.len() != self.g.len()
        {
            return false;
        }
        self.g = Vec::new();
        self.rhs = Vec::new();
        self.assumed = Vec::new();
        self.queue = BinaryHeap::new();
        self.known = super::known::KnownRuns::new(self.width as usize, 0);
        self.marks = super::known::CellMarks::new(0);
        self.above = super::known::CellMarks::new(0);
        self.verified = None;
        true
    }

    /// Whether only the recorded moves are kept ([`GoalValues::compact`]). A compact layer fits
    /// no grid ([`GoalValues::fits`]): whatever would repair it builds a new one.
    pub fn is_compact(&self) -> bool {
        self.g.is_empty() && !self.next.is_empty()
    }

    /// The cheapest path from `start` along a compact layer's recorded moves, on the map the
    /// layer was completed on (the caller knows it is that map); `None` when the layer is not
    /// compact, is for another shape, or records no way from `start`.
    pub fn compact_path(&self, grid: &Grid, start: CellId) -> Option<Path> {
        if !self.is_compact() || self.next.len() != grid.len() || self.width != grid.width() as i64
        {
            return None;
        }
        self.recorded_path(grid, start)
    }

    /// Whether every cell's value was computed once (changes since may wait in the queue).
    pub fn was_completed(&self) -> bool {
        self.complete
    }

    /// Whether every cell's value is computed and no change waits in the queue.
    pub fn is_complete(&self) -> bool {
        self.complete
            && (self.floor
                || self
                    .queue
                    .iter()
                    .all(|e| self.g[e.cell as usize] == self.rhs[e.cell as usize]))
    }
}

/// The open list of [`GoalValues::settle_from_goal`]: keys popped never below the last popped.
pub(super) trait MonotoneQueue {
    fn push(&mut self, key: u64, cell: u32);
    /// An entry whose key is the smallest, or within the queue's slack of it (see [`Buckets`]).
    fn pop(&mut self) -> Option<(u64, u32)>;
}

/// Dial's buckets (Dial, 1969), each as wide as the cheapest move or narrower: a cell popped
/// from the lowest bucket cannot be lowered by another in the same bucket (that would take a
/// move cheaper than the bucket's width), so its value is final whatever the order within the
/// bucket. A push and a pop are O(1); the buckets form a ring as long as the dearest move.
struct Buckets {
    /// Keys shifted right by this give the bucket.
    shift: u32,
    ring: Vec<Vec<(u64, u32)>>,
    /// The bucket being emptied (absolute, not in the ring).
    at: u64,
    len: usize,
}

impl Buckets {
    /// Buckets beyond this many (moves many times dearer than the cheapest) fall back to a heap.
    const MAX_RING: u64 = 1 << 12;

    /// Buckets for moves of `costs`; `None` when the ring would be past [`Buckets::MAX_RING`].
    fn for_costs(costs: &FixedCosts) -> Option<Buckets> {
        let all = costs.table.iter().flatten().copied();
        let cheapest = all.clone().min()?.max(1);
        let dearest = all.max()?;
        let shift = 63 - cheapest.leading_zeros();
        let size = (dearest >> shift) + 2;
        (size <= Self::MAX_RING).then(|| Buckets {
            shift,
            ring: (0..size).map(|_| Vec::new()).collect(),
            at: 0,
            len: 0,
        })
    }
}

impl MonotoneQueue for Buckets {
    fn push(&mut self, key: u64, cell: u32) {
        let slot = (key >> self.shift) % self.ring.len() as u64;
        self.ring[slot as usize].push((key, cell));
        self.len += 1;
    }

    fn pop(&mut self) -> Option<(u64, u32)> {
        if self.len == 0 {
            return None;
        }
        loop {
            let slot = (self.at % self.ring.len() as u64) as usize;
            if let Some(e) = self.ring[slot].pop() {
                self.len -= 1;
                return Some(e);
            }
            self.at += 1;
        }
    }
}

/// A binary heap, exact: for move costs too far apart for [`Buckets`].
#[derive(Default)]
pub(super) struct Heap(BinaryHeap<Reverse<(u64, u32)>>);

impl MonotoneQueue for Heap {
    fn push(&mut self, key: u64, cell: u32) {
        self.0.push(Reverse((key, cell)));
    }

    fn pop(&mut self) -> Option<(u64, u32)> {
        self.0.pop().map(|Reverse(e)| e)
    }
}
