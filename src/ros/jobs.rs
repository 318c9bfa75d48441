//! Planning jobs as the node runs them, off the DDS executor: one learning run with
//! cancellation (preemption, shutdown), a wall-time budget and progress reports.

use crate::core::astar;
use crate::core::cell::{CellId, Coord};
use crate::core::episodes::{EpisodeReport, EpisodeView, Monitor};
use crate::core::grid::Grid;
use crate::core::planner::{plan, replan, resolve_escaping, Kept, Plan, PlanError, Query};
use crate::settings::Settings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

thread_local! {
    /// The reference A*'s per-cell memory, kept by each thread that runs jobs: allocated for
    /// every job it cost more than the search on a large map (13 bytes a cell, 59 MB on a 5 cm
    /// map of 4.5 million cells), and the job's reply waits for it.
    static REFERENCE_SCRATCH: RefCell<astar::Scratch> = RefCell::new(astar::Scratch::default());
}

/// The tuned A* between `a` and `b`, on this thread's kept memory.
fn reference_search(grid: &Grid, a: CellId, b: CellId) -> Option<astar::Found> {
    REFERENCE_SCRATCH.with(|kept| match kept.try_borrow_mut() {
        Ok(mut scratch) => astar::search(grid, a, b, &mut scratch),
        // Not reached (nothing here calls back into a job), but a fresh one is as correct.
        Err(_) => astar::search(grid, a, b, &mut astar::Scratch::default()),
    })
}

/// What to learn.
#[derive(Clone, Debug)]
pub struct JobInput {
    /// The grid.
    pub grid: Arc<Grid>,
    /// Start and goal cells.
    pub query: Query,
    /// Settings at the time the job was made.
    pub settings: Settings,
    /// What was kept of the previous plan to this goal, for a replan (after a map change, or
    /// from another start on the same map).
    pub warm: Option<Kept>,
}

/// What a job produced.
#[derive(Debug)]
pub struct JobOutput {
    /// The plan, or why there is none.
    pub result: Result<Plan, PlanError>,
    /// Wall time of learning.
    pub learn_ms: f64,
    /// A* length of the same query, when there is a path.
    pub optimal_length: Option<usize>,
    /// A* cost of the same query, when there is a path.
    pub optimal_cost: Option<f64>,
    /// Cost of the learned path, when there is one.
    pub path_cost: Option<f64>,
    /// Cells the reference A* expanded on the same query from scratch: what a fresh plan costs.
    pub astar_expanded: Option<u64>,
}

struct JobMonitor<'a> {
    cancel: &'a AtomicBool,
    deadline: Option<Instant>,
    progress: &'a mut dyn FnMut(&EpisodeReport),
    view: Option<&'a mut dyn FnMut(&EpisodeView<'_>)>,
}

impl Monitor for JobMonitor<'_> {
    fn should_stop(&mut self) -> bool {
        self.cancel.load(Ordering::Relaxed) || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn episode_done(&mut self, report: &EpisodeReport) {
        (self.progress)(report);
    }

    fn watches(&self) -> bool {
        self.view.is_some()
    }

    fn episode_seen(&mut self, view: &EpisodeView<'_>) {
        if let Some(f) = self.view.as_mut() {
            f(view);
        }
    }
}

/// Runs one job to its end (convergence, budget, or `cancel`).
pub fn run(
    input: JobInput,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&EpisodeReport),
) -> JobOutput {
    run_watched(input, cancel, progress, None)
}

/// [`run`], showing each episode to `view` (the live view).
pub fn run_watched<'a>(
    input: JobInput,
    cancel: &'a AtomicBool,
    progress: &'a mut dyn FnMut(&EpisodeReport),
    view: Option<&'a mut dyn FnMut(&EpisodeView<'_>)>,
) -> JobOutput {
    let s = &input.settings;
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let deadline =
        (s.time_budget_s > 0.0).then(|| Instant::now() + Duration::from_secs_f64(s.time_budget_s));
    let mut monitor = JobMonitor {
        cancel,
        deadline,
        progress,
        view,
    };
    let t0 = Instant::now();
    let result = match input.warm {
        Some(q) => replan(
            &input.grid,
            input.query,
            &s.learning,
            q,
            &mut rng,
            &mut monitor,
        ),
        None => plan(
            &input.grid,
            input.query,
            &s.learning,
            &mut rng,
            &mut monitor,
        ),
    };
    let learn_ms = t0.elapsed().as_secs_f64() * 1e3;
    // The path the robot drives: out of the inscribed band and into it, when an end is there.
    let mut result = result;
    let path_cost = result
        .as_mut()
        .ok()
        .and_then(|p| p.drive_escapes(&input.grid));
    // The tuned reference A* between the same free ends (the escapes are the cheapest ways out
    // and in): optimal length and cost, and its expansions as the fresh estimate.
    let ends = resolve_escaping(&input.grid, input.query, &s.learning).ok();
    let optimal = ends
        .as_ref()
        .and_then(|(a, b, _)| reference_search(&input.grid, *a, *b));
    let escapes = ends.map(|(_, _, e)| e).unwrap_or_default();
    JobOutput {
        result,
        learn_ms,
        optimal_length: optimal.as_ref().map(|f| f.path.moves() + escapes.moves()),
        optimal_cost: optimal.as_ref().map(|f| f.cost + escapes.cost()),
        path_cost,
        astar_expanded: optimal.map(|f| f.expanded as u64),
    }
}

