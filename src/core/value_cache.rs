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
//! - **And by count** (`value_cache_goals`, [`DEFAULT_GOALS`]): past that many goals the least
//!   recently used goes too. Goals that come back are few; random one-off goals would otherwise
//!   fill the whole budget, and the node's memory would grow for as long as they came.
//! - **Compacted before dropped.** Past the budget, the least recently used entries whose layer
//!   is complete for their own map first keep only its recorded moves, a byte a cell
//!   ([`GoalValues::compact`]; a whole layer is 18): a request from any start on that map still
//!   reads its cheapest path from them, with no search, while nothing is left to repair, so a
//!   changed map builds the layer again. On a 5 cm warehouse (4.5M cells) a whole layer is
//!   84 MB, so 256 MiB held 3 of a day's 20 stations; compacted, it holds all 20.
//! - **Changes kept, not the old maps.** The values are for the map of the entry's last plan.
//!   Every map change since moves the entry to the new map and records, for each cell it
//!   names, the cell's state on that old map ([`ValueCache::absorb`]); the next request takes
//!   the net change from those states ([`MapChange::since`]) and replans as after any map
//!   change (formula 5, the repair, the layer's D* Lite update). So no entry holds a map the
//!   node no longer does (the grid is shared, not counted), and the recorded states (16 bytes a
//!   cell) are counted. A map of another shape empties the cache.
//! - **Or taken in as they come** (`value_cache_take_in`, [`ValueCache::set_take_in`]). With
//!   people walking, the net change since a goal was last asked is about ten people's
//!   inflation rings (7-10 thousand cells on the Nav2 depot's costmap), and taking it in at the
//!   request (recovering it from the recorded states, formula 5, the layer's intake) cost about
//!   what a fresh A* does. An entry up to date with its map and holding a floor layer takes each
//!   change in when it comes instead, as a held goal does: formula 5 on its table's moves into
//!   the new obstacles, the floor layer's intake (one comparison a changed cell), and nothing
//!   recorded. The work moves off the request and grows with the changes (every change into
//!   every such entry, not the net one into the goal asked). Formula 5 then adds `r_b` to the
//!   moves into a cell each time it becomes an obstacle, as a held goal's table does, where the
//!   net change since the request saw it once or not at all. Any other entry records the change
//!   as above until its next request.
//! - **Completed apart.** With `value_cache_complete` the layer is completed for the whole map
//!   between requests on a copy ([`Completion`]) while the entry keeps answering; the completed
//!   layer, exact for its map, replaces the entry's, taking in the maps that came meanwhile.
//!   The layer may then be ahead of the table's map, so the entry records the states on the
//!   layer's own map as well (`layer_before`), and the next request takes those into the layer
//!   before the change since the plan (taking a change in again is idempotent for D* Lite's
//!   lookaheads): a cell that differed at the completion and is back as it was at the plan is in
//!   no change since the plan, and the layer alone answered a detour where the optimum ran
//!   through it (`tests/value_cache.rs`, `a_completion_on_a_passing_map_does_not_outlive_it`).

use crate::core::cell::Coord;
use crate::core::goal_values::GoalValues;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
pub use entry::{CachedGoal, Completion, TakenIn};
pub use floor_map::FloorMap;
use std::sync::Arc;

mod entry;
pub mod floor_map;

/// The default budget: 256 MiB.
pub const DEFAULT_BYTES: usize = 256 << 20;

