//! Replans with the kept Q-table after the map changed (obstacles appear or go, costs rise or
//! fall, both in one update): under the default profile (values raised by propagation where
//! costs fell, the work bound, the kept path kept) and with the earlier lifting repair, every
//! converged replan costs what the tuned A* finds on the changed map, from the robot's cell part
//! of the way along the previous path; over a chain of updates too, and the kept path comes back
//! unchanged whenever it still costs the optimum.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::actions::Connectivity;
use tql_planner::core::astar;
use tql_planner::core::cell::{CellId, Coord};
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::grid::Grid;
use tql_planner::core::params::LearningParams;
use tql_planner::core::path::Path;
use tql_planner::core::planner::{plan, replan, resolve, Kept, Query, KEEP_TOLERANCE};
use tql_planner::settings::Settings;

/// Width, height, blocked mask, cost values, start, goal, where along the path the robot is,
/// the cells the change flips or re-costs (index, new cost), and the seed.
#[derive(Clone, Debug)]
struct Case {
    width: u32,
    height: u32,
    blocked: Vec<bool>,
    costs: Vec<u8>,
    start: u32,
    goal: u32,
    along: f64,
    flips: Vec<u32>,
    recosts: Vec<(u32, u8)>,
    seed: u64,
}

fn cases() -> impl Strategy<Value = Case> {
    (6u32..40, 6u32..40).prop_flat_map(|(w, h)| {
        let n = (w * h) as usize;
        (
            prop::collection::vec(prop::bool::weighted(0.3), n),
            prop::collection::vec(prop_oneof![3 => Just(0u8), 1 => 1u8..90], n),
            0..n as u32,
            0..n as u32,
            0.0f64..0.9,
            prop::collection::vec(0..n as u32, 0..8),
            prop::collection::vec((0..n as u32, 0u8..90), 0..8),
            any::<u64>(),
        )
            .prop_map(
                move |(blocked, costs, start, goal, along, flips, recosts, seed)| Case {
                    width: w,
                    height: h,
                    blocked,
                    costs,
                    start,
                    goal,
                    along,
                    flips,
                    recosts,
                    seed,
                },
            )
    })
}

fn grid_of(w: u32, h: u32, blocked: Vec<bool>, costs: &[u8]) -> Grid {
    Grid::from_blocked(w, h, blocked, Connectivity::Eight)
        .unwrap()
        .with_costs(costs, 2.0)
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Pins: a converged replan after any change is optimal on the changed map, with the
    /// earlier lifting repair after costs fell (`replan_propagate_lowered` off).
    #[test]
    fn a_converged_replan_after_any_change_costs_the_optimum(case in cases()) {
        let Case { width, height, mut blocked, mut costs, start, goal, along, flips, recosts, seed } = case;
        blocked[start as usize] = false;
        blocked[goal as usize] = false;
        let grid = grid_of(width, height, blocked.clone(), &costs);
        let at = |i: u32| grid.coord(CellId(i));
        let query = Query { start: at(start), goal: at(goal) };
        prop_assume!(start != goal && resolve(&grid, query).is_ok());
        let params = LearningParams { replan_propagate_lowered: false, ..Settings::default().learning };
        let first = plan(&grid, query, &params, &mut ChaCha8Rng::seed_from_u64(seed), &mut Unmonitored).unwrap();
        prop_assume!(first.learning.converged());
        let path = first.learning.path.clone().unwrap();
        let robot = path.cells()[(along * (path.cells().len() - 1) as f64) as usize];
        for &f in &flips {
            if CellId(f) != robot && f != goal {
                blocked[f as usize] = !blocked[f as usize];
            }
        }
        // Clear a 3x3 block around the first flip: an obstacle removed, as in `bench --replan`.
        if let Some(&f) = flips.first() {
            let c = grid.coord(CellId(f));
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(id) = grid.cell(Coord::new(c.x + dx, c.y + dy)) {
                        blocked[id.index()] = false;
                    }
                }
            }
        }
        for &(c, v) in &recosts {
            costs[c as usize] = v;
        }
        let changed = grid_of(width, height, blocked, &costs);
        let q = Query { start: grid.coord(robot), goal: query.goal };
        let Ok((s, g)) = resolve(&changed, q) else { return Ok(()); };
        let change = MapChange::between(&grid, &changed).unwrap();
        let kept = Kept { q_table: first.q_table.clone(), change, previous: Some(path), fresh_work: first.fresh_work, goal_values: None, layer_change: MapChange::default() };
        let again = replan(&changed, q, &params, kept, &mut ChaCha8Rng::seed_from_u64(seed + 1), &mut Unmonitored).unwrap();
        let best = astar::search(&changed, s, g, &mut astar::Scratch::default()).unwrap();
        let p = again.learning.path.as_ref().unwrap();
        p.validate(&changed, s, g).unwrap();
        if again.learning.converged() {
            let cost = p.cost(&changed);
            prop_assert!((cost - best.cost).abs() <= 1e-6 * best.cost.max(1.0),
                "replan cost {} against the optimum {} (repair {:?}), path {:?}", cost, best.cost, again.repair,
                p.cells().iter().map(|c| changed.coord(*c)).collect::<Vec<Coord>>());
        }
    }
}

