//! The goal-value cache (`value_cache_bytes`): what each plan learned, kept by its goal cell, so
//! that a later request to the same goal from any start learns from it instead of from nothing.
//!
//! Robots go to the same few places all day (docks, chargers, shelves). A plan's Q-table and
//! goal-rooted value layer ([`crate::core::goal_values`]) hold the cost to that goal for every
//! cell they reached, and nothing in them depends on the start: a request from another start
//! is a replan with an empty change, which extends the layer only past what it already knows
//! (a start on a cached path reads its plan straight out).
//!
//! # Interpretations
//!
//! - **By bytes, least recently used first.** Each entry is weighed by the bytes of its table,
//!   its layer and its path; past the budget the least recently used entries go. An entry being
//!   planned with is out of the cache ([`ValueCache::take`]), so a goal in use is never
//!   dropped, and the last one put back is always kept, whatever its size: with a budget of 0
//!   the cache keeps the current goal's values alone, as the paper's replan does.
//! - **Kept current.** Every map change is taken into every entry when it arrives
//!   ([`ValueCache::absorb`]: formula 5 on the table, the layer's repair queued, nothing
//!   searched), so the entries all hold the map the node holds; the grid is shared, not
//!   counted. A map of another shape empties the cache.

use crate::core::cell::Coord;
use crate::core::change::{ChangeError, MapChange};
use crate::core::goal_values::GoalValues;
use crate::core::grid::Grid;
use crate::core::path::Path;
use crate::core::planner::{FreshWork, Kept, Plan};
use crate::core::qtable::QTable;
use crate::core::transfer;
use std::sync::Arc;

/// The default budget: 256 MiB.
pub const DEFAULT_BYTES: usize = 256 << 20;

/// What the last plan to one goal learned.
#[derive(Clone, Debug)]
pub struct CachedGoal {
    /// The map the values are for.
    pub grid: Arc<Grid>,
    /// The goal cell.
    pub goal: Coord,
    /// The Q-table the plan ended with.
    pub q_table: QTable,
    /// The plan's path, when it converged (a replan from a cell on it may keep it).
    pub path: Option<Path>,
    /// What the last fresh plan to this goal tested (bounds a replan's work).
    pub fresh_work: Option<FreshWork>,
    /// The goal-rooted value layer (`replan_goal_values`).
    pub goal_values: Option<GoalValues>,
}

impl CachedGoal {
    /// What `plan` (to `goal`, on `grid`) learned; the path is kept when it converged.
    pub fn of_plan(grid: Arc<Grid>, goal: Coord, plan: Plan) -> CachedGoal {
        let converged = plan.learning.converged_at_episode.is_some();
        CachedGoal {
            grid,
            goal,
            q_table: plan.q_table,
            path: plan.learning.path.filter(|_| converged),
            fresh_work: plan.fresh_work,
            goal_values: plan.goal_values,
        }
    }

    /// Bytes held: the table, the layer and the path (the grid is shared).
    pub fn bytes(&self) -> usize {
        self.q_table.bytes()
            + self.goal_values.as_ref().map_or(0, GoalValues::bytes)
            + self.path.as_ref().map_or(0, |p| p.cells().len() * 4)
            + std::mem::size_of::<CachedGoal>()
    }

    /// What a plan on `grid` keeps of this entry: the change since its map, when it has one.
    pub fn into_kept(self, grid: &Arc<Grid>) -> Result<Kept, ChangeError> {
        let change = if Arc::ptr_eq(&self.grid, grid) {
            MapChange::default()
        } else {
            MapChange::between(&self.grid, grid)?
        };
        Ok(Kept {
            q_table: self.q_table,
            change,
            previous: self.path,
            fresh_work: self.fresh_work,
            goal_values: self.goal_values,
        })
    }

    /// Takes the map `grid` in, searching nothing: formula 5 (with `r_b`) on the table's moves
    /// into new obstacles, the layer's lookaheads recomputed where the change touches its
    /// values. Returns the cells changed; `Err` when the map has another shape.
    pub fn absorb(&mut self, grid: &Arc<Grid>, r_b: f64) -> Result<usize, ChangeError> {
        if Arc::ptr_eq(&self.grid, grid) {
            return Ok(0);
        }
        let change = MapChange::between(&self.grid, grid)?;
        self.absorb_change(grid, &change, r_b);
        Ok(change.len())
    }

    /// Completes the entry's value layer ([`GoalValues::complete`]), making one when it has
    /// none (a fresh plan's entry): a request to the goal from any start then reads its path
    /// out. Returns the cells processed (0 when there was nothing to do or the goal is not on
    /// the map).
    pub fn complete(&mut self) -> u64 {
        let grid = Arc::clone(&self.grid);
        let Some(goal) = grid.cell(self.goal) else {
            return 0;
        };
        let layer = self
            .goal_values
            .get_or_insert_with(|| GoalValues::new(&grid, goal, goal));
        if layer.is_complete() {
            return 0;
        }
        layer.complete(&grid)
    }

    /// [`CachedGoal::absorb`] with the change from the entry's map to `grid` already known.
    pub fn absorb_change(&mut self, grid: &Arc<Grid>, change: &MapChange, r_b: f64) {
        let q = &mut self.q_table;
        if q.cells() == grid.len() && q.actions() == grid.connectivity().action_count() {
            transfer::penalize_moves_into(grid, q, change.new_obstacles(), r_b);
        }
        if let Some(layer) = self.goal_values.as_mut() {
            if layer.fits(grid) {
                let at = layer.robot();
                layer.absorb(grid, at, change);
            } else {
                self.goal_values = None;
            }
        }
        self.grid = Arc::clone(grid);
    }
}

