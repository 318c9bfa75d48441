//! The goal-value cache (`core::value_cache`) as a planner uses it: requests from random starts
//! to a few goals, the map changing between them both ways (costs raised and lowered, cells
//! blocked and freed), entries completed or not between requests, changes recorded for the next
//! request or taken into the entries as they come, with the value layer or with the kept
//! table's repair. Every request to a cached goal costs the tuned A*'s optimum on the map of the moment,
//! and the cache keeps to its budget without dropping the goal in use.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use tql_planner::core::actions::Connectivity;
use tql_planner::core::astar;
use tql_planner::core::cell::{CellId, Coord};
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::grid::Grid;
use tql_planner::core::planner::{self, Query, KEEP_TOLERANCE};
use tql_planner::core::value_cache::{CachedGoal, ValueCache};
use tql_planner::settings::Settings;

fn grid_of(w: u32, h: u32, blocked: &[bool], costs: &[u8]) -> Grid {
    let g = Grid::from_blocked(w, h, blocked.to_vec(), Connectivity::Eight).unwrap();
    g.with_costs(costs, 2.0).unwrap()
}

/// `grid` with a few cells flipped and a few costs moved either way, `keep` left free.
fn changed(
    w: u32,
    h: u32,
    blocked: &mut [bool],
    costs: &mut [u8],
    keep: &[CellId],
    rng: &mut impl Rng,
) -> Grid {
    let n = blocked.len();
    for _ in 0..rng.random_range(1..12) {
        let c = rng.random_range(0..n);
        if rng.random_bool(0.4) {
            blocked[c] = !blocked[c];
        } else {
            costs[c] = rng.random_range(0..99);
        }
    }
    for k in keep {
        blocked[k.index()] = false;
    }
    grid_of(w, h, blocked, costs)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Requests to cached goals from any start, across mixed map changes, cost the optimum.
    #[test]
    fn a_cached_goal_answers_any_start_optimally_after_any_change(
        w in 6u32..40, h in 6u32..40, seed in any::<u64>(), complete in any::<bool>(),
        layer in any::<bool>(), compacting in any::<bool>(), floor in 0u8..3,
        take_in in any::<bool>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = (w * h) as usize;
        let mut blocked: Vec<bool> = (0..n).map(|_| rng.random_bool(0.2)).collect();
        let mut costs: Vec<u8> =
            (0..n).map(|_| if rng.random_bool(0.6) { 0 } else { rng.random_range(1..99) }).collect();
        let goals: Vec<CellId> = (0..3).map(|_| CellId(rng.random_range(0..n as u32))).collect();
        for g in &goals {
            blocked[g.index()] = false;
        }
        let mut grid = Arc::new(grid_of(w, h, &blocked, &costs));
        // With the value layer, or with the kept table's repair alone (`replan_goal_values`
        // off): both take the net change since the entry's plan from the recorded states.
        let mut settings = Settings { value_cache_complete: complete && layer, ..Settings::default() };
        settings.learning.replan_goal_values = layer;
        settings.learning.replan_floor_values = floor > 0;
        let learning = &settings.learning;
        let mut cache = ValueCache::new(settings.value_cache_bytes as usize);
        // Floor layers (`replan_floor_values`) built on the map of the moment (1) or on the
        // lowest state each cell has had (2, `value_cache_floor_map`, the default), or none (0).
        cache.set_floor_values(floor > 0 && layer);
        cache.set_floor_map(floor == 2);
        // Changes taken into the entries up to date with their map as they come
        // (`value_cache_take_in`, the default), or all recorded for the next request.
        cache.set_take_in(take_in.then_some(learning.r_b));
        let mut scratch = astar::Scratch::default();
        let mut answered = 0;
        for step in 0..16 {
            if step % 3 == 2 {
                let next = Arc::new(changed(w, h, &mut blocked, &mut costs, &goals, &mut rng));
                let change = MapChange::between(&grid, &next).unwrap();
                cache.absorb(&next, Some((&grid, &change)));
                grid = next;
                // A completion on this map, which the next changes may take back: the layer
                // is then ahead of its entry's plan.
                if complete && rng.random_bool(0.5) {
                    cache.complete(grid.coord(goals[rng.random_range(0..goals.len())]));
                }
            }
            let goal = goals[rng.random_range(0..goals.len())];
            let start = CellId(rng.random_range(0..n as u32));
            if grid.is_blocked(start) || !grid.connected(start, goal) || start == goal {
                continue;
            }
            let query = Query { start: grid.coord(start), goal: grid.coord(goal) };
            let was_cached = cache.contains(query.goal);
            let kept = cache.take(query.goal).map(|e| e.into_kept(&grid).unwrap());
            let mut plan_rng = ChaCha8Rng::seed_from_u64(step);
            let plan = match kept {
                Some(k) => planner::replan(&grid, query, learning, k, &mut plan_rng, &mut Unmonitored),
                None => planner::plan(&grid, query, learning, &mut plan_rng, &mut Unmonitored),
            }
            .unwrap();
            let cost = plan.learning.path.as_ref().unwrap().cost(&grid);
            let best = astar::search(&grid, start, goal, &mut scratch).unwrap().cost;
            prop_assert!(
                (cost - best).abs() <= KEEP_TOLERANCE * best.max(1.0),
                "step {step}: cost {cost} against the optimum {best} (cached {was_cached})"
            );
            answered += usize::from(was_cached);
            cache.put(CachedGoal::of_plan(Arc::clone(&grid), query.goal, plan));
            if complete {
                cache.complete(query.goal);
            }
            // A goal compacted to its recorded moves, as the budget does to the least used:
            // later requests read it on this map, or build it again once the map changed.
            if compacting && rng.random_bool(0.5) {
                let coord = grid.coord(goals[rng.random_range(0..goals.len())]);
                if let Some(mut e) = cache.take(coord) {
                    e.compact();
                    cache.put(e);
                }
            }
        }
        prop_assert!(answered <= 16);
    }
}

