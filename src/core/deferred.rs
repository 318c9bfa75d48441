//! The repairs a replan left for later ([`crate::core::relax`]): D* Lite's queue, kept with the
//! Q-table from one replan to the next.
//!
//! An entry's key bounds what a path from the robot through its cell can earn. The robot moves
//! between replans, and a key taken from an old position is off by at most the free distance
//! it moved (times the step reward's size), so instead of keying every entry again, D* Lite's
//! `km` adds the distances up: an entry stored with key `k` when the sum was `km0` bounds its
//! key now by `k + |r| (km - km0)`, and entries are stored as `k - |r| km0` so that one number
//! orders them all. A replan whose known path earns more than the top's bound leaves the queue
//! as it is, at the cost of one look.

use crate::core::cell::CellId;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What an entry asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Carry the cell's raised value to its predecessors.
    Raised,
    /// Back up a lowered cell and its neighbours (`true`: the cell was an obstacle).
    Lowered(bool),
}

/// A deferred repair.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// The key less `|r| km` at the time it was stored.
    stored: f64,
    /// The cell.
    pub cell: CellId,
    /// What to do.
    pub task: Task,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.stored
            .total_cmp(&other.stored)
            .then(other.cell.0.cmp(&self.cell.0))
    }
}

/// The queue of repairs, highest key first, with the robot's distance moved since it began.
#[derive(Clone, Debug, Default)]
pub struct Deferred {
    heap: BinaryHeap<Entry>,
    /// Free distance the robot moved between the replans the queue has seen, times `|r|`.
    km: f64,
    /// The robot's cell at the last replan.
    start: Option<CellId>,
}

impl PartialEq for Deferred {
    /// Queues compare by what waits in them, not by order.
    fn eq(&self, other: &Self) -> bool {
        let cells = |d: &Deferred| {
            let mut c: Vec<(u32, bool)> = d
                .heap
                .iter()
                .map(|e| (e.cell.0, e.task == Task::Raised))
                .collect();
            c.sort_unstable();
            c
        };
        cells(self) == cells(other)
    }
}

impl Deferred {
    /// Takes the robot's new cell, `moved` (free distance times `|r|`) from the last one.
    pub fn move_start(&mut self, start: CellId, moved: impl FnOnce(CellId) -> f64) {
        if let Some(last) = self.start.filter(|&s| s != start) {
            self.km += moved(last);
        }
        self.start = Some(start);
    }

    /// Queues `cell` with its key for the robot where it is now.
    pub fn push(&mut self, key: f64, cell: CellId, task: Task) {
        self.heap.push(Entry {
            stored: key - self.km,
            cell,
            task,
        });
    }

    /// The largest key any entry can have now, if any waits.
    pub fn top_bound(&self) -> Option<f64> {
        self.heap.peek().map(|e| e.stored + self.km)
    }

    /// Takes the entry of the largest stored key.
    pub fn pop(&mut self) -> Option<Entry> {
        self.heap.pop()
    }

    /// Entries waiting.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether nothing waits.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}
