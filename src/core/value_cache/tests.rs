//! The cache's budget and count, entry by entry.

use super::*;
use crate::core::actions::Connectivity;
use crate::core::goal_values::GoalValues;
use crate::core::grid::Grid;
use crate::core::qtable::QTable;

fn entry(grid: &Arc<Grid>, goal: Coord) -> CachedGoal {
    CachedGoal {
        grid: Arc::clone(grid),
        goal,
        q_table: QTable::new(grid.len(), 8),
        path: None,
        fresh_work: None,
        goal_values: None,
        before: Vec::new(),
        layer_before: Vec::new(),
        layer_ahead: false,
        taken_in: TakenIn::default(),
    }
}

/// With `value_cache_take_in`, an entry whose floor layer is complete for its map takes a change
/// in when it comes (its map moves on, nothing is recorded, the change is counted for the
/// request's log); an entry without one records the change for its next request.
#[test]
fn a_change_is_taken_into_an_up_to_date_floor_entry_and_recorded_in_any_other() {
    let open = Arc::new(Grid::from_blocked(8, 8, vec![false; 64], Connectivity::Eight).unwrap());
    let mut blocked = vec![false; 64];
    blocked[3 * 8 + 3] = true;
    let walled = Arc::new(Grid::from_blocked(8, 8, blocked, Connectivity::Eight).unwrap());
    let goal = Coord::new(7, 7);
    let mut floor = entry(&open, goal);
    let cell = open.cell(goal).unwrap();
    let mut layer = GoalValues::new(&open, cell, cell).with_floor(true);
    layer.complete(&open);
    assert!(layer.is_floor());
    floor.goal_values = Some(layer);
    let mut cache = ValueCache::new(usize::MAX);
    cache.set_take_in(Some(-1.0));
    cache.put(floor);
    cache.put(entry(&open, Coord::new(0, 7)));
    let change = MapChange::between(&open, &walled).unwrap();
    cache.absorb(&walled, Some((&open, &change)));
    let taken = cache.take(goal).unwrap();
    assert!(Arc::ptr_eq(&taken.grid, &walled) && taken.before.is_empty());
    assert_eq!(
        taken.taken_in(),
        TakenIn {
            changes: 1,
            new_obstacles: 1,
            lowered: 0
        }
    );
    let kept = taken.into_kept(&walled).unwrap();
    assert!(kept.change.is_empty());
    let other = cache.take(Coord::new(0, 7)).unwrap();
    assert_eq!(other.taken_in(), TakenIn::default());
    assert_eq!(other.before.len(), 1);
    assert_eq!(
        other
            .into_kept(&walled)
            .unwrap()
            .change
            .new_obstacles()
            .len(),
        1
    );
}

#[test]
fn the_least_recently_used_goal_goes_first_and_a_taken_one_is_never_dropped() {
    let grid = Arc::new(Grid::from_blocked(8, 8, vec![false; 64], Connectivity::Eight).unwrap());
    let one = entry(&grid, Coord::new(0, 0)).bytes();
    let mut cache = ValueCache::new(2 * one);
    cache.put(entry(&grid, Coord::new(0, 0)));
    cache.put(entry(&grid, Coord::new(1, 0)));
    let in_use = cache.take(Coord::new(0, 0)).unwrap();
    assert_eq!(cache.put(entry(&grid, Coord::new(2, 0))), 0);
    assert_eq!(cache.put(entry(&grid, Coord::new(3, 0))), 1);
    assert!(!cache.contains(Coord::new(1, 0)));
    // The taken goal comes back as the most recent; the oldest of the others goes.
    assert_eq!(cache.put(in_use), 1);
    assert!(cache.contains(Coord::new(0, 0)) && cache.contains(Coord::new(3, 0)));
    assert!(cache.bytes() <= cache.budget());
    assert_eq!(cache.dropped(), 2);
    // Past the most goals the least recently used goes too, whatever the bytes.
    cache.set_budget(usize::MAX);
    cache.put(entry(&grid, Coord::new(4, 0)));
    cache.set_max_goals(2);
    assert_eq!(cache.len(), 2);
    assert!(cache.contains(Coord::new(0, 0)) && cache.contains(Coord::new(4, 0)));
    assert_eq!(cache.dropped(), 3);
    // With no budget the last goal alone stays.
    cache.set_budget(0);
    assert_eq!(cache.len(), 1);
    assert!(cache.contains(Coord::new(4, 0)));
}