/// A completed layer holds every cell's cost to the goal: the tuned A*'s from each free cell.
#[test]
fn a_completed_entry_holds_the_optimum_from_every_cell() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (w, h) = (30u32, 24u32);
    let n = (w * h) as usize;
    let blocked: Vec<bool> = (0..n).map(|_| rng.random_bool(0.2)).collect();
    let costs: Vec<u8> = (0..n).map(|_| rng.random_range(0..60)).collect();
    let mut blocked = blocked;
    blocked[0] = false;
    let grid = Arc::new(grid_of(w, h, &blocked, &costs));
    let goal = CellId(0);
    let settings = Settings::default();
    let start = (1..n as u32)
        .map(CellId)
        .find(|&c| grid.connected(c, goal))
        .unwrap();
    let query = Query {
        start: grid.coord(start),
        goal: grid.coord(goal),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let plan = planner::plan(&grid, query, &settings.learning, &mut rng, &mut Unmonitored).unwrap();
    let mut entry = CachedGoal::of_plan(Arc::clone(&grid), query.goal, plan);
    assert!(entry.complete() > 0);
    let layer = entry.goal_values.as_ref().unwrap();
    assert!(layer.is_complete());
    let mut scratch = astar::Scratch::default();
    for c in (0..n as u32).map(CellId) {
        match astar::search(&grid, c, goal, &mut scratch) {
            Some(f) => assert!((layer.cost_to_goal(c) - f.cost).abs() < 1e-6, "cell {c:?}"),
            None => assert!(layer.cost_to_goal(c).is_infinite() || c == goal),
        }
    }
    // Completing again has nothing left to do.
    assert_eq!(entry.complete(), 0);
}

