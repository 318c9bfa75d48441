//! The replan with the goal-rooted value layer (`replan_goal_values`): formula 5 on the kept
//! table, then the layer (D* Lite's exact values, or floor values) answers from the robot's
//! cell; past its bound the replan plans afresh.

use super::{
    finish, fresh, fresh_estimate, resolve_escaping, work_bound, Plan, PlanError, Query,
    KEEP_TOLERANCE,
};
use crate::core::cell::CellId;
use crate::core::episodes::{Learning, Monitor, StopReason};
use crate::core::goal_values::{GoalValues, ValueTies, Work};
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::kept::{FreshWork, Kept};
use crate::core::params::LearningParams;
use crate::core::path::Path;
use crate::core::qtable::QTable;
use crate::core::repair::Repair;
use rand::Rng;

/// What a cell the value layer processes costs in cells a fresh plan tests: a processed cell
/// visits its predecessors and recomputes lookaheads, about four times an A* expansion
/// (measured: 1.15 us against 0.3 us on the Nav2 depot costmap), so a layer replan's bound is
/// a quarter of the cells in the fresh estimate.
const PROCESSED_PER_TESTED: f64 = 0.25;

/// What taking in one changed cell that holds a value costs the layer, in processed cells:
/// 0.14 us (median; 0.12-0.21 us, 10th to 90th percentile, over 67 people-day requests on the
/// Nav2 depot costmap with 11,308 such cells at the median) against a processed cell's 1.15 us.
const INTAKE_PER_PROCESSED: f64 = 0.125;

/// What a new layer's arrays cost a cell of the map, in processed cells: `GoalValues::new`
/// took 1.9 ns a cell on a 2000x2000 grid and 15 ns on a 600x600 one (best of 5 each), against a
/// processed cell's 1.15 us; the lower figure, so that a large map's layer is not kept for less.
const NEW_LAYER_PER_CELL: f64 = 0.0017;

/// Builds the goal-rooted value layer of `plan` (`replan_goal_values`) on the map it was
/// planned on, so that the first replan to its goal repairs it instead of building it: a
/// backward search from the goal to the start, about a fresh plan's cost. Returns the cells it
/// processed, `None` when it built nothing (the setting is off, or no path).
pub fn prepare_replans(
    grid: &Grid,
    query: Query,
    params: &LearningParams,
    plan: &mut Plan,
) -> Option<u64> {
    if !params.replan_goal_values || plan.learning.path.is_none() {
        return None;
    }
    let (start, goal, _) = resolve_escaping(grid, query, params).ok()?;
    let (layer, work) = GoalValues::build_with_ties(grid, goal, start, ties_of(params))?;
    plan.goal_values = Some(layer.with_floor(params.replan_floor_values));
    Some(work.processed)
}

/// The value layer's tie-break `params` ask for (`replan_deepest_ties`).
fn ties_of(params: &LearningParams) -> ValueTies {
    if params.replan_deepest_ties {
        ValueTies::Deepest
    } else {
        ValueTies::Smallest
    }
}

