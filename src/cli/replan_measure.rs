//! One replan measured three ways, the same for `bench --replan`'s single changes and its people:
//! with the kept Q-table (the transfer), with a fresh learner, and with the tuned A* from scratch,
//! one after the other on this thread, for the same query on the same changed map.

use super::error::CliError;
use super::setup::Deadline;
use crate::core::astar;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::planner::{self, Kept, Plan, Query};
use crate::core::value_cache::FloorMap;
use crate::settings::Settings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// One replan, measured three ways.
#[derive(Clone, Debug, Default)]
pub(super) struct Replan {
    pub(super) transfer_ms: f64,
    pub(super) fresh_learner_ms: f64,
    /// The tuned A* repeated to a millisecond (warm caches), as the plain bench times it.
    pub(super) astar_ms: f64,
    /// The tuned A* once, right after the map intake as the transfer runs.
    pub(super) astar_once_ms: f64,
    /// The tuned A* once more, after the caches were flushed ([`super::measure::flush`]).
    pub(super) astar_cold_ms: f64,
    /// Comparing the grids and preparing the new one (the map intake, the same for all three).
    pub(super) intake_ms: f64,
    /// Taking the change into what the transfer kept, when it came ([`Kept::take_in`]):
    /// formula 5 and the value layer's intake, work only the transfer does.
    pub(super) take_in_ms: f64,
    pub(super) transfer_tested: u64,
    pub(super) fresh_tested: u64,
    pub(super) astar_expanded: usize,
    pub(super) transfer_episodes: u32,
    pub(super) fresh_episodes: u32,
    pub(super) converged: bool,
    pub(super) optimal: bool,
    pub(super) fell_back: bool,
    pub(super) reused_cells: usize,
    pub(super) changed_cells: usize,
    /// The replan's work (repair and cells tested) and its bound (`replan_work_bound`).
    pub(super) work: u64,
    /// Repairs the replan left waiting in the table.
    pub(super) deferred: usize,
    pub(super) bound: u64,
    /// The tuned A*'s cost on the changed map (the optimum).
    pub(super) astar_cost: f64,
    /// The kept path from the robot's cell still cost the optimum on the changed map.
    pub(super) kept_optimal: Option<bool>,
    /// The replan returned a path other than the kept one although that was still optimal.
    pub(super) flip: bool,
}

thread_local! {
    /// What is written through to flush the caches before the cold A*.
    static COLD: std::cell::RefCell<Vec<u8>> =
        std::cell::RefCell::new(vec![0; super::measure::FLUSH_BYTES]);
}

