//! One cached goal ([`CachedGoal`]): what the last plan to it learned, the map changes since
//! (recorded, or taken in as they came), and the completion of its layer run apart
//! ([`Completion`]).

use crate::core::cell::Coord;
use crate::core::goal_values::GoalValues;
use crate::core::grid::change::{CellBefore, ChangeError, MapChange};
use crate::core::grid::Grid;
use crate::core::path::Path;
use crate::core::planner::{FreshWork, Kept, Plan};
use crate::core::qtable::QTable;
use std::sync::Arc;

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
    /// The state, on the map of the entry's last plan, of every cell changed since (sorted).
    pub(super) before: Vec<CellBefore>,
    /// The same for the map the layer's values are for, when a completion put in a layer of a
    /// later map than the plan's: a cell that differed then and is back by the next request is
    /// in no change since the plan, but the layer must hear of it. Kept only while
    /// `layer_ahead`.
    pub(super) layer_before: Vec<CellBefore>,
    /// The layer is for a later map than the plan's (a completion put it in after a change).
    pub(super) layer_ahead: bool,
    /// The changes taken in since the plan ([`CachedGoal::take_in_change`]).
    pub(super) taken_in: TakenIn,
}

/// What the map changes taken into an entry since its plan held, summed over the changes
/// ([`CachedGoal::take_in_change`]): the request that takes the entry out replans after them,
/// though it finds nothing left to take in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TakenIn {
    /// Changes taken in.
    pub changes: usize,
    /// Cells that became obstacles, over the changes.
    pub new_obstacles: usize,
    /// Cells that became cheaper or free, over the changes.
    pub lowered: usize,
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
            before: Vec::new(),
            layer_before: Vec::new(),
            layer_ahead: false,
            taken_in: TakenIn::default(),
        }
    }

    /// The changes taken in since the plan, as they came.
    pub fn taken_in(&self) -> TakenIn {
        self.taken_in
    }

    /// Puts in `layer`, completed for the entry's map as it is now.
    pub(super) fn put_completed_layer(&mut self, layer: GoalValues) {
        self.goal_values = Some(layer);
        self.layer_before.clear();
        self.layer_ahead = !self.before.is_empty();
    }

    /// Compacts the entry's layer to its recorded moves ([`GoalValues::compact`]) when it is
    /// complete and for the entry's map (nothing changed since the plan); returns whether it
    /// was. A request from any start on this map still reads its cheapest path from it.
    pub fn compact(&mut self) -> bool {
        if !self.before.is_empty() || self.layer_ahead {
            return false;
        }
        self.goal_values.as_mut().is_some_and(GoalValues::compact)
    }

    /// Bytes held: the table, the layer and the path (the grid is shared).
    pub fn bytes(&self) -> usize {
        self.q_table.bytes()
            + self.goal_values.as_ref().map_or(0, GoalValues::bytes)
            + self.path.as_ref().map_or(0, |p| p.cells().len() * 4)
            + (self.before.capacity() + self.layer_before.capacity())
                * std::mem::size_of::<CellBefore>()
            + std::mem::size_of::<CachedGoal>()
    }

    /// What a plan on `grid` keeps of this entry: the net change since its last plan.
    pub fn into_kept(mut self, grid: &Arc<Grid>) -> Result<Kept, ChangeError> {
        self.absorb(grid)?;
        // The layer first takes in what changed since its own map; the change since the plan
        // then finds those cells as the layer assumes them (taking a change in is idempotent).
        let layer_change = if self.layer_ahead && !self.layer_before.is_empty() {
            MapChange::since(grid, &self.layer_before)
        } else {
            MapChange::default()
        };
        Ok(Kept {
            layer_change,
            change: MapChange::since(grid, &self.before),
            q_table: self.q_table,
            previous: self.path,
            fresh_work: self.fresh_work,
            goal_values: self.goal_values,
        })
    }

    /// Moves the entry to the map `grid`, recording the old states of the cells that changed;
    /// `Err` when the map has another shape.
    pub fn absorb(&mut self, grid: &Arc<Grid>) -> Result<(), ChangeError> {
        if Arc::ptr_eq(&self.grid, grid) {
            return Ok(());
        }
        let change = MapChange::between(&self.grid, grid)?;
        self.absorb_change(grid, &change);
        Ok(())
    }

    /// Takes `change` (from the entry's map to `grid`) into the entry's table and layer now, as
    /// the next request would (formula 5 with `r_b` on the moves into its new obstacles, the
    /// layer's intake), instead of recording the old states: when the entry is up to date with
    /// its map (nothing recorded, its layer a floor layer for that map). Returns whether it did;
    /// otherwise nothing changed ([`CachedGoal::absorb_change`] records the change instead).
    pub fn take_in_change(&mut self, grid: &Arc<Grid>, change: &MapChange, r_b: f64) -> bool {
        let up_to_date = self.before.is_empty() && !self.layer_ahead;
        let floor = self
            .goal_values
            .as_ref()
            .is_some_and(|l| l.is_floor() && l.fits(grid));
        if !(up_to_date && floor) {
            return false;
        }
        crate::core::kept::take_in(
            grid,
            &mut self.q_table,
            self.goal_values.as_mut(),
            change,
            r_b,
        );
        self.grid = Arc::clone(grid);
        self.taken_in.changes += 1;
        self.taken_in.new_obstacles += change.new_obstacles().len();
        self.taken_in.lowered += change.lowered().len();
        true
    }

    /// [`CachedGoal::absorb`] with the change from the entry's map to `grid` already known.
    pub fn absorb_change(&mut self, grid: &Arc<Grid>, change: &MapChange) {
        self.before = merged_before(&self.grid, grid, &self.before, change);
        if self.layer_ahead {
            self.layer_before = merged_before(&self.grid, grid, &self.layer_before, change);
        }
        self.grid = Arc::clone(grid);
    }

    /// Completes the entry's value layer in place ([`GoalValues::complete`], a
    /// [`Completion`] run here). Returns the cells processed (0 when there was nothing to do).
    pub fn complete(&mut self) -> u64 {
        let Some(mut job) = self.completion() else {
            return 0;
        };
        let processed = job.run();
        self.put_completed_layer(job.layer);
        processed
    }

    /// The work of completing this entry's value layer, to run apart while the entry stays in
    /// the cache: a copy of the layer (a new one when the entry has none, or none computed for
    /// the whole map yet: its values then come from a search over every cell anyway). `None`
    /// when the layer is complete already or the goal is not on the map.
    pub fn completion(&self) -> Option<Completion> {
        self.completion_as(None, None)
    }

    /// [`CachedGoal::completion`], the layer made a floor layer when completed or not by
    /// `floor` (`replan_floor_values`; `None`: as the layer asks, no floor for a new one), a
    /// floor layer built on `lowest` (the floor map) when given and comparable.
    pub(super) fn completion_as(
        &self,
        floor: Option<bool>,
        lowest: Option<&Arc<Grid>>,
    ) -> Option<Completion> {
        let goal = self.grid.cell(self.goal)?;
        let layer = match &self.goal_values {
            // A compact layer answers on its own map; once the map changed, it starts over.
            Some(l) if l.is_compact() && self.before.is_empty() && !self.layer_ahead => {
                return None
            }
            Some(l) if l.is_compact() => GoalValues::with_ties(&self.grid, goal, goal, l.ties())
                .with_floor(l.floor_requested()),
            Some(l) if l.is_complete() => return None,
            Some(l) if l.was_completed() && l.fits(&self.grid) => l.clone(),
            Some(l) => GoalValues::with_ties(&self.grid, goal, goal, l.ties())
                .with_floor(l.floor_requested()),
            None => GoalValues::new(&self.grid, goal, goal),
        };
        let layer = match floor {
            Some(on) if !layer.is_floor() => layer.with_floor(on),
            _ => layer,
        };
        // A layer to become a floor layer is built from nothing, on the grid it is given.
        let grid = match lowest {
            Some(l) if layer.floor_requested() && l.states_comparable(&self.grid) => l,
            _ => &self.grid,
        };
        Some(Completion {
            grid: Arc::clone(grid),
            goal: self.goal,
            layer,
        })
    }
}

