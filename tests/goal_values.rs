//! The goal-rooted value layer (`core::goal_values`, D* Lite) against the tuned A* on random
//! costed grids: over chains of updates that raise and lower costs and flip cells both ways in
//! one update (maps that gain their first costs or lose their last ones among them), with the robot moving along its path and replans cut short by small work
//! bounds, every answered replan costs the optimum on the changed map, under either order of
//! the queue's ties; and the same of a floor layer (`replan_floor_values`), whose replans are
//! forward searches its floor values guide.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tql_planner::core::actions::Connectivity;
use tql_planner::core::astar;
use tql_planner::core::cell::CellId;
use tql_planner::core::goal_values::{GoalValues, ValueTies};
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::grid::Grid;

fn grid_of(w: u32, h: u32, blocked: &[bool], costs: &[u8]) -> Grid {
    let g = Grid::from_blocked(w, h, blocked.to_vec(), Connectivity::Eight).unwrap();
    g.with_costs(costs, 3.0).unwrap()
}

/// A random map (a quarter of its cells blocked, costs on some; 30% of maps start without
/// costs, read under the uniform table, so that later updates bring the first ones), its goal
/// and start free.
fn random_map(rng: &mut ChaCha8Rng, (w, h): (u32, u32)) -> (Vec<bool>, Vec<u8>, CellId, CellId) {
    let n = (w * h) as usize;
    let mut blocked: Vec<bool> = (0..n).map(|_| rng.random_bool(0.25)).collect();
    let start_uniform = rng.random_bool(0.3);
    let costs: Vec<u8> = (0..n)
        .map(|_| {
            if start_uniform || rng.random_bool(0.6) {
                0
            } else {
                rng.random_range(1..99)
            }
        })
        .collect();
    let goal = CellId(rng.random_range(0..n as u32));
    let start = CellId(rng.random_range(0..n as u32));
    blocked[goal.index()] = false;
    blocked[start.index()] = false;
    (blocked, costs, goal, start)
}

