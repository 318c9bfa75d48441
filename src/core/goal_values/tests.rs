//! The layer against the reference A*: built, repaired both ways, cut short and resumed.

use super::*;
use crate::core::actions::Connectivity;
use crate::core::astar;
use crate::core::cell::Coord;

fn open(w: u32, h: u32) -> Grid {
    Grid::from_blocked(w, h, vec![false; (w * h) as usize], Connectivity::Eight).unwrap()
}

#[test]
fn the_built_layer_gives_the_a_star_cost() {
    let g = open(20, 10);
    let (s, t) = (CellId(0), g.cell(Coord::new(19, 7)).unwrap());
    let (layer, _) = GoalValues::build(&g, t, s).unwrap();
    let best = astar::search(&g, s, t, &mut astar::Scratch::default()).unwrap();
    assert!((layer.cost_to_goal(s) - best.cost).abs() < 1e-6);
    let path = layer.path(&g, s, None).unwrap();
    assert!((path.cost(&g) - best.cost).abs() < 1e-9);
}

/// On open ground every cell between the robot and the goal ties on the first key: the
/// deepest-first order ends the build once the robot's cell is settled, D* Lite's order first
/// settles the whole plateau. Both give the optimum.
#[test]
fn deepest_ties_build_less_of_a_plateau_for_the_same_cost() {
    let g = open(60, 60);
    let (s, t) = (
        g.cell(Coord::new(3, 5)).unwrap(),
        g.cell(Coord::new(55, 41)).unwrap(),
    );
    let best = astar::search(&g, s, t, &mut astar::Scratch::default()).unwrap();
    let (deep, deep_work) = GoalValues::build_with_ties(&g, t, s, ValueTies::Deepest).unwrap();
    let (small, small_work) = GoalValues::build_with_ties(&g, t, s, ValueTies::Smallest).unwrap();
    for layer in [&deep, &small] {
        assert!((layer.cost_to_goal(s) - best.cost).abs() < 1e-6);
        let path = layer.path(&g, s, None).unwrap();
        assert!((path.cost(&g) - best.cost).abs() < 1e-9);
    }
    assert!(
        2 * deep_work.processed < small_work.processed,
        "deepest {} against smallest {}",
        deep_work.processed,
        small_work.processed
    );
}

#[test]
fn a_wall_that_appears_and_goes_is_repaired_both_ways() {
    let g = open(20, 20);
    let (s, t) = (
        g.cell(Coord::new(2, 10)).unwrap(),
        g.cell(Coord::new(17, 10)).unwrap(),
    );
    let (mut layer, _) = GoalValues::build(&g, t, s).unwrap();
    let mut walled = g.clone();
    let wall: Vec<CellId> = (3..17)
        .map(|y| g.cell(Coord::new(10, y)).unwrap())
        .collect();
    for &c in &wall {
        walled.set_blocked(c, true);
    }
    let (path, _) = layer
        .replan(
            &walled,
            s,
            &MapChange::between(&g, &walled).unwrap(),
            u64::MAX,
            None,
        )
        .unwrap();
    let best = astar::search(&walled, s, t, &mut astar::Scratch::default()).unwrap();
    assert!((path.unwrap().cost(&walled) - best.cost).abs() < 1e-9);
    let (path, _) = layer
        .replan(
            &g,
            s,
            &MapChange::between(&walled, &g).unwrap(),
            u64::MAX,
            None,
        )
        .unwrap();
    assert!((path.unwrap().cost(&g) - 15.0).abs() < 1e-9);
}

#[test]
fn a_bounded_replan_stops_and_the_next_one_carries_on() {
    let g = open(30, 30);
    let (s, t) = (CellId(0), g.cell(Coord::new(29, 29)).unwrap());
    let mut layer = GoalValues::new(&g, t, s);
    assert!(layer.replan(&g, s, &MapChange::default(), 5, None).is_err());
    let (path, _) = layer
        .replan(&g, s, &MapChange::default(), u64::MAX, None)
        .unwrap();
    assert!((path.unwrap().cost(&g) - 29.0 * std::f64::consts::SQRT_2).abs() < 1e-9);
}

/// A seeded 40x30 grid with walls and cost values of every size (multiplier `m`).
fn costed(seed: u64, m: f64) -> Grid {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (w, h) = (40u32, 30u32);
    let blocked: Vec<bool> = (0..w * h).map(|_| rng.random_bool(0.15)).collect();
    let values: Vec<u8> = (0..w * h).map(|_| rng.random_range(0..=100)).collect();
    Grid::from_blocked(w, h, blocked, Connectivity::Eight)
        .unwrap()
        .with_costs(&values, m)
        .unwrap()
}

