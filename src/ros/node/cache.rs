//! The node's goal-value cache ([`crate::core::value_cache`]): what every action goal and
//! through-poses leg learned, kept by goal cell up to `value_cache_bytes` and
//! `value_cache_goals`, for the next request to the same goal from any start (a navigator's 1 Hz
//! replans, a robot coming back to a dock).
//!
//! - An entry is taken out while a job plans with it, and put back when the job ends, taken to
//!   the map held then; every map change is taken into every entry as it arrives.
//! - With `value_cache_complete`, an entry put back has its layer completed off the executor
//!   (its values for the whole map, [`crate::core::value_cache::Completion`]) while it stays in
//!   the cache and answers requests; the completed layer replaces its layer when done.

use super::state::{Event, NodeState};
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::planner::Kept;
use crate::core::value_cache::{CachedGoal, Completion};
use crate::ros::jobs::JobInput;
use std::sync::Arc;

/// What a job takes from the cache: the kept values, a word for the log, whether the map
/// changed since they were learned (a replan).
pub(super) struct Warm {
    pub(super) kept: Kept,
    pub(super) why: String,
    pub(super) changed: bool,
}

impl NodeState {
    /// Takes `input`'s goal out of the cache for its job; `None` when it is not cached (or was
    /// learned on a map of another shape).
    pub(super) fn warm_from_cache(&mut self, input: &JobInput) -> Option<Warm> {
        let entry = self.value_cache.take(input.query.goal)?;
        // Changes taken in as they came (`value_cache_take_in`) count as the net change does.
        let taken = entry.taken_in();
        let kept = entry.into_kept(&input.grid).ok()?;
        let change = &kept.change;
        let new_obstacles = change.new_obstacles().len() + taken.new_obstacles;
        let lowered = change.lowered().len() + taken.lowered;
        let changed = !change.is_empty() || taken.changes > 0;
        let why = if !changed {
            "same goal and map".to_string()
        } else if lowered == 0 {
            format!("{new_obstacles} new obstacle cells, formula 5 applied")
        } else {
            format!(
                "{new_obstacles} new obstacle cells, formula 5 applied, {lowered} cells cheaper"
            )
        };
        Some(Warm { kept, why, changed })
    }

    /// The goal's kept values from the cache when its entry holds a floor layer (completed
    /// there off the executor, after the plan): a held goal's replan on a changed map then
    /// answers from it, as a request to a cached goal does. `None` otherwise: the held plan's
    /// own table and layer serve.
    pub(super) fn floor_kept(
        &mut self,
        goal: crate::core::cell::Coord,
        grid: &Arc<Grid>,
    ) -> Option<Kept> {
        if !self.value_cache.holds_floor_layer(goal) {
            return None;
        }
        self.value_cache.take(goal)?.into_kept(grid).ok()
    }

    /// Puts what a job learned back in the cache, taken to the map held now; with
    /// `value_cache_complete` each entry's layer is then completed off the executor, the entry
    /// answering requests from the cache meanwhile.
    pub(super) fn keep_learned(&mut self, entries: Vec<CachedGoal>) {
        let params = self.params();
        let settings = &params.settings;
        self.value_cache
            .set_budget(usize::try_from(settings.value_cache_bytes).unwrap_or(usize::MAX));
        self.value_cache
            .set_max_goals(usize::try_from(settings.value_cache_goals).unwrap_or(usize::MAX));
        self.value_cache
            .set_floor_values(settings.learning.replan_floor_values);
        self.value_cache
            .set_floor_map(settings.value_cache_floor_map);
        self.value_cache.set_take_in(
            settings
                .value_cache_take_in
                .then_some(settings.learning.r_b),
        );
        let current = self.map.as_ref().map(|m| Arc::clone(&m.grid));
        for mut entry in entries {
            if let Some(grid) = &current {
                if entry.absorb(grid).is_err() {
                    continue; // learned on a map of another shape
                }
            }
            let goal = entry.goal;
            let dropped = self.value_cache.put(entry);
            if dropped > 0 {
                self.log.info(&format!(
                    "value cache: {dropped} goals dropped; {}",
                    self.held()
                ));
                // The dropped goals' memory back to the system (`crate::process`), off the
                // executor: the allocator walks every thread's heap.
                tokio::task::spawn_blocking(crate::process::release_free_memory);
            }
            if !settings.value_cache_complete {
                continue;
            }
            let Some(mut job) = self.value_cache.completion(goal) else {
                continue;
            };
            let events = self.events.clone();
            self.pending_completions += 1;
            tokio::task::spawn_blocking(move || {
                let t0 = std::time::Instant::now();
                let processed = job.run();
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                let _ = events.send(Event::Completed(Box::new(job), processed, ms));
            });
        }
    }

    /// A layer back from completion (`processed` cells in `ms`): into its goal's entry, when
    /// still cached.
    pub(super) fn on_completed(&mut self, job: Completion, processed: u64, ms: f64) {
        self.pending_completions = self.pending_completions.saturating_sub(1);
        let goal = job.goal();
        if self.value_cache.adopt(job) && processed > 0 {
            self.log.info(&format!(
                "value cache: goal ({}, {}) completed for the whole map ({processed} cells, {ms:.1} ms); {}",
                goal.x,
                goal.y,
                self.held()
            ));
        }
    }

    /// The cache's size for the log.
    fn held(&self) -> String {
        format!(
            "{} goals cached of value_cache_goals {} ({} bytes of value_cache_bytes {})",
            self.value_cache.len(),
            self.value_cache.max_goals(),
            self.value_cache.bytes(),
            self.value_cache.budget()
        )
    }

    /// A new map of the same shape: every cached goal takes the change in (`from` is the map
    /// before it); a map of another shape empties the cache.
    pub(super) fn cache_take_map(
        &mut self,
        grid: &Arc<Grid>,
        from: Option<(&Arc<Grid>, &MapChange)>,
    ) {
        self.value_cache.absorb(grid, from);
    }
}