/// A mixed update of the map: fewer than `most` cells flip and fewer than `most` re-cost (with
/// more than 3, a quarter of the time every cost goes instead), never the robot's or the
/// goal's cell. Returns the new grid. With a few cells, most updates miss the path.
fn mixed_update(
    rng: &mut ChaCha8Rng,
    (w, h): (u32, u32),
    blocked: &mut [bool],
    costs: &mut [u8],
    keep: [CellId; 2],
    most: u32,
) -> Grid {
    let n = blocked.len();
    for _ in 0..rng.random_range(0..most) {
        let c = rng.random_range(0..n);
        if keep.iter().all(|k| k.index() != c) {
            blocked[c] = !blocked[c];
        }
    }
    if most > 3 && rng.random_bool(0.25) {
        costs.fill(0);
    } else {
        for _ in 0..rng.random_range(0..most) {
            let c = rng.random_range(0..n);
            costs[c] = if rng.random_bool(0.5) {
                0
            } else {
                rng.random_range(1..99)
            };
        }
    }
    grid_of(w, h, blocked, costs)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Every answered replan of a chain costs the optimum; a cut-short one is answered later.
    #[test]
    fn a_chain_of_mixed_updates_keeps_the_values_exact(
        w in 5u32..60, h in 5u32..60, seed in any::<u64>(), bound in prop_oneof![Just(u64::MAX), 1u64..40],
        ties in prop_oneof![Just(ValueTies::Deepest), Just(ValueTies::Smallest)],
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut blocked, mut costs, goal, mut start) = random_map(&mut rng, (w, h));
        let mut grid = grid_of(w, h, &blocked, &costs);
        let mut layer = GoalValues::with_ties(&grid, goal, start, ties);
        let mut scratch = astar::Scratch::default();
        let mut change = MapChange::default();
        for _ in 0..12 {
            let best = astar::search(&grid, start, goal, &mut scratch);
            // A replan cut short by its bound answers nothing; the next one carries on.
            if let Ok((path, _)) = layer.replan(&grid, start, &change, bound, None) {
                match (&path, &best) {
                    (Some(p), Some(b)) => {
                        p.validate(&grid, start, goal).unwrap();
                        let c = p.cost(&grid);
                        prop_assert!((c - b.cost).abs() <= 1e-6 * b.cost.max(1.0), "cost {} against {}", c, b.cost);
                    }
                    (None, None) => {}
                    _ => prop_assert!(false, "path {:?} against A* {:?}", path.is_some(), best.is_some()),
                }
                if let Some(p) = path {
                    start = p.cells()[(p.cells().len() - 1).min(rng.random_range(0..12))];
                }
            }
            let next = mixed_update(&mut rng, (w, h), &mut blocked, &mut costs, [start, goal], 120);
            change = MapChange::between(&grid, &next).unwrap();
            grid = next;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// A floor layer (`replan_floor_values`) over chains of mixed updates: every replan, the
    /// forward search its floor values guide, costs the optimum on the changed map, finds no
    /// path exactly when A* finds none, and returns the kept path unchanged when it still costs
    /// the optimum; a change taken in ahead of the replan (as the node does when it arrives)
    /// and again in the replan is taken once.
    #[test]
    fn a_floor_layer_answers_every_replan_at_the_optimum(
        w in 5u32..60, h in 5u32..60, seed in any::<u64>(),
        ties in prop_oneof![Just(ValueTies::Deepest), Just(ValueTies::Smallest)],
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut blocked, mut costs, goal, mut start) = random_map(&mut rng, (w, h));
        let mut grid = grid_of(w, h, &blocked, &costs);
        let mut layer = GoalValues::with_ties(&grid, goal, start, ties).with_floor(true);
        layer.complete(&grid);
        prop_assert!(layer.is_floor());
        let mut scratch = astar::Scratch::default();
        let mut change = MapChange::default();
        let mut kept: Option<Vec<CellId>> = None;
        for _ in 0..12 {
            if rng.random_bool(0.3) {
                layer.absorb(&grid, start, &change);
            }
            let best = astar::search(&grid, start, goal, &mut scratch);
            let prefer = kept.as_deref().and_then(|k| Some(&k[k.iter().position(|&c| c == start)?..]));
            let Ok((path, _)) = layer.replan(&grid, start, &change, u64::MAX, prefer) else {
                prop_assert!(false, "a floor layer's replan is not bounded");
                unreachable!()
            };
            match (&path, &best) {
                (Some(p), Some(b)) => {
                    p.validate(&grid, start, goal).unwrap();
                    let c = p.cost(&grid);
                    prop_assert!((c - b.cost).abs() <= 1e-6 * b.cost.max(1.0), "cost {} against {}", c, b.cost);
                    if let Some(k) = prefer {
                        let kc = tql_planner::core::path::Path::new(k.to_vec()).cost(&grid);
                        if k.last() == Some(&goal) && (kc - b.cost).abs() <= 1e-9 * b.cost.max(1.0) {
                            prop_assert_eq!(p.cells(), k, "an optimal kept path comes back unchanged");
                        }
                    }
                }
                (None, None) => {}
                _ => prop_assert!(false, "path {:?} against A* {:?}", path.is_some(), best.is_some()),
            }
            if let Some(p) = path {
                kept = Some(p.cells().to_vec());
                start = p.cells()[(p.cells().len() - 1).min(rng.random_range(0..12))];
            }
            // A third of the updates change a cell or two, mostly away from the path: the
            // layer's record of its last answer (nothing near it changed) answers those.
            let most = if rng.random_bool(0.33) { 3 } else { 120 };
            let next =
                mixed_update(&mut rng, (w, h), &mut blocked, &mut costs, [start, goal], most);
            change = MapChange::between(&grid, &next).unwrap();
            grid = next;
        }
    }
}
