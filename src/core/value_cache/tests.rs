//! The cache's budget and count, entry by entry.

use super::*;
use crate::core::actions::Connectivity;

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
    }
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