#[test]
fn the_bucketed_completion_gives_the_heaps_values_and_the_values_own_moves() {
    // Multipliers whose dearest move spans a few buckets, and one past the ring (the heap).
    for (seed, m) in [(1, 0.0), (2, 2.0), (3, 40.0), (4, 1e4)] {
        let g = costed(seed, m);
        let goal = (0..g.len() as u32)
            .map(CellId)
            .find(|&c| !g.is_blocked(c))
            .unwrap();
        let mut bucketed = GoalValues::new(&g, goal, goal);
        bucketed.complete(&g);
        let mut heaped = GoalValues::new(&g, goal, goal);
        heaped.g.fill(NONE);
        heaped.g[goal.index()] = 0;
        heaped.settle_from_goal(&g, completion::Heap::default());
        assert_eq!(bucketed.g, heaped.g, "seed {seed}");
        let recorded = bucketed.next.clone();
        bucketed.record_moves(&g);
        assert_eq!(recorded, bucketed.next, "seed {seed}");
        // Every reachable cell's value is the reference A*'s optimum.
        for c in (0..g.len() as u32).map(CellId).filter(|&c| c != goal) {
            let best = astar::search(&g, c, goal, &mut astar::Scratch::default());
            match best {
                Some(b) => assert!((bucketed.cost_to_goal(c) - b.cost).abs() < 1e-6 * b.cost),
                None => assert_eq!(bucketed.g[c.index()], NONE),
            }
        }
    }
}

/// A floor answer that cost the robot's value is kept: a change away from it leaves the record
/// answering the next replan along it (no read of the path), one beside it drops the record,
/// and every replan still costs the A* optimum, the kept path coming back while it is optimal.
#[test]
fn a_floor_answer_is_kept_until_a_cell_beside_it_changes() {
    let g = open(30, 20);
    let (s, t) = (
        g.cell(Coord::new(2, 10)).unwrap(),
        g.cell(Coord::new(27, 10)).unwrap(),
    );
    let mut layer = GoalValues::new(&g, t, s).with_floor(true);
    layer.complete(&g);
    assert!(layer.is_floor());
    let (first, _) = layer
        .replan(&g, s, &MapChange::default(), u64::MAX, None)
        .unwrap();
    let first = first.unwrap();
    // A request without a kept path records nothing; the robot's next replan along it does.
    assert!(layer.verified.is_none());
    let (same, _) = layer
        .replan(&g, s, &MapChange::default(), u64::MAX, Some(first.cells()))
        .unwrap();
    assert_eq!(same.unwrap().cells(), first.cells());
    let robot = first.cells()[3];
    let kept = &first.cells()[3..];
    assert!(layer.verified.as_ref().is_some_and(|r| r.answers(kept)));
    let optimum = |grid: &Grid, from: CellId| {
        astar::search(grid, from, t, &mut astar::Scratch::default())
            .unwrap()
            .cost
    };
    // A cell far from the path turns into an obstacle.
    let mut far = g.clone();
    far.set_blocked(g.cell(Coord::new(15, 1)).unwrap(), true);
    let change = MapChange::between(&g, &far).unwrap();
    let (again, _) = layer
        .replan(&far, robot, &change, u64::MAX, Some(kept))
        .unwrap();
    assert_eq!(again.as_ref().unwrap().cells(), kept);
    assert!(layer.verified.as_ref().is_some_and(|r| r.answers(kept)));
    // A cell beside the path becomes an obstacle: the record no longer answers by itself, the
    // path (straight past it, still the cheapest) is read along and comes back, and is kept.
    let beside = far.cell(Coord::new(15, 11)).unwrap();
    assert!(!kept.contains(&beside));
    let mut near = far.clone();
    near.set_blocked(beside, true);
    let change = MapChange::between(&far, &near).unwrap();
    let robot = kept[2];
    let kept = &kept[2..];
    layer.absorb(&near, robot, &change);
    assert!(!layer.verified.as_ref().is_some_and(|r| r.answers(kept)));
    let (after, _) = layer
        .replan(&near, robot, &MapChange::default(), u64::MAX, Some(kept))
        .unwrap();
    let after = after.unwrap();
    assert_eq!(after.cells(), kept);
    assert!((after.cost(&near) - optimum(&near, robot)).abs() < 1e-6);
    assert!(layer.verified.as_ref().is_some_and(|r| r.answers(kept)));
    // A wall across the kept path: the record is dropped, the replan goes around.
    let mut walled = near.clone();
    for y in 0..19 {
        walled.set_blocked(walled.cell(Coord::new(20, y)).unwrap(), true);
    }
    let change = MapChange::between(&near, &walled).unwrap();
    let kept = after.cells();
    let (around, _) = layer
        .replan(&walled, robot, &change, u64::MAX, Some(kept))
        .unwrap();
    let around = around.unwrap();
    around.validate(&walled, robot, t).unwrap();
    assert!((around.cost(&walled) - optimum(&walled, robot)).abs() < 1e-6);
    assert_ne!(around.cells(), kept);
}
