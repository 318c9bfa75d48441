//! The last floor answer that cost its start's floor value, kept so that the next replan from
//! a cell along it need not read the path again (`replan_floor_values`).
//!
//! A replan whose kept path still costs the robot's floor value returns it with no search (a
//! person walked past, off the way). Finding that out read every cell along the path, two
//! cache lines a map row it crosses, and a second after the last replan those are cold: about
//! 15 us of a 200-cell path's replan on the Nav2 depot's costmap, most of it, where the tuned
//! A* on the same query takes 20-30 us. Why a kept record is enough:
//!
//! - A path that costs its first cell's floor value costs each later cell's too (the values
//!   are consistent: a suffix costing more than its first cell's value would make the whole
//!   cost more than the start's), so every suffix of it is a cheapest path while the floor is
//!   a lower bound.
//! - That stays true while no cell on it or beside it (the corners its diagonal moves pass)
//!   changes state, and no value is lowered: its moves, their costs and its cells' values are
//!   then what they were. The layer keeps a bit a map cell for the path and its neighbours, set
//!   when the first change after the answer is taken in (not by the replan), and taking a
//!   change in tests each changed cell's bit (the intake reads those cells anyway); a lowered
//!   floor or a new cost table drops the record's use.
//!
//! A kept path that is a suffix of an untouched record then answers at the cost of comparing
//! the two lists.

use super::GoalValues;
use crate::core::cell::CellId;

/// A floor answer whose every suffix costs its first cell's value ([`GoalValues::answer_floor`]).
#[derive(Clone, Debug, Default)]
pub(super) struct Verified {
    cells: Vec<CellId>,
    /// A bit a map cell: the path's cells and their eight neighbours, once [`Verified::marked`].
    near: Vec<u64>,
    /// Whether `near` marks `cells`: marking waits for the first change taken in after the
    /// answer, so that the replan does not pay it (a replan on an unchanged map never does).
    marked: bool,
    /// The cells whose marks `near` still holds from an earlier record, cleared when marking.
    stale: Vec<CellId>,
    /// A cell near the path changed state, or values were lowered, since it was recorded.
    touched: bool,
}
impl Verified {
    /// Whether `kept` (a path from the robot's cell) is a suffix of the record, untouched
    /// since: it costs the robot's value, the least any path can.
    pub(super) fn answers(&self, kept: &[CellId]) -> bool {
        !self.touched && !kept.is_empty() && self.cells.ends_with(kept)
    }

    /// Notes that `cell` changed state: the record no longer answers if it is near the path.
    #[inline]
    pub(super) fn note_changed(&mut self, cell: CellId) {
        let i = cell.index();
        if self
            .near
            .get(i / 64)
            .is_some_and(|w| w & (1 << (i % 64)) != 0)
        {
            self.touched = true;
        }
    }

    /// Notes that values were lowered or costs read anew: the record no longer answers.
    pub(super) fn touch(&mut self) {
        self.touched = true;
    }

    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        (self.cells.capacity() + self.stale.capacity()) * std::mem::size_of::<CellId>()
            + self.near.capacity() * std::mem::size_of::<u64>()
    }

    /// Marks the record's cells and their neighbours, the earlier record's marks cleared, for
    /// a change about to be taken in on a `width` x `height` map of `cells_on_map` cells.
    pub(super) fn mark_for_change(&mut self, width: i64, height: i64, cells_on_map: usize) {
        if self.marked || self.touched {
            return;
        }
        if self.near.len() != cells_on_map.div_ceil(64) {
            self.near = vec![0; cells_on_map.div_ceil(64)];
        } else {
            mark(&mut self.near, &self.stale, width, height, false);
        }
        self.stale.clear();
        mark(&mut self.near, &self.cells, width, height, true);
        self.marked = true;
    }
}

/// Sets (`on`) or clears in `near` the bits of `cells` and their neighbours on a `width` x
/// `height` map.
fn mark(near: &mut [u64], cells: &[CellId], width: i64, height: i64, on: bool) {
    for c in cells {
        let (x, y) = (c.index() as i64 % width, c.index() as i64 / width);
        for ny in (y - 1).max(0)..=(y + 1).min(height - 1) {
            for nx in (x - 1).max(0)..=(x + 1).min(width - 1) {
                let i = (ny * width + nx) as usize;
                let bit = 1u64 << (i % 64);
                if on {
                    near[i / 64] |= bit;
                } else {
                    near[i / 64] &= !bit;
                }
            }
        }
    }
}

impl GoalValues {
    /// Keeps `cells`, a floor answer that costs its first cell's value, for the next replans
    /// (nothing to do when it is a suffix of the untouched record already, as a robot driving
    /// its path asks). Only the cells are copied here; their marks wait for a change.
    pub(super) fn remember_answer(&mut self, cells: &[CellId]) {
        let record = self.verified.get_or_insert_with(Verified::default);
        if record.answers(cells) {
            return;
        }
        if record.marked {
            // The old marks stay until the next marking clears them (an unmarked record has
            // none of its own; the stale ones are older).
            std::mem::swap(&mut record.cells, &mut record.stale);
            record.marked = false;
        }
        record.cells.clear();
        record.cells.extend_from_slice(cells);
        record.touched = false;
    }

    /// Gets the record ready to see a change ([`Verified::note_changed`]).
    pub(super) fn mark_record(&mut self) {
        let (width, cells_on_map) = (self.width, self.g.len());
        let height = cells_on_map as i64 / width.max(1);
        if let Some(record) = self.verified.as_mut() {
            record.mark_for_change(width, height, cells_on_map);
        }
    }
}
