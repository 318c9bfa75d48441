//! Replanning after obstacles appear on the path: the kept Q-table with formula 5 applied learns
//! the new map in fewer episodes than a cold start (the design's key feature). Measured on 20
//! queries of `random-32-32-10`: 425 episodes in all against 2009, fewer on 17 of the 20.

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::cell::{CellId, Coord};
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::grid::Grid;
use tql_planner::core::params::LearningParams;
use tql_planner::core::planner::{plan, replan, resolve, Query};
use tql_planner::core::transfer::penalize_moves_into;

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

#[test]
fn a_blocked_path_is_relearned_in_fewer_episodes_than_from_scratch() {
    let grid = common::grid("random-32-32-10.map");
    let queries =
        tql_planner::io::load_scen(&common::map_path("random-32-32-10.map.scen")).unwrap();
    let params = LearningParams::default();
    let (mut warm_total, mut cold_total, mut cases, mut warm_wins) = (0u32, 0u32, 0u32, 0u32);
    for s in queries.iter().step_by(23).take(20) {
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
        if path.cells().len() < 6 {
            continue;
        }
        let (new_grid, obstacles) = block_path(&grid, path.cells(), q);
        if obstacles.is_empty() {
            continue;
        }
        let mut kept = first.q_table.clone();
        penalize_moves_into(&new_grid, &mut kept, &obstacles, params.r_b);
        let warm = replan(
            &new_grid,
            q,
            &params,
            kept,
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut Unmonitored,
        )
        .unwrap();
        let cold = plan(
            &new_grid,
            q,
            &params,
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut Unmonitored,
        )
        .unwrap();
        let (gs, gg) = resolve(&new_grid, q).unwrap();
        warm.learning
            .path
            .as_ref()
            .unwrap()
            .validate(&new_grid, gs, gg)
            .unwrap();
        assert!(!warm
            .learning
            .path
            .as_ref()
            .unwrap()
            .cells()
            .contains(&obstacles[0]));
        warm_total += warm.learning.episodes;
        cold_total += cold.learning.episodes;
        warm_wins += u32::from(warm.learning.episodes < cold.learning.episodes);
        cases += 1;
    }
    eprintln!("{cases} replans: {warm_total} episodes warm against {cold_total} cold, fewer on {warm_wins}");
    assert!(cases >= 15, "{cases}");
    assert!(
        warm_total * 2 < cold_total,
        "warm {warm_total} cold {cold_total}"
    );
    assert!(warm_wins * 10 >= cases * 8, "{warm_wins}/{cases}");
}
