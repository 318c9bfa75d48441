//! Plans a robot can drive: octile moves whose costs match the Moving AI optima, no corner
//! cutting, cost-optimal plans on costmaps, Nav2's inflation, and clear errors for bad settings.

mod common;

use common::{cli, cli_json, load, map_path};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::astar;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::grid::{Grid, GridError, GridParams};
use tql_planner::core::planner::{plan, Query};
use tql_planner::settings::{ParamValue, Settings};

/// The default settings (octile moves, costs on) learn every sampled `.scen` query of the bundled
/// Moving AI maps to a converged path whose cost is the scenario's optimum (column 9).
#[test]
fn default_plans_cost_the_scen_optima() {
    let settings = Settings::default();
    for name in ["arena2.map", "random-32-32-10.map", "rmtst01.map"] {
        let grid = load(name).to_grid(&settings.grid).unwrap();
        let text = std::fs::read_to_string(map_path(&format!("{name}.scen"))).unwrap();
        let queries = tql_planner::core::maps::movingai::parse_scen(&text).unwrap();
        let step = (queries.len() / 20).max(1);
        for q in queries.iter().step_by(step).take(20) {
            let query = Query {
                start: Coord::new(q.start_x, q.start_y),
                goal: Coord::new(q.goal_x, q.goal_y),
            };
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let p = plan(&grid, query, &settings.learning, &mut rng, &mut Unmonitored).unwrap();
            assert!(p.learning.converged(), "{name} {query:?}");
            let cost = p.learning.path.as_ref().unwrap().cost(&grid);
            assert!(
                (cost - q.optimal_length).abs() < 0.01,
                "{name} {query:?}: cost {cost}, .scen optimum {}",
                q.optimal_length
            );
        }
    }
}

fn random_grid(width: u32, height: u32, blocked: &[bool], costs: &[u8], multiplier: f64) -> Grid {
    let data: Vec<i8> = blocked
        .iter()
        .zip(costs)
        .map(|(b, c)| if *b { 100 } else { *c as i8 })
        .collect();
    let params = GridParams {
        occupied_threshold: 99,
        cost_travel_multiplier: multiplier,
        ..GridParams::robot()
    };
    Grid::from_occupancy(width, height, &data, &params).unwrap()
}