/// The free cell nearest `goal` within `radius_cells` (Euclidean), `goal` itself when free; as
/// NavFn's tolerance, only cells reachable from `start` count when it is given (a free cell
/// behind a wall is no goal).
pub fn snap_to_free(
    grid: &Grid,
    goal: Coord,
    radius_cells: f64,
    start: Option<Coord>,
) -> Option<Coord> {
    let start = start.and_then(|s| grid.cell(s));
    let usable = |c: Coord| {
        grid.cell(c)
            .is_some_and(|id| !grid.is_blocked(id) && start.is_none_or(|s| grid.connected(s, id)))
    };
    let free = |c: Coord| grid.cell(c).is_some_and(|id| !grid.is_blocked(id));
    if free(goal) {
        return Some(goal);
    }
    let r = radius_cells.floor() as i64;
    let mut best: Option<(i64, Coord)> = None;
    for dy in -r..=r {
        for dx in -r..=r {
            let d2 = dx * dx + dy * dy;
            let c = Coord::new(goal.x + dx, goal.y + dy);
            if (d2 as f64) <= radius_cells * radius_cells
                && usable(c)
                && best.is_none_or(|(b, _)| d2 < b)
            {
                best = Some((d2, c));
            }
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;

    #[test]
    fn goals_in_obstacles_snap_within_the_tolerance_only() {
        let mut blocked = vec![false; 25];
        for i in [6, 7, 8, 11, 12, 13, 16, 17, 18] {
            blocked[i] = true; // a 3x3 block in the middle of a 5x5 grid
        }
        let g = Grid::from_blocked(5, 5, blocked, Connectivity::Four).unwrap();
        assert_eq!(snap_to_free(&g, Coord::new(2, 2), 1.5, None), None);
        let s = snap_to_free(&g, Coord::new(2, 2), 2.0, None).unwrap();
        assert_eq!((s.x - 2).abs() + (s.y - 2).abs(), 2);
        assert_eq!(
            snap_to_free(&g, Coord::new(0, 0), 0.0, None),
            Some(Coord::new(0, 0))
        );
    }

    #[test]
    fn a_goal_snaps_only_to_free_cells_reachable_from_the_start() {
        // 5x3: column 2 is a wall; the goal (2, 1) is in it, (1, 1) and (3, 1) are equally near,
        // only (3, 1) is on the start's side.
        let mut blocked = vec![false; 15];
        for y in 0..3 {
            blocked[y * 5 + 2] = true;
        }
        let g = Grid::from_blocked(5, 3, blocked, Connectivity::Eight).unwrap();
        let goal = Coord::new(2, 1);
        let from_right = snap_to_free(&g, goal, 1.0, Some(Coord::new(4, 1)));
        assert_eq!(from_right, Some(Coord::new(3, 1)));
        let from_left = snap_to_free(&g, goal, 1.0, Some(Coord::new(0, 0)));
        assert_eq!(from_left, Some(Coord::new(1, 1)));
    }

    #[test]
    fn a_cancelled_job_stops_without_a_path() {
        let g = Arc::new(Grid::from_blocked(30, 30, vec![false; 900], Connectivity::Four).unwrap());
        let input = JobInput {
            grid: g,
            query: Query {
                start: Coord::new(0, 0),
                goal: Coord::new(29, 29),
            },
            settings: Settings::default(),
            warm: None,
        };
        let cancel = AtomicBool::new(true);
        let out = run(input, &cancel, &mut |_| {});
        assert!(matches!(
            out.result,
            Err(PlanError::NoPathWithinBudget { .. })
        ));
        assert_eq!(out.optimal_length, Some(58));
    }
}