/// Replans `q` on `changed` three ways, one after the other on this thread: with `kept` (the
/// transfer; the change taken into it first, timed apart as the node does it when the map
/// comes), then the tuned A* once (under the same conditions, right after the map intake,
/// nothing repeated), once more after flushing the caches, then a fresh learner, then A* repeated to a millisecond (warm caches, as
/// the plain bench times it). The measured replan and the transfer's plan, or `None` when either
/// the transfer or A* found no path.
pub(super) fn measure(
    changed: &Grid,
    q: Query,
    mut kept: Kept,
    change: &MapChange,
    intake_ms: f64,
    settings: &Settings,
    scratch: &mut astar::Scratch,
) -> Result<Option<(Replan, Plan)>, CliError> {
    let learning = &settings.learning;
    let t0 = Instant::now();
    kept.take_in(changed, learning);
    let take_in_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed + 1);
    let mut deadline = Deadline::after(settings.time_budget_s);
    let t0 = Instant::now();
    let transfer = planner::replan(changed, q, learning, kept, &mut rng, &mut deadline);
    let transfer_ms = t0.elapsed().as_secs_f64() * 1e3;
    let (s, g) = planner::resolve(changed, q)?;
    let t0 = Instant::now();
    let found = astar::search(changed, s, g, scratch);
    let astar_once_ms = t0.elapsed().as_secs_f64() * 1e3;
    // The same search from cold caches: the replan above ran with the caches as the change's
    // intake left them, and the search right after it finds the cells along the way warm.
    let astar_cold_ms = COLD.with(|buffer| {
        let mut buffer = buffer.borrow_mut();
        super::measure::flush(&mut buffer);
        let t0 = Instant::now();
        std::hint::black_box(astar::search(changed, s, g, scratch));
        t0.elapsed().as_secs_f64() * 1e3
    });
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed + 1);
    let mut deadline = Deadline::after(settings.time_budget_s);
    let t0 = Instant::now();
    let fresh = planner::plan(changed, q, learning, &mut rng, &mut deadline);
    let fresh_learner_ms = t0.elapsed().as_secs_f64() * 1e3;
    let (astar_ms, _) = super::measure::timed(|| astar::search(changed, s, g, scratch));
    let (Ok(transfer), Some(found)) = (transfer, found) else {
        return Ok(None);
    };
    let cost = transfer.learning.path.as_ref().map(|p| p.cost(changed));
    let optimal = cost.is_some_and(|c| (c - found.cost).abs() <= 1e-6 * found.cost.max(1.0));
    let repair = transfer.repair.clone().unwrap_or_default();
    let fresh = fresh.ok();
    let replan = Replan {
        transfer_ms,
        fresh_learner_ms,
        astar_ms,
        astar_once_ms,
        astar_cold_ms,
        intake_ms,
        take_in_ms,
        transfer_tested: transfer.learning.lookahead_tested,
        fresh_tested: fresh.as_ref().map_or(0, |p| p.learning.lookahead_tested),
        astar_expanded: found.expanded,
        transfer_episodes: transfer.learning.episodes,
        fresh_episodes: fresh.as_ref().map_or(0, |p| p.learning.episodes),
        converged: transfer.learning.converged(),
        optimal,
        fell_back: repair.fell_back,
        reused_cells: repair.tail.len(),
        changed_cells: change.len(),
        work: repair.work,
        deferred: repair.deferred,
        bound: repair.bound,
        astar_cost: found.cost,
        kept_optimal: None,
        flip: false,
    };
    Ok(Some((replan, transfer)))
}

/// Builds `plan`'s goal-rooted layer for the replans that follow (`replan_goal_values`), timed
/// beside the tuned A* once on the same query: the build's time over A*'s, `None` when nothing
/// was built.
pub(super) fn prepare(
    grid: &Grid,
    query: Query,
    settings: &Settings,
    plan: &mut Plan,
    scratch: &mut astar::Scratch,
) -> Option<f64> {
    let t0 = Instant::now();
    planner::prepare_replans(grid, query, &settings.learning, plan)?;
    let build_ms = t0.elapsed().as_secs_f64() * 1e3;
    let (s, g) = planner::resolve(grid, query).ok()?;
    let t0 = Instant::now();
    astar::search(grid, s, g, scratch)?;
    Some(build_ms / (t0.elapsed().as_secs_f64() * 1e3).max(1e-6))
}

/// With `value_cache_complete` (the node's default), what the node does between a plan and the
/// next request to its goal: the plan's layer completed for the whole map, off the request's
/// path (the node runs it off its executor); a floor layer on `floor`, the lowest states seen
/// (`value_cache_floor_map`), when given. Its time in ms, `None` when nothing was completed.
pub(super) fn complete_between(
    grid: &Grid,
    settings: &Settings,
    plan: &mut Plan,
    floor: Option<&FloorMap>,
) -> Option<f64> {
    if !settings.value_cache_complete {
        return None;
    }
    let layer = plan.goal_values.as_mut()?;
    let t0 = Instant::now();
    match floor {
        Some(floor) => floor.complete(layer, grid),
        None => layer.complete(grid),
    };
    Some(t0.elapsed().as_secs_f64() * 1e3)
}