/// `before` with the cells of `change` (from `old` to `now`) that it does not name yet,
/// recorded as they were on `old`: a cell recorded already keeps its earlier state, and is let
/// go once `now` has it back in that state (people walk past and leave: the record stays as
/// small as the net change, not as large as everywhere anyone walked).
fn merged_before(
    old: &Grid,
    now: &Grid,
    before: &[CellBefore],
    change: &MapChange,
) -> Vec<CellBefore> {
    let mut merged = Vec::with_capacity(before.len() + change.len());
    let mut kept = before.iter().peekable();
    for c in change.cells() {
        while let Some(b) = kept.next_if(|b| b.cell < c.0) {
            merged.push(*b);
        }
        if let Some(b) = kept.next_if(|b| b.cell == c.0) {
            if b.blocked != now.is_blocked(c) || b.factor != now.cost_factor(c) {
                merged.push(*b);
            }
            continue;
        }
        merged.push(CellBefore {
            cell: c.0,
            blocked: old.is_blocked(c),
            factor: old.cost_factor(c),
        });
    }
    merged.extend(kept);
    merged
}

/// A cached goal's value layer being completed apart from the cache ([`CachedGoal::completion`],
/// [`super::ValueCache::adopt`]).
#[derive(Clone, Debug)]
pub struct Completion {
    pub(super) grid: Arc<Grid>,
    pub(super) goal: Coord,
    pub(super) layer: GoalValues,
}

impl Completion {
    /// Computes every cell's value; returns the cells processed.
    pub fn run(&mut self) -> u64 {
        self.layer.complete(&self.grid)
    }

    /// The goal.
    pub fn goal(&self) -> Coord {
        self.goal
    }
}