fn cells(n: usize) -> impl Strategy<Value = (Vec<bool>, Vec<u8>)> {
    (
        prop::collection::vec(prop::bool::weighted(0.25), n),
        prop::collection::vec(0u8..99, n),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// On random costmaps the learner's converged path costs what the tuned A* finds (1e-6
    /// relative), the generic A* agrees, and no diagonal move of it cuts a blocked corner.
    #[test]
    fn learned_paths_are_cost_optimal_and_never_cut_corners(
        (blocked, costs) in cells(14 * 11),
        start in (0i64..14, 0i64..11),
        goal in (0i64..14, 0i64..11),
        multiplier in prop::sample::select(vec![0.0, 2.0, 5.0]),
    ) {
        let grid = random_grid(14, 11, &blocked, &costs, multiplier);
        let query = Query { start: Coord::new(start.0, start.1), goal: Coord::new(goal.0, goal.1) };
        let settings = Settings::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let Ok(p) = plan(&grid, query, &settings.learning, &mut rng, &mut Unmonitored) else {
            // Blocked or unreachable ends are refused before learning (pinned elsewhere).
            return Ok(());
        };
        prop_assert!(p.learning.converged());
        let path = p.learning.path.unwrap();
        let (s, g) = (grid.cell(query.start).unwrap(), grid.cell(query.goal).unwrap());
        prop_assert!(path.validate(&grid, s, g).is_ok());
        for pair in path.cells().windows(2) {
            let (a, b) = (grid.coord(pair[0]), grid.coord(pair[1]));
            if a.x != b.x && a.y != b.y {
                let side1 = grid.cell(Coord::new(b.x, a.y)).unwrap();
                let side2 = grid.cell(Coord::new(a.x, b.y)).unwrap();
                prop_assert!(!grid.is_blocked(side1) && !grid.is_blocked(side2));
            }
        }
        let best = astar::search(&grid, s, g, &mut astar::Scratch::default()).unwrap();
        let cost = path.cost(&grid);
        prop_assert!((cost - best.cost).abs() <= 1e-6 * best.cost.max(1.0), "{} vs {}", cost, best.cost);
        let generic = tql_planner::core::reference::astar(&grid, s, g).unwrap().cost(&grid);
        prop_assert!((generic - best.cost).abs() <= 1e-6 * best.cost.max(1.0));
    }
}

/// Costs keep paths off walls: in a corridor with a costly band along one wall, the plan takes
/// the cheap side even though both are as short.
#[test]
fn a_cost_band_moves_the_path_away_from_the_wall() {
    // 9 x 3: row 0 costs 90 per cell, rows 1-2 free; start and goal on row 1.
    let mut costs = vec![0u8; 27];
    costs[..9].fill(90);
    let grid = random_grid(9, 3, &[false; 27], &costs, 2.0);
    let query = Query {
        start: Coord::new(0, 0),
        goal: Coord::new(8, 0),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let p = plan(
        &grid,
        query,
        &Settings::default().learning,
        &mut rng,
        &mut Unmonitored,
    )
    .unwrap();
    let path = p.learning.path.unwrap();
    // Leaves the band at once, runs along row 1, and comes back only at the end.
    let on_band = path.cells().iter().filter(|c| c.0 < 9).count();
    assert_eq!(on_band, 2, "{:?}", path.cells());
    // Off the band diagonally (sqrt(2), into a free cell), 7 along row 1, then up into the
    // goal (1 x 2.8): cheaper than a diagonal into the band at the end (sqrt(2) x 2.8).
    let expected = std::f64::consts::SQRT_2 + 7.0 + 2.8;
    assert!(
        (path.cost(&grid) - expected).abs() < 1e-9,
        "{}",
        path.cost(&grid)
    );
}

/// `tql_planner costmap` inflates as nav2_costmap_2d: on a 7x1 map with an obstacle at the left
/// end (0.1 m cells, robot radius 0.15 m, inflation radius 0.35 m, scaling 3.0), hand-computed:
/// d = 0.1 inscribed (99); 0.2: 252 e^-0.15 = 216 -> 84; 0.3: 252 e^-0.45 = 160 -> 62;
/// 0.4 (ceil(0.35 / 0.1) = 4 cells): 252 e^-0.75 = 119 -> 46; beyond: 0.
#[test]
fn the_costmap_maker_matches_a_hand_computed_inflation() {
    let dir = tempfile::tempdir().unwrap();
    let mut pgm = b"P5\n7 1\n255\n".to_vec();
    pgm.extend([0u8, 254, 254, 254, 254, 254, 254]);
    std::fs::write(dir.path().join("tiny.pgm"), pgm).unwrap();
    std::fs::write(
        dir.path().join("tiny.yaml"),
        "image: tiny.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n",
    )
    .unwrap();
    let out = dir.path().join("out.yaml");
    let (code, v) = cli_json(&[
        "costmap",
        dir.path().join("tiny.yaml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--robot-radius",
        "0.15",
        "--inflation-radius",
        "0.35",
        "--cost-scaling-factor",
        "3.0",
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    let map = tql_planner::io::load_map(&out).unwrap();
    assert_eq!(map.data, vec![100, 99, 84, 62, 46, 0, 0]);
    assert_eq!(map.resolution, 0.1);
}

/// Bad settings are refused with the setting named, and nothing is planned.
#[test]
fn bad_costs_multipliers_and_connectivity_are_clear_errors() {
    let params = GridParams::robot();
    assert_eq!(
        Grid::from_occupancy(2, 1, &[0, 101], &params).unwrap_err(),
        GridError::CellValue {
            index: 1,
            value: 101
        }
    );
    let negative = GridParams {
        cost_travel_multiplier: -1.0,
        ..params
    };
    assert_eq!(
        Grid::from_occupancy(2, 1, &[0, 0], &negative).unwrap_err(),
        GridError::CostMultiplier(-1.0)
    );
    let mut s = Settings::default();
    let e = s
        .set("cost_travel_multiplier", &ParamValue::Double(-0.5))
        .unwrap_err();
    assert!(e.to_string().contains("cost_travel_multiplier"), "{e}");
    let e = s.set("connectivity", &ParamValue::Integer(6)).unwrap_err();
    assert!(e.to_string().contains("connectivity"), "{e}");
    assert_eq!(s, Settings::default());

    let map = map_path("random-32-32-10.map");
    for (setting, named) in [
        ("cost_travel_multiplier=-1", "cost_travel_multiplier"),
        ("connectivity=6", "connectivity"),
    ] {
        let out = cli(&[
            "plan",
            "--map",
            map.to_str().unwrap(),
            "--start",
            "0,0",
            "--goal",
            "5,5",
            "--set",
            setting,
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(out.status.code(), Some(4), "{v}");
        assert_eq!(v["status"], "error");
        assert!(v.get("path").is_none());
        assert!(
            v["error"]["message"].as_str().unwrap().contains(named),
            "{v}"
        );
    }
}