/// The default number of goals kept: 64. A robot's or a fleet's places are tens (the fleet demo's
/// 6 stations, the day bench's 20); a goal asked once and never again only costs memory, and
/// by bytes alone a small map held hundreds of them (161 of 1.65 MB on the TurtleBot3 world).
pub const DEFAULT_GOALS: usize = 64;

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
    /// At most this many entries (at least 1).
    max_goals: usize,
    /// Completions make floor layers (`replan_floor_values`).
    floor_values: bool,
    /// The lowest state each cell has had, which floor layers are built on
    /// (`value_cache_floor_map`; kept while `floor_values`).
    floor_map: Option<FloorMap>,
    /// Whether floor layers are built on the floor map (else on the map of the moment).
    use_floor_map: bool,
    /// Formula 5's `r_b` when changes are taken into the entries as they come
    /// (`value_cache_take_in`).
    take_in: Option<f64>,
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
            max_goals: DEFAULT_GOALS,
            floor_values: false,
            floor_map: None,
            use_floor_map: true,
            take_in: None,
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

    /// Sets the most goals kept (at least 1), dropping the least recently used past it.
    pub fn set_max_goals(&mut self, goals: usize) {
        self.max_goals = goals.max(1);
        self.trim();
    }

    /// The most goals kept.
    pub fn max_goals(&self) -> usize {
        self.max_goals
    }

    /// Whether its completions make floor layers (`replan_floor_values`; off when new).
    pub fn set_floor_values(&mut self, on: bool) {
        self.floor_values = on;
    }

    /// Whether each change is taken into the entries it can be as it comes
    /// (`value_cache_take_in`; `Some(r_b)`, formula 5's addition) or recorded for the next
    /// request to each goal (`None`, when new).
    pub fn set_take_in(&mut self, r_b: Option<f64>) {
        self.take_in = r_b;
    }

    /// Whether its floor layers are built on the lowest state each cell has had since the map
    /// came (`value_cache_floor_map`, on when new) or on the map of the moment.
    pub fn set_floor_map(&mut self, on: bool) {
        self.use_floor_map = on;
        if !on {
            self.floor_map = None;
        }
    }

    /// The map the next floor layer would be built on, when it is not the map of the moment.
    fn lowest(&self) -> Option<&Arc<Grid>> {
        self.floor_map.as_ref().map(FloorMap::grid)
    }

    /// Takes `grid` into the floor map (`from`: the map before it and the change from it).
    fn see(&mut self, grid: &Arc<Grid>, from: Option<(&Arc<Grid>, &MapChange)>) {
        if !(self.floor_values && self.use_floor_map) {
            return;
        }
        FloorMap::see_into(&mut self.floor_map, grid, from);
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

    /// Whether `goal`'s entry holds a floor layer (`replan_floor_values`, completed).
    pub fn holds_floor_layer(&self, goal: Coord) -> bool {
        self.slots.iter().any(|s| {
            s.entry.goal == goal
                && s.entry
                    .goal_values
                    .as_ref()
                    .is_some_and(GoalValues::is_floor)
        })
    }

    /// Takes `goal`'s entry out to plan with (it is put back with [`ValueCache::put`]); while
    /// out it cannot be dropped.
    pub fn take(&mut self, goal: Coord) -> Option<CachedGoal> {
        let at = self.slots.iter().position(|s| s.entry.goal == goal)?;
        Some(self.slots.swap_remove(at).entry)
    }

    /// Puts an entry in as the most recently used (replacing one for the same goal), then
    /// drops the least recently used entries past the budget. Returns how many were dropped.
    ///
    /// Two requests to one goal at once (two robots of a fleet) find it taken by the first and
    /// plan the second afresh; whichever is put back last replaces the other. A replaced entry's
    /// layer complete for the very map of the new one is kept when the new one has none
    /// complete, so that the goal is not completed again for nothing.
    pub fn put(&mut self, mut entry: CachedGoal) -> usize {
        self.see(&entry.grid, None);
        if let Some(at) = self.slots.iter().position(|s| s.entry.goal == entry.goal) {
            let old = self.slots.swap_remove(at).entry;
            let new_complete = entry
                .goal_values
                .as_ref()
                .is_some_and(GoalValues::is_complete);
            let old_fits = Arc::ptr_eq(&old.grid, &entry.grid)
                && old.before.is_empty()
                && !old.layer_ahead
                && entry.before.is_empty()
                && old
                    .goal_values
                    .as_ref()
                    .is_some_and(GoalValues::is_complete);
            if !new_complete && old_fits {
                entry.goal_values = old.goal_values;
                entry.layer_before.clear();
                entry.layer_ahead = false;
            }
        }
        self.clock += 1;
        let bytes = entry.bytes();
        self.slots.push(Slot {
            entry,
            bytes,
            used: self.clock,
        });
        self.trim()
    }

    /// Completes `goal`'s entry in place ([`CachedGoal::complete`]), when cached; returns the
    /// cells processed.
    pub fn complete(&mut self, goal: Coord) -> Option<u64> {
        let job = self
            .slots
            .iter()
            .find(|s| s.entry.goal == goal)?
            .entry
            .completion_as(Some(self.floor_values), self.lowest());
        let Some(mut job) = job else {
            return Some(0);
        };
        let processed = job.run();
        self.adopt(job);
        Some(processed)
    }

    /// The completion of `goal`'s entry, to run apart ([`Completion::run`]) while the entry
    /// stays in the cache and answers requests; `None` when it is not cached or is complete.
    pub fn completion(&self, goal: Coord) -> Option<Completion> {
        self.slots
            .iter()
            .find(|s| s.entry.goal == goal)?
            .entry
            .completion_as(Some(self.floor_values), self.lowest())
    }

    /// Puts a completed layer into its goal's entry, when still cached: the maps that came
    /// since the completion started are taken into it first. A completed layer holds the exact
    /// values of its map whatever the entry did meanwhile, so it replaces the entry's. Returns
    /// whether it went in.
    pub fn adopt(&mut self, job: Completion) -> bool {
        let Some(slot) = self.slots.iter_mut().find(|s| s.entry.goal == job.goal) else {
            return false;
        };
        let mut layer = job.layer;
        let now = &slot.entry.grid;
        if !Arc::ptr_eq(&job.grid, now) {
            // Built on the floor map: the change from it is over the cells above their floor.
            let change = match &self.floor_map {
                Some(floor) => floor.change_from(&job.grid, now),
                None => MapChange::between(&job.grid, now).ok(),
            };
            let Some(change) = change else {
                return false;
            };
            if !layer.fits(now) {
                return false;
            }
            let at = layer.robot();
            layer.absorb(now, at, &change);
        }
        slot.entry.put_completed_layer(layer);
        slot.bytes = slot.entry.bytes();
        self.trim();
        true
    }

    /// Moves every entry to the map `grid` ([`CachedGoal::absorb`]); `change` is the change
    /// from `from` (the map before it), computed once for the entries on that map, and taken
    /// into those up to date with it when changes are taken in as they come
    /// ([`CachedGoal::take_in_change`]). Entries learned on a map of another shape are dropped.
    pub fn absorb(&mut self, grid: &Arc<Grid>, from: Option<(&Arc<Grid>, &MapChange)>) {
        let before = self.slots.len();
        let take_in = self.take_in;
        self.slots.retain_mut(|s| {
            let absorbed = match from {
                Some((old, change)) if Arc::ptr_eq(&s.entry.grid, old) => {
                    let taken =
                        take_in.is_some_and(|r_b| s.entry.take_in_change(grid, change, r_b));
                    if !taken {
                        s.entry.absorb_change(grid, change);
                    }
                    Ok(())
                }
                _ => s.entry.absorb(grid),
            };
            s.bytes = s.entry.bytes();
            absorbed.is_ok()
        });
        self.dropped += (before - self.slots.len()) as u64;
        self.see(grid, from);
        self.trim();
    }

    /// Empties the cache (and forgets the floor map).
    pub fn clear(&mut self) {
        self.slots.clear();
        self.floor_map = None;
    }

    /// Brings the bytes within the budget and the entries within the most goals, the most recent
    /// entry kept whole: past the budget the least recently used entries' complete layers are
    /// first compacted to their recorded moves (a byte a cell, [`CachedGoal::compact`]), then the
    /// least recently used entries are dropped.
    fn trim(&mut self) -> usize {
        if self.bytes() > self.budget && self.slots.len() > 1 {
            let mut order: Vec<usize> = (0..self.slots.len()).collect();
            order.sort_by_key(|&i| self.slots[i].used);
            order.pop();
            let mut total = self.bytes();
            for i in order {
                if total <= self.budget {
                    break;
                }
                let slot = &mut self.slots[i];
                if slot.entry.compact() {
                    let bytes = slot.entry.bytes();
                    total = total - slot.bytes + bytes;
                    slot.bytes = bytes;
                }
            }
        }
        let mut dropped = 0;
        while self.slots.len() > 1
            && (self.bytes() > self.budget || self.slots.len() > self.max_goals)
        {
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
mod tests;
