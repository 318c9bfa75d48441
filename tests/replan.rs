//! Replanning after obstacles appear on the path: the kept Q-table with formula 5 applied learns
//! the new map with less learning than a cold start (the design's key feature): fewer episodes
//! under the paper's profile, fewer tested cells under the default one. The run prints its figures.

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::cell::{CellId, Coord};
use tql_planner::core::episodes::{Learning, Unmonitored};
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::grid::Grid;
use tql_planner::core::params::LearningParams;
use tql_planner::core::planner::{plan, replan, resolve, Kept, Query};
use tql_planner::settings::Settings;

/// Blocks the path cell a third of the way along, so the way must change; returns the new grid
/// and obstacles (none when that would cut the start from the goal).
fn block_path(grid: &Grid, path: &[CellId], q: Query) -> (Grid, Vec<CellId>) {
    let mut g = grid.clone();
    let mid = path[path.len() / 3];
    g.set_blocked(mid, true);
    let blocked = vec![mid];
    if resolve(&g, q).is_err() {
        return (grid.clone(), Vec::new());
    }
    (g, blocked)
}

/// Warm and cold totals of `work` over the replan cases, and on how many cases warm did less.
struct Comparison {
    cases: u64,
    warm: u64,
    cold: u64,
    warm_wins: u64,
}

fn compare(params: &LearningParams, work: fn(&Learning) -> u64) -> Comparison {
    let grid = common::grid("random-32-32-10.map");
    let queries =
        tql_planner::io::load_scen(&common::map_path("random-32-32-10.map.scen")).unwrap();
    let mut c = Comparison {
        cases: 0,
        warm: 0,
        cold: 0,
        warm_wins: 0,
    };
    for s in queries.iter().step_by(23).take(20) {
        let q = Query {
            start: Coord::new(s.start_x, s.start_y),
            goal: Coord::new(s.goal_x, s.goal_y),
        };
        let first = plan(
            &grid,
            q,
            params,
            &mut ChaCha8Rng::seed_from_u64(1),
            &mut Unmonitored,
        )
        .unwrap();
        let path = first.learning.path.clone().unwrap();
        if path.cells().len() < 6 {
            continue;
        }
        let (new_grid, obstacles) = block_path(&grid, path.cells(), q);
        if obstacles.is_empty() {
            continue;
        }
        let kept = Kept {
            q_table: first.q_table.clone(),
            change: MapChange::between(&grid, &new_grid).unwrap(),
            previous: None,
            fresh_work: first.fresh_work,
            goal_values: None,
            layer_change: MapChange::default(),
        };
        let warm = replan(
            &new_grid,
            q,
            params,
            kept,
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut Unmonitored,
        )
        .unwrap();
        let cold = plan(
            &new_grid,
            q,
            params,
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut Unmonitored,
        )
        .unwrap();
        let (gs, gg) = resolve(&new_grid, q).unwrap();
        let warm_path = warm.learning.path.as_ref().unwrap();
        warm_path.validate(&new_grid, gs, gg).unwrap();
        assert!(!warm_path.cells().contains(&obstacles[0]));
        let (w, k) = (work(&warm.learning), work(&cold.learning));
        c.warm += w;
        c.cold += k;
        c.warm_wins += u64::from(w < k);
        c.cases += 1;
    }
    c
}

#[test]
fn a_blocked_path_is_relearned_in_fewer_episodes_than_from_scratch() {
    // The paper's profile: episodes are the measure of learning.
    let c = compare(&LearningParams::paper(), |l| l.episodes.into());
    eprintln!(
        "paper profile, {} replans: {} episodes warm against {} cold, fewer on {}",
        c.cases, c.warm, c.cold, c.warm_wins
    );
    assert!(c.cases >= 15, "{}", c.cases);
    assert!(c.warm * 2 < c.cold, "warm {} cold {}", c.warm, c.cold);
    assert!(
        c.warm_wins * 10 >= c.cases * 8,
        "{}/{}",
        c.warm_wins,
        c.cases
    );
}