/// [`replan`] with `replan_goal_values`: formula 5 on the kept table (the paper's transfer,
/// which the table keeps for its markers and later learning), then the goal-rooted layer
/// repaired for the change ([`crate::core::goal_values`]) answers from the robot's cell. The
/// layer is built when none was kept. Work past `replan_work_bound` times a fresh plan's
/// estimate plans afresh (`repair.fell_back`), keeping the layer for the next replan.
pub(super) fn replan_by_values(
    grid: &Grid,
    start: CellId,
    goal: CellId,
    params: &LearningParams,
    kept: Kept,
    rng: &mut impl Rng,
    monitor: &mut dyn Monitor,
) -> Result<Plan, PlanError> {
    let estimate = fresh_estimate(grid, &kept, start, goal);
    let bound = work_bound(params, estimate, PROCESSED_PER_TESTED);
    let mut q = kept.q_table;
    crate::core::transfer::penalize_moves_into(
        grid,
        &mut q,
        kept.change.new_obstacles(),
        params.r_b,
    );
    let suffix = kept.previous.and_then(|p| p.into_suffix(start, goal));
    let fresh_layer = MapChange::default();
    let mut repair = Repair {
        bound,
        fresh_estimate: estimate.unwrap_or(0),
        ..Repair::default()
    };
    let fresh_work = kept.fresh_work.map(|f| FreshWork {
        failed_in_a_row: 0,
        skips_left: 0,
        ..f
    });
    // A compact layer (one of the cache's least used goals) on the very map it was completed
    // on: its recorded moves are the cheapest, read a byte a cell.
    if kept.change.is_empty() {
        let compact = kept.goal_values.as_ref().filter(|l| l.goal() == goal);
        if let Some(found) = compact.and_then(|l| l.compact_path(grid, start)) {
            let found = prefer_kept(grid, params, found, suffix);
            let plan = answered(found, q, repair, fresh_work);
            return plan.map(|p| Plan {
                goal_values: kept.goal_values,
                ..p
            });
        }
    }
    // A layer built here is a backward search, about a fresh plan: unbounded, as the fresh
    // plan a fallback would run.
    let (mut layer, ahead, change, bound) = match kept.goal_values {
        Some(layer) if layer.fits(grid) && layer.goal() == goal => {
            (layer, &kept.layer_change, &kept.change, bound)
        }
        _ => (
            GoalValues::with_ties(grid, goal, start, ties_of(params))
                .with_floor(params.replan_floor_values),
            &fresh_layer,
            &fresh_layer,
            u64::MAX,
        ),
    };
    let prefer = params
        .replan_keep_path
        .then(|| suffix.as_ref().map(Path::cells))
        .flatten();
    repair.bound = bound;
    // Taking a change in is work too, about INTAKE_PER_PROCESSED of a processed cell for each
    // changed cell that holds a value: a layer that learned of many changes since it last
    // answered (people across the map, a goal not asked for a while) would cost more to
    // bring up to date than a fresh plan. Past the bound it is dropped, unread.
    // (A floor layer is always kept: its changes are not counted.)
    let changed = if layer.is_floor() {
        0
    } else {
        layer.changed_with_values(ahead) + layer.changed_with_values(change)
    };
    let intake = changed as f64 * INTAKE_PER_PROCESSED;
    // A dropped layer is built again later (a new one's arrays are the whole map's), so the
    // intake is weighed against the bound plus that.
    // A floor layer's intake is a comparison a changed cell (rises) or a decrease-only pass
    // over the values a lowered floor reaches (bounded by the map): always kept.
    let keep_layer =
        layer.is_floor() || intake <= bound as f64 + grid.len() as f64 * NEW_LAYER_PER_CELL;
    let answer = if !keep_layer {
        Err(Work::default())
    } else {
        if !ahead.is_empty() {
            let robot = layer.robot();
            layer.absorb(grid, robot, ahead);
        }
        layer.replan(grid, start, change, bound, prefer)
    };
    match answer {
        Ok((Some(found), work)) => {
            repair.work = work.processed;
            repair.floor_values = layer.is_floor();
            let found = if layer.is_floor() {
                // A floor layer answers with the kept path wherever that costs as little (both
                // costs read in fixed point): neither is read again.
                let keep = prefer.is_some_and(|k| k == found.cells());
                (found, keep)
            } else {
                prefer_kept(grid, params, found, suffix)
            };
            let mut plan = answered(found, q, repair, fresh_work)?;
            plan.goal_values = Some(layer);
            Ok(plan)
        }
        Ok((None, work)) | Err(work) => {
            repair.work = work.processed;
            repair.fell_back = true;
            let mut plan = fresh(grid, start, goal, params, rng, monitor)?;
            if let Some(found) = plan.learning.path.take() {
                let (path, keep) = prefer_kept(grid, params, found, suffix);
                repair.kept_path = keep;
                plan.learning.path = Some(path);
            }
            plan.repair = Some(repair);
            plan.goal_values = keep_layer.then_some(layer);
            Ok(plan)
        }
    }
}

/// The plan of a replan the value layer answered with `path` (no episode run), `keep` when it
/// is the kept one ([`prefer_kept`]: among equally cheap paths the robot keeps the one it
/// drives; the values' ties prefer it already, and this catches ties the values' rounding split).
fn answered(
    (path, keep): (Path, bool),
    q: QTable,
    mut repair: Repair,
    fresh_work: Option<FreshWork>,
) -> Result<Plan, PlanError> {
    repair.kept_path = keep;
    let learning = Learning {
        episodes: 0,
        episode_lengths: Vec::new(),
        converged_at_episode: Some(0),
        stop: StopReason::Converged,
        path: Some(path.clone()),
        best_path: Some(path),
        windows_set: 0,
        lookahead_windows: 0,
        lookahead_tested: 0,
    };
    let mut plan = finish(learning, q)?;
    plan.repair = Some(repair);
    plan.fresh_work = fresh_work;
    Ok(plan)
}

/// `found`, or with `replan_keep_path` the kept `suffix` when it costs as little on `grid` (to
/// [`KEEP_TOLERANCE`] relative): among equally cheap paths the robot keeps the one it drives.
/// The flag says the kept one came back.
fn prefer_kept(
    grid: &Grid,
    params: &LearningParams,
    found: Path,
    suffix: Option<Path>,
) -> (Path, bool) {
    match suffix {
        Some(kept) if params.replan_keep_path => {
            if kept.cells() == found.cells() {
                return (kept, true);
            }
            let (k, f) = (kept.cost(grid), found.cost(grid));
            if k.is_finite() && k <= f + KEEP_TOLERANCE * f.max(1.0) {
                (kept, true)
            } else {
                (found, false)
            }
        }
        _ => (found, false),
    }
}
