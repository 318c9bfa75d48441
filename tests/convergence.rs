//! Convergence on real benchmark maps: TQL and TQL-RWKT settle on a valid path close to A*, and
//! under the default profile on a shortest one.
//!
//! The thresholds are what was measured, with a margin (queries evenly spaced through the `.scen`
//! file, seed 1, the paper's profile; the run prints its figures): on `random-32-32-10` tql converged
//! 20/20 with 15/20 optimal (mean length ratio 1.02), tql_rwkt 20/20 with 10/20 optimal (1.12). Optimality is not the norm: with gamma 0.8 and greedy selection
//! TQL settles on a near-shortest path, and the measured shares are reported, not hidden.

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::params::{LearningParams, Method};
use tql_planner::core::planner::{plan, resolve, Query};
use tql_planner::core::reference;

struct Figures {
    converged: usize,
    optimal: usize,
    mean_ratio: f64,
}

/// `queries` evenly spaced through a `.scen` file.
fn scen_queries(scen: &str, queries: usize) -> Vec<Query> {
    let all = tql_planner::io::load_scen(&common::map_path(scen)).unwrap();
    let step = (all.len() / queries).max(1);
    all.iter()
        .step_by(step)
        .take(queries)
        .map(|q| Query {
            start: Coord::new(q.start_x, q.start_y),
            goal: Coord::new(q.goal_x, q.goal_y),
        })
        .collect()
}

/// Learns every query with seed 1, checks each path against A*, and sums up. With
/// `proven_optimal`, a converged path must also be a shortest one.
fn figures(
    grid: &tql_planner::core::grid::Grid,
    params: &LearningParams,
    qs: &[Query],
    proven_optimal: bool,
) -> Figures {
    let mut f = Figures {
        converged: 0,
        optimal: 0,
        mean_ratio: 0.0,
    };
    for query in qs {
        let (s, g) = resolve(grid, *query).unwrap();
        let p = plan(
            grid,
            *query,
            params,
            &mut ChaCha8Rng::seed_from_u64(1),
            &mut Unmonitored,
        )
        .unwrap();
        let path = p.learning.path.as_ref().unwrap();
        path.validate(grid, s, g).unwrap();
        let optimal = reference::astar(grid, s, g).unwrap().moves();
        assert!(path.moves() >= optimal);
        if proven_optimal {
            assert!(
                !p.learning.converged() || path.moves() == optimal,
                "{query:?}"
            );
        }
        f.converged += usize::from(p.learning.converged());
        f.optimal += usize::from(path.moves() == optimal);
        f.mean_ratio += path.moves() as f64 / optimal.max(1) as f64 / qs.len() as f64;
    }
    f
}

fn run(method: Method, map: &str, scen: &str, queries: usize, max_episodes: u32) -> Figures {
    let params = LearningParams {
        method,
        max_episodes,
        ..LearningParams::default()
    };
    let f = figures(
        &common::grid(map),
        &params,
        &scen_queries(scen, queries),
        false,
    );
    eprintln!(
        "{map} {method:?}: converged {}/{queries}, optimal {}/{queries}, mean ratio {:.3}",
        f.converged, f.optimal, f.mean_ratio
    );
    f
}

#[test]
fn tql_converges_near_optimal_on_random_32_32_10() {
    let f = run(
        Method::Tql,
        "random-32-32-10.map",
        "random-32-32-10.map.scen",
        20,
        400,
    );
    assert!(f.converged >= 17, "converged {}/20", f.converged);
    assert!(f.optimal >= 11, "optimal {}/20", f.optimal);
    assert!(f.mean_ratio <= 1.08, "mean ratio {}", f.mean_ratio);
}

#[test]
fn tql_rwkt_converges_near_optimal_on_random_32_32_10() {
    let f = run(
        Method::TqlRwkt,
        "random-32-32-10.map",
        "random-32-32-10.map.scen",
        20,
        400,
    );
    assert!(f.converged >= 17, "converged {}/20", f.converged);
    assert!(f.optimal >= 7, "optimal {}/20", f.optimal);
    assert!(f.mean_ratio <= 1.18, "mean ratio {}", f.mean_ratio);
}