/// Real plans weigh what they hold; past the budget the least recently used goal is first
/// compacted to its recorded moves, then dropped, and never the one taken out to plan with.
#[test]
fn the_budget_compacts_then_drops_the_least_recently_used_goal_and_keeps_the_one_in_use() {
    let grid = Arc::new(grid_of(40, 40, &vec![false; 1600], &vec![0; 1600]));
    let settings = Settings::default();
    let entry = |goal: Coord| {
        let query = Query {
            start: Coord::new(0, 0),
            goal,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let plan =
            planner::plan(&grid, query, &settings.learning, &mut rng, &mut Unmonitored).unwrap();
        let mut e = CachedGoal::of_plan(Arc::clone(&grid), goal, plan);
        e.complete();
        e
    };
    let (a, b, c) = (Coord::new(39, 39), Coord::new(39, 0), Coord::new(0, 39));
    let (ea, eb, ec) = (entry(a), entry(b), entry(c));
    let (eb_bytes, ec_bytes) = (eb.bytes(), ec.bytes());
    assert!(
        ea.bytes() > 40 * 40 * 16,
        "an entry holds at least its layer"
    );
    // Room for a and c, not for all three.
    let budget = ea.bytes() + ec.bytes() + eb.bytes().min(ea.bytes()).min(ec.bytes()) / 2;
    let mut cache = ValueCache::new(budget);
    cache.put(ea);
    cache.put(eb);
    let in_use = cache.take(a).unwrap();
    cache.put(ec);
    assert!(cache.contains(b) && cache.contains(c));
    let (a_bytes, c_bytes) = (in_use.bytes(), ec_bytes);
    assert_eq!(
        cache.put(in_use),
        0,
        "b, the least recently used, is compacted"
    );
    assert!(cache.contains(a) && cache.contains(c) && cache.contains(b));
    assert!(cache.bytes() <= cache.budget());
    let b_compact = cache.bytes() - a_bytes - c_bytes;
    assert!(
        b_compact < eb_bytes / 2,
        "a compacted goal keeps its table and a byte a cell: {b_compact} against {eb_bytes}"
    );
    // A budget with room for a alone: the others go, least recently used first, and a, the
    // most recent, stays whole.
    cache.set_budget(a_bytes + 1);
    assert!(cache.contains(a) && !cache.contains(c) && !cache.contains(b));
    assert!(cache.bytes() <= cache.budget());
    let a_entry = cache.take(a).unwrap();
    assert!(!a_entry.goal_values.as_ref().unwrap().is_compact());
}

/// A compacted goal answers every start on its map with the optimum, read off its recorded
/// moves (no search: no cell processed), and after the map changes it is built again and still
/// answers with the optimum.
#[test]
fn a_compacted_goal_answers_on_its_map_and_is_rebuilt_after_a_change() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (w, h) = (30u32, 24u32);
    let n = (w * h) as usize;
    let mut blocked: Vec<bool> = (0..n).map(|_| rng.random_bool(0.2)).collect();
    let mut costs: Vec<u8> = (0..n).map(|_| rng.random_range(0..60)).collect();
    let goal = CellId(5 * w + 7);
    blocked[goal.index()] = false;
    let grid = Arc::new(grid_of(w, h, &blocked, &costs));
    let settings = Settings::default();
    let first = (0..n as u32)
        .map(CellId)
        .find(|&c| c != goal && grid.connected(c, goal))
        .unwrap();
    let query = |start: CellId, grid: &Grid| Query {
        start: grid.coord(start),
        goal: grid.coord(goal),
    };
    let mut plan_rng = ChaCha8Rng::seed_from_u64(1);
    let plan = planner::plan(
        &grid,
        query(first, &grid),
        &settings.learning,
        &mut plan_rng,
        &mut Unmonitored,
    )
    .unwrap();
    let mut entry = CachedGoal::of_plan(Arc::clone(&grid), grid.coord(goal), plan);
    entry.complete();
    let layer_bytes = |e: &CachedGoal| e.goal_values.as_ref().unwrap().bytes();
    assert!(layer_bytes(&entry) >= 17 * n);
    assert!(entry.compact());
    assert!(entry.goal_values.as_ref().unwrap().is_compact());
    assert!(
        layer_bytes(&entry) < n + 512,
        "a byte a cell: {}",
        layer_bytes(&entry)
    );
    let mut scratch = astar::Scratch::default();
    let starts: Vec<CellId> = (0..n as u32)
        .map(CellId)
        .filter(|&c| c != goal && grid.connected(c, goal))
        .step_by(7)
        .collect();
    for &start in &starts {
        let kept = entry.clone().into_kept(&grid).unwrap();
        let plan = planner::replan(
            &grid,
            query(start, &grid),
            &settings.learning,
            kept,
            &mut plan_rng,
            &mut Unmonitored,
        )
        .unwrap();
        let cost = plan.learning.path.as_ref().unwrap().cost(&grid);
        let best = astar::search(&grid, start, goal, &mut scratch)
            .unwrap()
            .cost;
        assert!(
            (cost - best).abs() <= KEEP_TOLERANCE * best.max(1.0),
            "{start:?}"
        );
        let repair = plan.repair.as_ref().unwrap();
        assert!(
            !repair.fell_back && repair.work == 0,
            "{start:?}: {repair:?}"
        );
        assert!(plan.goal_values.as_ref().unwrap().is_compact());
    }
    // The map changes: the compacted moves no longer answer; the layer is built again.
    let keep = [goal];
    let next = Arc::new(changed(w, h, &mut blocked, &mut costs, &keep, &mut rng));
    entry.absorb(&next).unwrap();
    assert!(
        !entry.compact(),
        "an entry whose map changed is not compacted"
    );
    for &start in starts.iter().filter(|&&s| next.connected(s, goal)) {
        let kept = entry.clone().into_kept(&next).unwrap();
        let plan = planner::replan(
            &next,
            query(start, &next),
            &settings.learning,
            kept,
            &mut plan_rng,
            &mut Unmonitored,
        )
        .unwrap();
        let cost = plan.learning.path.as_ref().unwrap().cost(&next);
        let best = astar::search(&next, start, goal, &mut scratch)
            .unwrap()
            .cost;
        assert!(
            (cost - best).abs() <= KEEP_TOLERANCE * best.max(1.0),
            "{start:?}"
        );
        assert!(!plan.goal_values.as_ref().unwrap().is_compact());
    }
    // Completed again on the new map (a whole layer, not the compact one).
    assert!(entry.complete() > 0);
    assert!(entry.goal_values.as_ref().unwrap().is_complete());
}