/// One cached goal and when it was last used.
#[derive(Clone, Debug)]
struct Slot {
    entry: CachedGoal,
    bytes: usize,
    used: u64,
}

/// The cache: entries by goal, weighed in bytes, the least recently used dropped first.
#[derive(Clone, Debug)]
pub struct ValueCache {
    budget: usize,
    slots: Vec<Slot>,
    clock: u64,
    dropped: u64,
}

impl ValueCache {
    /// An empty cache holding at most `budget` bytes, beside the last entry put (0: that one
    /// alone).
    pub fn new(budget: usize) -> ValueCache {
        ValueCache {
            budget,
            slots: Vec::new(),
            clock: 0,
            dropped: 0,
        }
    }

    /// The budget in bytes.
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// Sets the budget, dropping the least recently used entries past it.
    pub fn set_budget(&mut self, budget: usize) {
        self.budget = budget;
        self.trim();
    }

    /// Bytes held by the entries.
    pub fn bytes(&self) -> usize {
        self.slots.iter().map(|s| s.bytes).sum()
    }

    /// Goals cached.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether no goal is cached.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Entries dropped for the budget so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Whether `goal` is cached.
    pub fn contains(&self, goal: Coord) -> bool {
        self.slots.iter().any(|s| s.entry.goal == goal)
    }

    /// Takes `goal`'s entry out to plan with (it is put back with [`ValueCache::put`]); while
    /// out it cannot be dropped.
    pub fn take(&mut self, goal: Coord) -> Option<CachedGoal> {
        let at = self.slots.iter().position(|s| s.entry.goal == goal)?;
        Some(self.slots.swap_remove(at).entry)
    }

    /// Puts an entry in as the most recently used (replacing one for the same goal), then
    /// drops the least recently used entries past the budget. Returns how many were dropped.
    pub fn put(&mut self, entry: CachedGoal) -> usize {
        self.slots.retain(|s| s.entry.goal != entry.goal);
        self.clock += 1;
        let bytes = entry.bytes();
        self.slots.push(Slot {
            entry,
            bytes,
            used: self.clock,
        });
        self.trim()
    }

    /// Completes `goal`'s entry ([`CachedGoal::complete`]), when cached; returns the cells
    /// processed.
    pub fn complete(&mut self, goal: Coord) -> Option<u64> {
        let slot = self.slots.iter_mut().find(|s| s.entry.goal == goal)?;
        let processed = slot.entry.complete();
        slot.bytes = slot.entry.bytes();
        self.trim();
        Some(processed)
    }

    /// Takes the map `grid` into every entry ([`CachedGoal::absorb`]); `change` is the change
    /// from `from` (the map before it), computed once for entries on that map. A map of another
    /// shape empties the cache. Returns the cells changed over all entries.
    pub fn absorb(
        &mut self,
        grid: &Arc<Grid>,
        from: Option<(&Arc<Grid>, &MapChange)>,
        r_b: f64,
    ) -> usize {
        let mut touched = 0;
        let before = self.slots.len();
        self.slots.retain_mut(|s| {
            let absorbed = match from {
                Some((old, change)) if Arc::ptr_eq(&s.entry.grid, old) => {
                    s.entry.absorb_change(grid, change, r_b);
                    Ok(change.len())
                }
                _ => s.entry.absorb(grid, r_b),
            };
            match absorbed {
                Ok(n) => {
                    touched += n;
                    s.bytes = s.entry.bytes();
                    true
                }
                Err(_) => false,
            }
        });
        self.dropped += (before - self.slots.len()) as u64;
        self.trim();
        touched
    }

    /// Empties the cache.
    pub fn clear(&mut self) {
        self.slots.clear();
    }

    /// Drops the least recently used entries until the bytes fit the budget, the most recent
    /// one kept.
    fn trim(&mut self) -> usize {
        let mut dropped = 0;
        while self.slots.len() > 1 && self.bytes() > self.budget {
            let Some(oldest) = (0..self.slots.len()).min_by_key(|&i| self.slots[i].used) else {
                break;
            };
            self.slots.swap_remove(oldest);
            dropped += 1;
        }
        self.dropped += dropped as u64;
        dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;

    fn entry(grid: &Arc<Grid>, goal: Coord) -> CachedGoal {
        CachedGoal {
            grid: Arc::clone(grid),
            goal,
            q_table: QTable::new(grid.len(), 8),
            path: None,
            fresh_work: None,
            goal_values: None,
        }
    }

    #[test]
    fn the_least_recently_used_goal_goes_first_and_a_taken_one_is_never_dropped() {
        let grid =
            Arc::new(Grid::from_blocked(8, 8, vec![false; 64], Connectivity::Eight).unwrap());
        let one = entry(&grid, Coord::new(0, 0)).bytes();
        let mut cache = ValueCache::new(2 * one);
        cache.put(entry(&grid, Coord::new(0, 0)));
        cache.put(entry(&grid, Coord::new(1, 0)));
        let in_use = cache.take(Coord::new(0, 0)).unwrap();
        assert_eq!(cache.put(entry(&grid, Coord::new(2, 0))), 0);
        assert_eq!(cache.put(entry(&grid, Coord::new(3, 0))), 1);
        assert!(!cache.contains(Coord::new(1, 0)));
        // The taken goal comes back as the most recent; the oldest of the others goes.
        assert_eq!(cache.put(in_use), 1);
        assert!(cache.contains(Coord::new(0, 0)) && cache.contains(Coord::new(3, 0)));
        assert!(cache.bytes() <= cache.budget());
        assert_eq!(cache.dropped(), 2);
        // With no budget the last goal alone stays.
        cache.set_budget(0);
        assert_eq!(cache.len(), 1);
        assert!(cache.contains(Coord::new(0, 0)));
    }
}
