//! The planner's front door: checks a query against the grid, then learns it.

use crate::core::cell::{CellId, Coord};
use crate::core::episodes::{Learner, Learning, Monitor, StopReason};
use crate::core::escape::{self, Escapes};
use crate::core::goal_values::GoalValues;
use crate::core::grid::Grid;
pub use crate::core::kept::{FreshWork, Kept};
use crate::core::params::{LearningParams, ParamError};
use crate::core::path::Path;
pub use crate::core::path::KEEP_TOLERANCE;
use crate::core::qtable::QTable;
use crate::core::reference;
use crate::core::relax;
use crate::core::repair::{self, Repair};
use rand::Rng;

mod by_values;
pub use by_values::prepare_replans;
use by_values::replan_by_values;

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

/// The cells of a query's start and goal, or which one is off the map.
fn cells_of(grid: &Grid, query: Query) -> Result<(CellId, CellId), PlanError> {
    let start = grid
        .cell(query.start)
        .ok_or(PlanError::StartOutsideMap(query.start))?;
    let goal = grid
        .cell(query.goal)
        .ok_or(PlanError::GoalOutsideMap(query.goal))?;
    Ok((start, goal))
}

/// The cells of a query, checked: on the map, free, and joined by legal moves.
pub fn resolve(grid: &Grid, query: Query) -> Result<(CellId, CellId), PlanError> {
    let (start, goal) = cells_of(grid, query)?;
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

/// [`resolve`], but with `escape_inscribed` a start or goal in the inscribed band escapes it
/// ([`crate::core::escape`]): the cells returned are then the escapes' free ends, learning
/// plans between them, and the escapes come back to be driven around the learned path.
pub fn resolve_escaping(
    grid: &Grid,
    query: Query,
    params: &LearningParams,
) -> Result<(CellId, CellId, Escapes), PlanError> {
    if !params.escape_inscribed {
        return resolve(grid, query).map(|(s, g)| (s, g, Escapes::default()));
    }
    let (start, goal) = cells_of(grid, query)?;
    let mut escapes = Escapes::default();
    let mut ends = (start, goal);
    let unreachable = PlanError::GoalUnreachable {
        start: query.start,
        goal: query.goal,
    };
    // The goal's way in first (to any free cell), then the start's way out to a free cell
    // joined to it: of a band between two rooms, the side the goal is on.
    if grid.is_blocked(goal) {
        if !escape::may_escape(grid, goal) {
            return Err(PlanError::GoalOccupied(query.goal));
        }
        let e = escape::into_goal(grid, goal, |_| true).ok_or(unreachable.clone())?;
        ends.1 = *e.cells.first().unwrap_or(&goal);
        escapes.goal = Some(e);
    }
    if grid.is_blocked(start) {
        if !escape::may_escape(grid, start) {
            return Err(PlanError::StartOccupied(query.start));
        }
        let e = escape::from_start(grid, start, |c| grid.connected(c, ends.1))
            .ok_or(unreachable.clone())?;
        ends.0 = *e.cells.last().unwrap_or(&start);
        escapes.start = Some(e);
    }
    if !reference::reachable(grid, ends.0, ends.1) {
        return Err(unreachable);
    }
    Ok((ends.0, ends.1, escapes))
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
    /// What the last fresh plan to this goal tested (this one's, when it was fresh): keep it
    /// with the table ([`Kept::fresh_work`]) to bound the next replan's work.
    pub fresh_work: Option<FreshWork>,
    /// The escapes of a start or goal in the inscribed band (`escape_inscribed`): the robot
    /// drives `escapes.around(path)`; the learned path runs between their free ends.
    pub escapes: Escapes,
    /// The goal-rooted value layer (`replan_goal_values`), when built: keep it with the table
    /// ([`Kept::goal_values`]) for the next replan.
    pub goal_values: Option<GoalValues>,
}

impl Plan {
    /// Puts the escapes ([`Plan::escapes`]) into the learned path, so that it runs from the
    /// query's own start to its own goal as the robot drives it, and returns its cost: the
    /// learned path's plus the escapes' (taken before, as [`Path::cost`] refuses moves into
    /// the inscribed band). `None` when there is no path.
    pub fn drive_escapes(&mut self, grid: &Grid) -> Option<f64> {
        let path = self.learning.path.as_mut()?;
        let cost = path.cost(grid) + self.escapes.cost();
        if self.escapes.any() {
            *path = self.escapes.around(path);
        }
        Some(cost)
    }
}

/// Most replans planned afresh in a row after repairs that fell back.
const MAX_SKIPS: u32 = 15;

/// Fewest cells a replan's work bound allows: below it a fresh plan costs little more than the
/// bookkeeping of deciding, and falling back would only add its cost.
const MIN_WORK_BOUND: u64 = 64;

/// A replan's work bound: `replan_work_bound` times the fresh `estimate`, counted in units a
/// fresh plan's tested cell is `per_tested` of, at least [`MIN_WORK_BOUND`]; unbounded without
/// an estimate or with the setting at 0.
fn work_bound(params: &LearningParams, estimate: Option<u64>, per_tested: f64) -> u64 {
    match estimate {
        Some(e) if params.replan_work_bound > 0.0 => {
            let cells = params.replan_work_bound * e as f64 * per_tested;
            (cells.ceil() as u64).max(MIN_WORK_BOUND)
        }
        _ => u64::MAX,
    }
}

/// What a fresh plan from `start` to `goal` is estimated to test, from the last fresh plan
/// to the goal that `kept` carries (`None`: none known).
fn fresh_estimate(grid: &Grid, kept: &Kept, start: CellId, goal: CellId) -> Option<u64> {
    kept.fresh_work
        .map(|f| f.estimate(free_distance(grid, start, goal)))
}

/// The distance in moves from `a` to `b` ignoring obstacles: octile on 8-connected grids,
/// Manhattan on 4-connected ones.
fn free_distance(grid: &Grid, a: CellId, b: CellId) -> f64 {
    let (p, q) = (grid.coord(a), grid.coord(b));
    let (dx, dy) = ((p.x - q.x).abs() as f64, (p.y - q.y).abs() as f64);
    if grid.connectivity().action_count() == 8 {
        dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
    } else {
        dx + dy
    }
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
    let (start, goal, escapes) = resolve_escaping(grid, query, params)?;
    let mut plan = fresh(grid, start, goal, params, rng, monitor)?;
    plan.escapes = escapes;
    Ok(plan)
}

/// A fresh learner's plan, with what it tested.
fn fresh(
    grid: &Grid,
    start: CellId,
    goal: CellId,
    params: &LearningParams,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    let mut learner = Learner::new(grid, start, goal, params.clone());
    let mut plan = finish(learner.run(rng, monitor), learner.into_q_table())?;
    plan.fresh_work = Some(FreshWork {
        tested: plan.learning.lookahead_tested,
        distance: free_distance(grid, start, goal),
        failed_in_a_row: 0,
        skips_left: 0,
    });
    Ok(plan)
}

/// Re-learns `query` from what was kept of the last plan to its goal: formula 5 on the moves
/// into new obstacles, the repair of [`crate::core::repair`] (values raised where costs fell,
/// the unchanged tail of the previous path reused), then learning from the robot's cell. A
/// change past `replan_fallback_share` of the map, a table that does not fit the grid, or work
/// past `replan_work_bound` times a fresh plan's estimate plans afresh (`repair.fell_back`).
/// With `replan_keep_path`, a kept path from the robot's cell that costs what the replan found
/// comes back unchanged.
pub fn replan(
    grid: &Grid,
    query: Query,
    params: &LearningParams,
    kept: Kept,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    params.validate()?;
    let (start, goal, escapes) = resolve_escaping(grid, query, params)?;
    let mut plan = if params.replan_goal_values {
        replan_by_values(grid, start, goal, params, kept, rng, monitor)?
    } else {
        replan_between(grid, start, goal, params, kept, rng, monitor)?
    };
    plan.escapes = escapes;
    Ok(plan)
}

/// [`replan`] between the cells `start` and `goal` (resolved, escapes taken).
fn replan_between(
    grid: &Grid,
    start: CellId,
    goal: CellId,
    params: &LearningParams,
    kept: Kept,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    let estimate = fresh_estimate(grid, &kept, start, goal);
    let bound = work_bound(params, estimate.filter(|_| params.replan_repair), 1.0);
    let kept_suffix = params
        .replan_keep_path
        .then(|| suffix_from(kept.previous.as_ref(), start, goal))
        .flatten();
    let fresh_work = kept.fresh_work;
    let skipping =
        params.replan_backoff && bound != u64::MAX && fresh_work.is_some_and(|f| f.skips_left > 0);
    let hopeless = params.replan_repair
        && (skipping
            || bound >= repair::PREDICT_MIN_BOUND
                && repair::predicts_long_search(
                    grid,
                    params,
                    &kept.change,
                    kept.previous.as_ref(),
                    start,
                ));
    let warm = (!hopeless && !repair::falls_back(grid, &kept.change, params))
        .then(|| {
            Learner::repaired(
                grid,
                start,
                goal,
                params.clone(),
                kept.q_table,
                &kept.change,
                kept.previous.as_ref(),
                bound,
            )
        })
        .flatten();
    let mut repair = match warm {
        Some((mut learner, mut repair)) if !repair.fell_back => {
            learner.limit_work(bound.saturating_sub(repair.work));
            let learning = learner.run(rng, monitor);
            repair.work = repair.work.saturating_add(learning.lookahead_tested);
            if learning.stop != StopReason::WorkBound {
                let mut plan = finish(learning, learner.into_q_table())?;
                repair.fresh_estimate = estimate.unwrap_or(0);
                keep_unchanged(grid, params, &mut plan, kept_suffix, &mut repair);
                plan.repair = Some(repair);
                plan.fresh_work = fresh_work.map(|f| FreshWork {
                    failed_in_a_row: 0,
                    skips_left: 0,
                    ..f
                });
                return Ok(plan);
            }
            repair.fell_back = true;
            repair
        }
        Some((_, repair)) => repair,
        None => Repair {
            fell_back: true,
            bound,
            ..Repair::default()
        },
    };
    repair.fresh_estimate = estimate.unwrap_or(0);
    let mut plan = fresh(grid, start, goal, params, rng, monitor)?;
    keep_unchanged(grid, params, &mut plan, kept_suffix, &mut repair);
    // A repair tried and given up doubles the spell of fresh plans that follows.
    let tried = repair.work > 0 || repair.values_raised > 0;
    if let (Some(new), Some(old)) = (plan.fresh_work.as_mut(), fresh_work) {
        if skipping {
            new.failed_in_a_row = old.failed_in_a_row;
            new.skips_left = old.skips_left - 1;
        } else if tried && params.replan_backoff {
            new.failed_in_a_row = old.failed_in_a_row + 1;
            new.skips_left = (1u32 << new.failed_in_a_row.min(4))
                .saturating_sub(1)
                .min(MAX_SKIPS);
        }
    }
    plan.repair = Some(repair);
    Ok(plan)
}

/// The part of `previous` from `start` on, when it passes `start` and ends at `goal`.
fn suffix_from(previous: Option<&Path>, start: CellId, goal: CellId) -> Option<Path> {
    previous?.clone().into_suffix(start, goal)
}

/// Puts the kept path in place of the plan's when it is as cheap on `grid` (to
/// [`KEEP_TOLERANCE`] relative): among equally cheap paths the robot keeps the one it drives.
///
/// The next replan reuses the returned path's tail as exact, so its cells must carry their
/// exact returns: a suffix of an optimal path is optimal, so each cell's return along it is
/// its value, and cells whose kept value differs (optimistic cells the search did not expand)
/// are set to it. That keeps the table consistent only where no move out of the cell promises
/// more; where one does, the found path is returned instead.
fn keep_unchanged(
    grid: &Grid,
    params: &LearningParams,
    plan: &mut Plan,
    suffix: Option<Path>,
    repair: &mut Repair,
) {
    let (Some(suffix), Some(path)) = (suffix, plan.learning.path.as_ref()) else {
        return;
    };
    if path.cells() == suffix.cells() {
        repair.kept_path = true;
        return;
    }
    let (kept, found) = (suffix.cost(grid), path.cost(grid));
    if !(kept.is_finite() && kept <= found + KEEP_TOLERANCE * found.max(1.0)) {
        return;
    }
    let cells = suffix.cells();
    let Some(&goal) = cells.last() else {
        return;
    };
    let env = crate::core::env::Env::new(grid, goal, params);
    let q = &mut plan.q_table;
    // Returns along the suffix, from the goal back.
    let mut returns = vec![0.0; cells.len()];
    for i in (0..cells.len() - 1).rev() {
        let Some(t) = (0..env.actions())
            .map(|a| env.step(cells[i], a))
            .find(|t| !t.bumped && t.next == cells[i + 1])
        else {
            return;
        };
        returns[i] = if t.terminal {
            t.reward
        } else {
            t.reward + returns[i + 1]
        };
    }
    let close = |a: f64, b: f64| (a - b).abs() <= KEEP_TOLERANCE * a.abs().max(1.0);
    let mut set = Vec::new();
    for (i, &c) in cells[..cells.len() - 1].iter().enumerate() {
        if close(q.state_value(c), returns[i]) {
            continue;
        }
        if relax::backup(&env, q, c) > returns[i] + KEEP_TOLERANCE * returns[i].abs().max(1.0) {
            return;
        }
        set.push((c, returns[i]));
    }
    for (c, v) in set {
        q.set_state_value(c, v);
        q.forget_row(c);
    }
    plan.learning.path = Some(suffix);
    repair.kept_path = true;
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
        fresh_work: None,
        escapes: Escapes::default(),
        goal_values: None,
    })
}