/// A layer completed on a map that then changes back: the cell that differed at the completion
/// but is as it was at the entry's plan by the next request still reaches the layer. Here a
/// shortcut through a wall is open at the plan, closed while the layer is completed, and open
/// again at the request, which starts off the plan's path (so that path cannot come back): the
/// layer alone kept the shortcut closed and answered 10.66 against the optimum 7.83.
#[test]
fn a_completion_on_a_passing_map_does_not_outlive_it() {
    let (w, h) = (9u32, 5u32);
    let at = |x: u32, y: u32| (y * w + x) as usize;
    let mut wall = vec![false; (w * h) as usize];
    for y in 0..4 {
        wall[at(4, y)] = true;
    }
    let mut open = wall.clone();
    open[at(4, 2)] = false;
    // The entry's plan and the request see the shortcut open; the completion, closed.
    let planned = Arc::new(grid_of(w, h, &open, &vec![0; wall.len()]));
    let completed = Arc::new(grid_of(w, h, &wall, &vec![0; wall.len()]));
    let asked = Arc::new(grid_of(w, h, &open, &vec![0; wall.len()]));
    let settings = Settings {
        value_cache_complete: true,
        ..Settings::default()
    };
    let query = Query {
        start: Coord::new(0, 2),
        goal: Coord::new(8, 2),
    };
    let mut cache = ValueCache::new(settings.value_cache_bytes as usize);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let plan = planner::plan(
        &planned,
        query,
        &settings.learning,
        &mut rng,
        &mut Unmonitored,
    )
    .unwrap();
    cache.put(CachedGoal::of_plan(Arc::clone(&planned), query.goal, plan));
    let change = MapChange::between(&planned, &completed).unwrap();
    cache.absorb(&completed, Some((&planned, &change)));
    cache.complete(query.goal);
    let change = MapChange::between(&completed, &asked).unwrap();
    cache.absorb(&asked, Some((&completed, &change)));
    // From a start off the first plan's path, so that its path cannot come back.
    let query = Query {
        start: Coord::new(1, 0),
        ..query
    };
    let kept = cache.take(query.goal).unwrap().into_kept(&asked).unwrap();
    let plan = planner::replan(
        &asked,
        query,
        &settings.learning,
        kept,
        &mut rng,
        &mut Unmonitored,
    )
    .unwrap();
    let cost = plan.learning.path.as_ref().unwrap().cost(&asked);
    let (s, g) = planner::resolve(&asked, query).unwrap();
    let best = astar::search(&asked, s, g, &mut astar::Scratch::default())
        .unwrap()
        .cost;
    assert!(
        (cost - best).abs() <= KEEP_TOLERANCE * best,
        "cost {cost} against the optimum {best}"
    );
}