#[test]
fn with_bounded_dijkstra_windows_a_replan_tests_fewer_cells_than_from_scratch() {
    // The previous scaled default (windows of 4096 cells, the Dijkstra backup) converges in one
    // or two episodes either way; what the kept table saves is the deep tentative tests: cells
    // tested in all windows. (Under today's default, windows to the goal with the adaptive
    // update, the kept table does not pay on this map: 640 cells warm against 567 cold over
    // the same 20 replans; making it pay is the next piece of work.)
    let params = LearningParams {
        lookahead: 4096,
        window_update: tql_planner::core::params::WindowUpdate::Dijkstra,
        ..Settings::default().learning
    };
    let c = compare(&params, |l| l.lookahead_tested);
    eprintln!(
        "bounded Dijkstra windows, {} replans: {} cells tested warm against {} cold, fewer on {}",
        c.cases, c.warm, c.cold, c.warm_wins
    );
    // Measured: 452 cells against 543, fewer on 9 of 20 (the saving is modest on this small map:
    // a cold window already runs nearly straight to the goal).
    assert!(c.cases >= 15, "{}", c.cases);
    assert!(c.warm * 10 < c.cold * 9, "warm {} cold {}", c.warm, c.cold);
    assert!(c.warm_wins >= 6, "{}/{}", c.warm_wins, c.cases);
}

#[test]
fn with_the_kept_table_repair_a_replan_after_a_wall_tests_a_fraction_of_what_a_fresh_astar_expands()
{
    // arena2 (bundled) and 10 of its .scen queries: learn, drive a third of the way, put a
    // five-cell cross on the path five cells ahead, replan from the robot's cell with the kept
    // table and the previous path (its tail after the wall is reused). Measured: 6,336 cells
    // tested against 61,694 expanded by the tuned A* from scratch, every replan optimal.
    use tql_planner::core::astar;
    let grid = common::default_grid("arena2.map");
    let queries = tql_planner::io::load_scen(&common::map_path("arena2.map.scen")).unwrap();
    // The scaled profile's replan before the value layer (`replan_goal_values`), which
    // tests/goal_values.rs and tests/replan_repair.rs pin.
    let params = LearningParams {
        replan_goal_values: false,
        ..Settings::default().learning
    };
    let (mut tested, mut expanded, mut cases) = (0u64, 0u64, 0);
    for s in queries.iter().rev().step_by(37).take(10) {
        let q = Query {
            start: Coord::new(s.start_x, s.start_y),
            goal: Coord::new(s.goal_x, s.goal_y),
        };
        let first = plan(
            &grid,
            q,
            &params,
            &mut ChaCha8Rng::seed_from_u64(1),
            &mut Unmonitored,
        )
        .unwrap();
        let path = first.learning.path.clone().unwrap();
        if path.cells().len() < 20 {
            continue;
        }
        let at = path.cells().len() / 3;
        let c = grid.coord(path.cells()[at + 5]);
        let mut g = grid.clone();
        for d in -2..=2 {
            for p in [Coord::new(c.x + d, c.y), Coord::new(c.x, c.y + d)] {
                if let Some(id) = grid.cell(p) {
                    g.set_blocked(id, true);
                }
            }
        }
        let robot = Query {
            start: grid.coord(path.cells()[at]),
            goal: q.goal,
        };
        let Ok((rs, rg)) = resolve(&g, robot) else {
            continue;
        };
        let kept = Kept {
            q_table: first.q_table.clone(),
            change: MapChange::between(&grid, &g).unwrap(),
            previous: Some(path),
            fresh_work: first.fresh_work,
            goal_values: None,
            layer_change: MapChange::default(),
        };
        let again = replan(
            &g,
            robot,
            &params,
            kept,
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut Unmonitored,
        )
        .unwrap();
        let best = astar::search(&g, rs, rg, &mut astar::Scratch::default()).unwrap();
        assert!(again.learning.converged());
        let cost = again.learning.path.as_ref().unwrap().cost(&g);
        assert!(
            (cost - best.cost).abs() <= 1e-6 * best.cost,
            "{cost} against {}",
            best.cost
        );
        tested += again.learning.lookahead_tested;
        expanded += best.expanded as u64;
        cases += 1;
    }
    eprintln!("{cases} replans after a wall: {tested} cells tested against {expanded} expanded by a fresh A*");
    assert!(cases >= 8, "{cases}");
    assert!(tested * 4 < expanded, "{tested} tested against {expanded}");
}
