//! What a replan keeps from the last plan to a goal, and taking a map change into it when the
//! change comes rather than when the next replan is asked for.
//!
//! A live costmap changes up to 5 times a second and the robot asks for a path once a second
//! (Nav2's default behaviour tree). Each change must reach what is kept (formula 5 on the
//! Q-table's moves into new obstacles, the value layer's lookaheads), and that work grows with
//! the cells that changed, most of them far from the robot's way. [`Kept::take_in`] does it
//! when the change arrives, beside the map's own intake, so that the replan asked for next
//! only processes the layer's queue from the robot's cell. The work is the same, done earlier:
//! `bench --replan` reports it beside the replan (`median_take_in_ms`).

use crate::core::goal_values::GoalValues;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::params::LearningParams;
use crate::core::path::Path;
use crate::core::qtable::QTable;
use crate::core::transfer;

/// What a fresh plan to a goal tested, and from how far: a replan's work bound is estimated
/// from it (`replan_work_bound`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreshWork {
    /// Cells its deep tests tested.
    pub tested: u64,
    /// The octile (or Manhattan) distance from its start to the goal, in moves.
    pub distance: f64,
    /// Replans to this goal in a row whose repair fell back after it was tried.
    pub failed_in_a_row: u32,
    /// Replans still to plan afresh without trying the repair (after failures, twice as
    /// many each time: a live costmap goes through spells where the repair never pays).
    pub skips_left: u32,
}

impl FreshWork {
    /// The cells a fresh plan from `distance` moves away is estimated to test: this plan's in
    /// proportion to the distance (a search's frontier grows with it on these maps), and never
    /// fewer than the distance itself.
    pub fn estimate(&self, distance: f64) -> u64 {
        let scaled = self.tested as f64 * distance / self.distance.max(1.0);
        scaled.max(distance).ceil() as u64
    }
}

/// What a replan keeps from the last plan to the same goal on a grid of the same shape.
#[derive(Clone, Debug)]
pub struct Kept {
    /// The Q-table that plan ended with.
    pub q_table: QTable,
    /// The cells that changed since (empty: the same map).
    pub change: MapChange,
    /// That plan's path, when it converged (the scaled learner's values are then exact along it).
    pub previous: Option<Path>,
    /// What the last fresh plan to this goal tested ([`Plan::fresh_work`](crate::core::planner::Plan::fresh_work)), if known; without
    /// it a replan's work is not bounded.
    pub fresh_work: Option<FreshWork>,
    /// The goal-rooted value layer of the last plan to this goal ([`Plan::goal_values`](crate::core::planner::Plan::goal_values));
    /// without it a replan with `replan_goal_values` builds one.
    pub goal_values: Option<GoalValues>,
    /// What changed since the layer's own map, when a completion left the layer on a later map
    /// than the table's ([`crate::core::value_cache`]): taken into the layer before `change`
    /// (taking a change in twice is idempotent), so that its intake is weighed with the rest.
    pub layer_change: MapChange,
}

impl Kept {
    /// Takes `self.change` in now, for a replan with the value layer (`replan_goal_values`):
    /// formula 5 on the kept table (as the replan would apply it), and the layer's intake from
    /// the robot's last cell. The change is then empty, and the replan processes only the
    /// queue. Returns the lookaheads the layer recomputed; without the layer setting nothing is
    /// done (the other replans read the change itself).
    pub fn take_in(&mut self, grid: &Grid, params: &LearningParams) -> u64 {
        if !params.replan_goal_values || (self.change.is_empty() && self.layer_change.is_empty()) {
            return 0;
        }
        let ahead = std::mem::take(&mut self.layer_change);
        let mut touched = 0;
        if let Some(layer) = self.goal_values.as_mut().filter(|l| l.fits(grid)) {
            let robot = layer.robot();
            touched += layer.absorb(grid, robot, &ahead);
        }
        touched += take_in(
            grid,
            &mut self.q_table,
            self.goal_values.as_mut(),
            &self.change,
            params.r_b,
        );
        self.change = MapChange::default();
        touched
    }
}

/// Takes `change` (now `grid`) into a kept table and layer: formula 5 on the table's moves into
/// the new obstacles, and the layer's intake from the robot's cell of its last replan (a layer
/// of another grid's shape is left for the replan to replace). Returns the lookaheads the layer
/// recomputed. [`Kept::take_in`] and the node's intake of a change off the path both use it.
pub fn take_in(
    grid: &Grid,
    q: &mut QTable,
    layer: Option<&mut GoalValues>,
    change: &MapChange,
    r_b: f64,
) -> u64 {
    transfer::penalize_moves_into(grid, q, change.new_obstacles(), r_b);
    match layer {
        Some(layer) if layer.fits(grid) => {
            let robot = layer.robot();
            layer.absorb(grid, robot, change)
        }
        _ => 0,
    }
}