/// A cached goal that heard of more changes than a fresh plan to it would cost to take in (a
/// costmap's people, a goal not asked for a while) plans afresh instead, says so, still costs
/// the optimum, and leaves the stale layer behind.
#[test]
fn a_layer_with_more_changes_to_take_in_than_a_fresh_plan_costs_is_dropped() {
    let (w, h) = (60u32, 60u32);
    let n = (w * h) as usize;
    let blocked = vec![false; n];
    // One costed cell, so that both maps have the same cost factors (a map of no costs at all
    // has none, and a layer of it fits no costed map).
    let mut costs = vec![0u8; n];
    costs[n - 1] = 1;
    let grid = Arc::new(grid_of(w, h, &blocked, &costs));
    let settings = Settings::default();
    let goal = Coord::new(5, 5);
    let query = |start: Coord| Query { start, goal };
    let mut plan_rng = ChaCha8Rng::seed_from_u64(1);
    let plan = planner::plan(
        &grid,
        query(Coord::new(9, 9)),
        &settings.learning,
        &mut plan_rng,
        &mut Unmonitored,
    )
    .unwrap();
    let mut entry = CachedGoal::of_plan(Arc::clone(&grid), goal, plan);
    entry.complete();
    // Costs rise over most of the map, far from the short query below.
    for (i, c) in costs.iter_mut().enumerate() {
        if i as u32 % w > 20 || i as u32 / w > 20 {
            *c = 40;
        }
    }
    let next = Arc::new(grid_of(w, h, &blocked, &costs));
    entry.absorb(&next).unwrap();
    let start = Coord::new(8, 6);
    let plan = planner::replan(
        &next,
        query(start),
        &settings.learning,
        entry.into_kept(&next).unwrap(),
        &mut plan_rng,
        &mut Unmonitored,
    )
    .unwrap();
    let repair = plan.repair.as_ref().unwrap();
    assert!(repair.fell_back, "{repair:?}");
    assert!(plan.goal_values.is_none(), "the stale layer is not kept");
    let (s, g) = planner::resolve(&next, query(start)).unwrap();
    let best = astar::search(&next, s, g, &mut astar::Scratch::default()).unwrap();
    let cost = plan.learning.path.as_ref().unwrap().cost(&next);
    assert!((cost - best.cost).abs() <= KEEP_TOLERANCE * best.cost.max(1.0));
}

/// Two requests to one goal at once: the second finds the goal taken and plans afresh. Put back
/// after the first, its entry keeps the first's layer completed for the same map, so the goal
/// is not completed again.
#[test]
fn an_entry_put_over_a_completed_one_on_the_same_map_keeps_its_layer() {
    let grid = Arc::new(grid_of(30, 30, &vec![false; 900], &vec![0; 900]));
    let settings = Settings::default();
    let goal = Coord::new(25, 25);
    let plan_from = |start: Coord| {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let q = Query { start, goal };
        planner::plan(&grid, q, &settings.learning, &mut rng, &mut Unmonitored).unwrap()
    };
    let mut cache = ValueCache::new(settings.value_cache_bytes as usize);
    let first = CachedGoal::of_plan(Arc::clone(&grid), goal, plan_from(Coord::new(0, 0)));
    cache.put(first);
    assert!(cache.complete(goal).unwrap() > 0);
    // The second request, planned afresh while the first held the entry, put back last.
    cache.put(CachedGoal::of_plan(
        Arc::clone(&grid),
        goal,
        plan_from(Coord::new(0, 29)),
    ));
    assert_eq!(
        cache.complete(goal),
        Some(0),
        "the completed layer was kept"
    );
    let entry = cache.take(goal).unwrap();
    assert!(entry.goal_values.as_ref().unwrap().is_complete());
}