#[test]
fn tql_rwkt_converges_on_a_dragon_age_map_given_more_episodes() {
    // 5623 free cells: greedy TQL with a zero-initialised table explores nearly all of them
    // before the path settles, so the default 400 episodes are not enough here.
    let f = run(Method::TqlRwkt, "rmtst01.map", "rmtst01.map.scen", 10, 1500);
    assert!(f.converged >= 6, "converged {}/10", f.converged);
    assert!(f.mean_ratio <= 1.2, "mean ratio {}", f.mean_ratio);
}

#[test]
fn every_method_learns_an_open_room_exactly() {
    // 8x8 with no obstacles, corner to corner: small enough that each learner settles on a
    // shortest path within the default 400 episodes.
    let grid = tql_planner::core::grid::Grid::from_blocked(
        8,
        8,
        vec![false; 64],
        tql_planner::core::actions::Connectivity::Four,
    )
    .unwrap();
    let q = Query {
        start: Coord::new(0, 0),
        goal: Coord::new(7, 7),
    };
    for method in Method::ALL {
        let params = LearningParams {
            method,
            ..LearningParams::default()
        };
        let p = plan(
            &grid,
            q,
            &params,
            &mut ChaCha8Rng::seed_from_u64(3),
            &mut Unmonitored,
        )
        .unwrap();
        assert!(p.learning.converged(), "{method:?}");
        assert_eq!(p.learning.path.unwrap().moves(), 14, "{method:?}");
    }
}

/// `n` random pairs of distinct free cells joined by legal moves (seeded).
fn random_pairs(grid: &tql_planner::core::grid::Grid, n: usize) -> Vec<Query> {
    use rand::Rng;
    use tql_planner::core::cell::CellId;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let free: Vec<CellId> = (0..grid.len() as u32)
        .map(CellId)
        .filter(|c| !grid.is_blocked(*c))
        .collect();
    let mut out = Vec::new();
    while out.len() < n {
        let s = free[rng.random_range(0..free.len())];
        let g = free[rng.random_range(0..free.len())];
        if s != g && reference::reachable(grid, s, g) {
            out.push(Query {
                start: grid.coord(s),
                goal: grid.coord(g),
            });
        }
    }
    out
}

/// Figures of the default profile (`Settings::default()`) on `queries` of a bundled map: from
/// its `.scen` file when given, else random reachable pairs (as `bench` draws them). Converged
/// under this profile means proven shortest (see `core::episodes`), and that is checked.
fn run_default(map: &str, scen: Option<&str>, queries: usize) -> Figures {
    let grid = common::grid(map);
    let params = tql_planner::settings::Settings::default().learning;
    let qs = match scen {
        Some(scen) => scen_queries(scen, queries),
        None => random_pairs(&grid, queries),
    };
    let f = figures(&grid, &params, &qs, true);
    eprintln!(
        "{map} default profile: converged {}/{}, optimal {}/{}, mean ratio {:.3}",
        f.converged,
        qs.len(),
        f.optimal,
        qs.len(),
        f.mean_ratio
    );
    f
}

#[test]
fn the_default_profile_converges_to_shortest_paths_on_every_bundled_map() {
    // Measured: every query converged on a shortest path on each of these maps (20 queries each;
    // 10 on the Nav2 depot). A converged path is provably optimal under this profile, so the
    // optimal count must equal the converged count; the margin is on how many converge.
    for (map, scen, n, least) in [
        (
            "random-32-32-10.map",
            Some("random-32-32-10.map.scen"),
            20,
            19,
        ),
        ("rmtst01.map", Some("rmtst01.map.scen"), 20, 19),
        ("arena2.map", Some("arena2.map.scen"), 20, 19),
        ("turtlebot3_world.yaml", None, 20, 20),
        ("aws_small_warehouse_005.yaml", None, 20, 19),
        ("nav2_depot.yaml", None, 10, 9),
    ] {
        let f = run_default(map, scen, n);
        assert!(f.converged >= least, "{map}: converged {}/{n}", f.converged);
        assert!(f.mean_ratio <= 1.01, "{map}: mean ratio {}", f.mean_ratio);
    }
}