/// A random update of `blocked` and `costs`: some cells flipped (never `keep`), a 3x3 block
/// cleared around the first, some re-costed, so that costs rise and fall in one update.
fn update(
    grid: &Grid,
    blocked: &mut [bool],
    costs: &mut [u8],
    keep: &[CellId],
    rng: &mut ChaCha8Rng,
) {
    use rand::Rng;
    let n = blocked.len() as u32;
    let flips: Vec<u32> = (0..rng.random_range(0..6))
        .map(|_| rng.random_range(0..n))
        .collect();
    for &f in &flips {
        if !keep.contains(&CellId(f)) {
            blocked[f as usize] = !blocked[f as usize];
        }
    }
    if let Some(&f) = flips.first() {
        let c = grid.coord(CellId(f));
        for dy in -1..=1 {
            for dx in -1..=1 {
                if let Some(id) = grid.cell(Coord::new(c.x + dx, c.y + dy)) {
                    blocked[id.index()] = false;
                }
            }
        }
    }
    for _ in 0..rng.random_range(0..8) {
        costs[rng.random_range(0..n) as usize] = rng.random_range(0..90);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Pins, over a chain of eight mixed updates with the defaults, each replan starting from the
    /// last one's table a few cells on: every converged replan costs the optimum; no replan's
    /// work passes its bound by more than one cell's repair (its backups and raises; one that
    /// does not fall back stays within it); and where the kept path from the robot's cell still costs the
    /// optimum, the replan returns it unchanged.
    #[test]
    fn a_chain_of_mixed_updates_replans_optimally_within_the_bound_and_keeps_optimal_paths(case in cases()) {
        let Case { width, height, mut blocked, mut costs, start, goal, seed, .. } = case;
        blocked[start as usize] = false;
        blocked[goal as usize] = false;
        let mut grid = grid_of(width, height, blocked.clone(), &costs);
        let at = |i: u32| grid.coord(CellId(i));
        let query = Query { start: at(start), goal: at(goal) };
        prop_assume!(start != goal && resolve(&grid, query).is_ok());
        let params = Settings::default().learning;
        let mut current = plan(&grid, query, &params, &mut ChaCha8Rng::seed_from_u64(seed), &mut Unmonitored).unwrap();
        prop_assume!(current.learning.converged());
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        for _ in 0..8 {
            let path = current.learning.path.clone().unwrap();
            let robot = path.cells()[(path.cells().len() - 1).min(2)];
            update(&grid, &mut blocked, &mut costs, &[robot, CellId(goal)], &mut rng);
            let changed = grid_of(width, height, blocked.clone(), &costs);
            let q = Query { start: grid.coord(robot), goal: query.goal };
            let Ok((s, g)) = resolve(&changed, q) else { return Ok(()); };
            let at_robot = path.cells().iter().position(|&c| c == robot).unwrap();
            let suffix = Path::new(path.cells()[at_robot..].to_vec());
            let kept = Kept {
                q_table: current.q_table,
                change: MapChange::between(&grid, &changed).unwrap(),
                previous: current.learning.converged().then_some(path),
                fresh_work: current.fresh_work,
                goal_values: current.goal_values,
                layer_change: MapChange::default(),
            };
            let again = replan(&changed, q, &params, kept, &mut ChaCha8Rng::seed_from_u64(seed + 1), &mut Unmonitored).unwrap();
            let best = astar::search(&changed, s, g, &mut astar::Scratch::default()).unwrap();
            let p = again.learning.path.clone().unwrap();
            p.validate(&changed, s, g).unwrap();
            let repair = again.repair.clone().unwrap();
            prop_assert!(repair.work <= repair.bound.saturating_add(18), "work {} over the bound {}", repair.work, repair.bound);
            if !repair.fell_back {
                prop_assert!(repair.work <= repair.bound, "work {} over the bound {} without falling back", repair.work, repair.bound);
            }
            if again.learning.converged() {
                let cost = p.cost(&changed);
                prop_assert!((cost - best.cost).abs() <= 1e-6 * best.cost.max(1.0),
                    "replan cost {} against the optimum {} (repair {:?})", cost, best.cost, repair);
            }
            let kept_cost = suffix.cost(&changed);
            if kept_cost.is_finite() && kept_cost <= best.cost + KEEP_TOLERANCE * best.cost.max(1.0) {
                prop_assert_eq!(p.cells(), suffix.cells());
            }
            grid = changed;
            current = again;
        }
    }
}

/// Pins that a layer carries across a map gaining its first costs and losing its last ones (a
/// person walking onto a map without costs, then off it): both replans are answered by the
/// kept layer, within a fraction of what building it took, at the optimum. (The layer's cost
/// table once had to equal the map's, and both replans rebuilt it from nothing.)
#[test]
fn a_layer_carries_across_a_map_gaining_its_first_costs_and_losing_its_last() {
    let (w, h) = (60u32, 40u32);
    let n = (w * h) as usize;
    // A wall across the middle with a gap at the bottom: the backward search that builds the
    // layer spreads over the start's side of it.
    let mut blocked = vec![false; n];
    for y in 0..h - 3 {
        blocked[(y * w + 30) as usize] = true;
    }
    let open = grid_of(w, h, blocked.clone(), &vec![0; n]);
    assert!(!open.has_costs());
    let query = Query {
        start: Coord::new(5, 5),
        goal: Coord::new(55, 5),
    };
    let params = Settings::default().learning;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut first = plan(&open, query, &params, &mut rng, &mut Unmonitored).unwrap();
    let built = tql_planner::core::planner::prepare_replans(&open, query, &params, &mut first)
        .expect("the layer is built");
    // A person (a blob of costs) away from the way, in the top left corner.
    let mut costs = vec![0u8; n];
    for y in 30..34 {
        for x in 2..6 {
            costs[(y * w + x) as usize] = 60;
        }
    }
    let costed = grid_of(w, h, blocked.clone(), &costs);
    assert!(costed.has_costs());
    let mut maps = vec![(open.clone(), costed.clone()), (costed, open)];
    let mut current = first;
    for (before, after) in maps.drain(..) {
        let kept = Kept {
            q_table: current.q_table,
            change: MapChange::between(&before, &after).unwrap(),
            previous: current.learning.path.clone(),
            fresh_work: current.fresh_work,
            goal_values: current.goal_values,
            layer_change: MapChange::default(),
        };
        let again = replan(&after, query, &params, kept, &mut rng, &mut Unmonitored).unwrap();
        let repair = again.repair.clone().unwrap();
        assert!(!repair.fell_back, "{repair:?}");
        assert!(again.goal_values.is_some(), "the layer is kept");
        assert!(
            repair.work * 4 < built,
            "repair {} against a build of {built}",
            repair.work
        );
        let (s, g) = resolve(&after, query).unwrap();
        let best = astar::search(&after, s, g, &mut astar::Scratch::default()).unwrap();
        let cost = again.learning.path.as_ref().unwrap().cost(&after);
        assert!(
            (cost - best.cost).abs() <= 1e-6 * best.cost,
            "{cost} against {}",
            best.cost
        );
        current = again;
    }
}
