//! The planner's front door: checks a query against the grid, then learns it.

use crate::core::cell::{CellId, Coord};
use crate::core::change::MapChange;
use crate::core::episodes::{Learner, Learning, Monitor};
use crate::core::grid::Grid;
use crate::core::params::{LearningParams, ParamError};
use crate::core::path::Path;
use crate::core::qtable::QTable;
use crate::core::reference;
use crate::core::repair::{self, Repair};
use rand::Rng;

/// A start and a goal cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Query {
    /// Where the robot is.
    pub start: Coord,
    /// Where it should go.
    pub goal: Coord,
}

/// Why no plan was made (after Nav2's planner exceptions).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The start is not on the map.
    #[error("start {0} is outside the map")]
    StartOutsideMap(Coord),
    /// The goal is not on the map.
    #[error("goal {0} is outside the map")]
    GoalOutsideMap(Coord),
    /// The start cell is an obstacle.
    #[error("start {0} is in an obstacle")]
    StartOccupied(Coord),
    /// The goal cell is an obstacle.
    #[error("goal {0} is in an obstacle")]
    GoalOccupied(Coord),
    /// No sequence of legal moves joins start and goal (found before learning).
    #[error("goal {goal} cannot be reached from start {start}")]
    GoalUnreachable {
        /// The start.
        start: Coord,
        /// The goal.
        goal: Coord,
    },
    /// Learning stopped (episodes, time budget or cancellation) before any episode reached the goal.
    #[error("no path found within the budget ({episodes} episodes run)")]
    NoPathWithinBudget {
        /// Episodes run.
        episodes: u32,
    },
    /// The parameters are invalid.
    #[error("invalid parameters: {0}")]
    InvalidParameters(#[from] ParamError),
}

impl PlanError {
    /// A stable machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::StartOutsideMap(_) => "start_outside_map",
            PlanError::GoalOutsideMap(_) => "goal_outside_map",
            PlanError::StartOccupied(_) => "start_occupied",
            PlanError::GoalOccupied(_) => "goal_occupied",
            PlanError::GoalUnreachable { .. } => "goal_unreachable",
            PlanError::NoPathWithinBudget { .. } => "no_path_within_budget",
            PlanError::InvalidParameters(_) => "invalid_parameters",
        }
    }
}

/// The cells of a query, checked: on the map, free, and joined by legal moves.
pub fn resolve(grid: &Grid, query: Query) -> Result<(CellId, CellId), PlanError> {
    let start = grid
        .cell(query.start)
        .ok_or(PlanError::StartOutsideMap(query.start))?;
    let goal = grid
        .cell(query.goal)
        .ok_or(PlanError::GoalOutsideMap(query.goal))?;
    if grid.is_blocked(start) {
        return Err(PlanError::StartOccupied(query.start));
    }
    if grid.is_blocked(goal) {
        return Err(PlanError::GoalOccupied(query.goal));
    }
    if !reference::reachable(grid, start, goal) {
        return Err(PlanError::GoalUnreachable {
            start: query.start,
            goal: query.goal,
        });
    }
    Ok((start, goal))
}

/// A learned plan and the Q-table behind it.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The learning run; its `path` is always `Some` here.
    pub learning: Learning,
    /// The Q-table it ended with.
    pub q_table: QTable,
    /// For a replan: how the kept table was repaired, or that it fell back to a fresh plan.
    pub repair: Option<Repair>,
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
}

/// Checks `params` and `query`, then learns a path.
pub fn plan(
    grid: &Grid,
    query: Query,
    params: &LearningParams,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    params.validate()?;
    let (start, goal) = resolve(grid, query)?;
    let mut learner = Learner::new(grid, start, goal, params.clone());
    finish(learner.run(rng, monitor), learner.into_q_table())
}

/// Re-learns `query` from what was kept of the last plan to its goal: formula 5 on the moves
/// into new obstacles, the repair of [`crate::core::repair`] (lifted values where costs fell, the
/// unchanged tail of the previous path reused), then learning from the robot's cell. A change
/// past `replan_fallback_share` of the map, or a table that does not fit the grid, plans afresh
/// (`repair.fell_back`).
pub fn replan(
    grid: &Grid,
    query: Query,
    params: &LearningParams,
    kept: Kept,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    params.validate()?;
    let (start, goal) = resolve(grid, query)?;
    let warm = (!repair::falls_back(grid, &kept.change, params))
        .then(|| {
            Learner::repaired(
                grid,
                start,
                goal,
                params.clone(),
                kept.q_table,
                &kept.change,
                kept.previous.as_ref(),
            )
        })
        .flatten();
    let (mut learner, repair) = match warm {
        Some(w) => w,
        None => (
            Learner::new(grid, start, goal, params.clone()),
            Repair {
                fell_back: true,
                ..Repair::default()
            },
        ),
    };
    let mut plan = finish(learner.run(rng, monitor), learner.into_q_table())?;
    plan.repair = Some(repair);
    Ok(plan)
}

fn finish(learning: Learning, q_table: QTable) -> Result<Plan, PlanError> {
    if learning.path.is_none() {
        return Err(PlanError::NoPathWithinBudget {
            episodes: learning.episodes,
        });
    }
    Ok(Plan {
        learning,
        q_table,
        repair: None,
    })
}
