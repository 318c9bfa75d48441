//! The floor map: the lowest state each cell of the map has had since the cache first saw a
//! map of its shape and costs, the map the cache's floor layers are built on.
//!
//! A floor layer ([`crate::core::goal_values`], `replan_floor_values`) keeps the exact cost to
//! its goal on its floor map, a lower bound of the map as it is. Built on the map of the moment,
//! its floor holds whatever stood there then: people, carts, the inflation around them. Once
//! they walk on, each cell they left is below the floor, and the next request to the goal first
//! lowers the values behind it (a decrease-only pass over the shadow their costs had cast): on
//! the Nav2 depot's costmap with five people, the second request to each goal was the day's
//! p95, 42.6x a fresh A*. Built on the lowest states seen instead, a layer's floor is already
//! where people leave cells: a person in the way only raises costs above it (one comparison a
//! cell), and the request's guided search goes around them.
//!
//! # Interpretations
//!
//! - **Lowest since the map's shape and costs.** A map of another shape, connectivity or cost
//!   factors starts the floor map over from that map. A new map of the same shape only lowers
//!   it (a door opened, an obstacle cleared, `clear_entirely_global_costmap`): a lower floor is
//!   still a lower bound, so the answers stay the optimum; only the guidance weakens where the
//!   floor is below the map for good.
//! - **Correct whatever it holds.** A layer takes in the change from its floor map to the map
//!   it answers on, as after any change: a cell below its floor lowers the values, as before.
//!   The floor map only decides how much of that is left to do.
//! - **Memory:** one map (a byte a cell for blocked, one for the cost, two for the move table),
//!   shared by every goal, and the last map seen (shared with the node).

use crate::core::cell::CellId;
use crate::core::goal_values::GoalValues;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use std::sync::Arc;

/// The lowest state each cell has had, and the last map taken in.
#[derive(Clone, Debug)]
pub struct FloorMap {
    lowest: Arc<Grid>,
    seen: Arc<Grid>,
    /// The cells above their floor on `seen`, sorted: the change from the floor map to the
    /// map seen is taken over these alone, not over the whole map (4.5 million cells on a 5 cm
    /// warehouse, 18 ms a completion).
    above: Vec<u32>,
}

impl FloorMap {
    /// The floor map of a cache that has seen `grid` alone.
    pub fn new(grid: &Arc<Grid>) -> FloorMap {
        FloorMap {
            lowest: Arc::clone(grid),
            seen: Arc::clone(grid),
            above: Vec::new(),
        }
    }

    /// The map each cell's lowest state makes.
    pub fn grid(&self) -> &Arc<Grid> {
        &self.lowest
    }

    /// Takes in `grid`, the map now; `from` is the map before it and the change from that one,
    /// when known (a cell can only go below its floor where it went below the map before).
    pub fn see(&mut self, grid: &Arc<Grid>, from: Option<(&Arc<Grid>, &MapChange)>) {
        if Arc::ptr_eq(grid, &self.seen) {
            return;
        }
        if !self.lowest.states_comparable(grid) {
            *self = FloorMap::new(grid);
            return;
        }
        let computed;
        let change = match from {
            Some((old, change)) if Arc::ptr_eq(old, &self.seen) => change,
            _ => match MapChange::between(&self.seen, grid) {
                Ok(change) => {
                    computed = change;
                    &computed
                }
                Err(_) => {
                    *self = FloorMap::new(grid);
                    return;
                }
            },
        };
        if let Some(lower) = self.lowest.lowest_with(grid, change.lowered()) {
            self.lowest = Arc::new(lower);
        }
        // Only the changed cells can enter or leave the cells above their floor (the floor
        // moves only where a cell went below it, which is a change too).
        let changed = change.cells();
        let mut above = Vec::with_capacity(self.above.len() + changed.len());
        let mut kept = self.above.iter().copied().peekable();
        for c in changed {
            while let Some(a) = kept.next_if(|&a| a < c.0) {
                above.push(a);
            }
            let _ = kept.next_if(|&a| a == c.0);
            if grid.state(c) > self.lowest.state(c) {
                above.push(c.0);
            }
        }
        above.extend(kept);
        self.above = above;
        self.seen = Arc::clone(grid);
    }

    /// The change from the floor map to `grid` when `grid` is the map last seen, over the cells
    /// above their floor; `None` for another map (compare the two whole).
    pub fn change_to(&self, grid: &Grid) -> Option<MapChange> {
        std::ptr::eq(Arc::as_ptr(&self.seen), grid).then(|| {
            MapChange::between_over(&self.lowest, grid, self.above.iter().map(|&c| CellId(c)))
        })
    }

    /// The change from `from` to `to`: over the cells above their floor when `from` is this
    /// floor map's map of lowest states and `to` the map last seen, else the two compared
    /// whole; `None` for grids of other shapes.
    pub fn change_from(&self, from: &Grid, to: &Grid) -> Option<MapChange> {
        let over_above = std::ptr::eq(Arc::as_ptr(&self.lowest), from)
            .then(|| self.change_to(to))
            .flatten();
        over_above.or_else(|| MapChange::between(from, to).ok())
    }

    /// Takes `grid` into `floor` ([`FloorMap::see`]), making it the floor map when there is
    /// none yet.
    pub fn see_into(
        floor: &mut Option<FloorMap>,
        grid: &Arc<Grid>,
        from: Option<(&Arc<Grid>, &MapChange)>,
    ) {
        match floor.as_mut() {
            Some(map) => map.see(grid, from),
            None => *floor = Some(FloorMap::new(grid)),
        }
    }

    /// Completes `layer` for `grid`, the map now, as the cache does
    /// ([`super::ValueCache::adopt`]): a layer to become a floor layer is built on the floor
    /// map, then takes in the change from it to `grid` (rises above the floor, one comparison
    /// a cell); any other layer is completed on `grid`. Returns the cells processed.
    pub fn complete(&self, layer: &mut GoalValues, grid: &Grid) -> u64 {
        let on_floor = layer.floor_requested() && !layer.is_floor();
        if !on_floor || !self.lowest.states_comparable(grid) {
            return layer.complete(grid);
        }
        let processed = layer.complete(&self.lowest);
        if !std::ptr::eq(Arc::as_ptr(&self.lowest), grid) {
            if let Some(change) = self.change_from(&self.lowest, grid) {
                let at = layer.robot();
                layer.absorb(grid, at, &change);
            }
        }
        processed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;

    fn grid(blocked: &[bool], costs: &[u8]) -> Arc<Grid> {
        let g = Grid::from_blocked(4, 1, blocked.to_vec(), Connectivity::Eight).unwrap();
        Arc::new(g.with_costs(costs, 2.0).unwrap())
    }

    fn state(g: &Grid, i: u32) -> (bool, u8) {
        (g.is_blocked(CellId(i)), g.cost_value(CellId(i)))
    }

    /// Each cell keeps the lowest state it has had, whether the change comes with the map or
    /// must be found, and a map of other costs starts the floor over.
    #[test]
    fn each_cell_keeps_its_lowest_state_and_other_costs_start_over() {
        let first = grid(&[true, false, false, false], &[0, 50, 10, 1]);
        let mut floor = FloorMap::new(&first);
        // Cell 0 freed at 30, cell 1 down to 20, cell 2 up to 90, cell 3 blocked.
        let second = grid(&[false, false, false, true], &[30, 20, 90, 1]);
        let change = MapChange::between(&first, &second).unwrap();
        floor.see(&second, Some((&first, &change)));
        let lowest = Arc::clone(floor.grid());
        assert_eq!(state(&lowest, 0), (false, 30));
        assert_eq!(state(&lowest, 1), (false, 20));
        assert_eq!(state(&lowest, 2), (false, 10));
        assert_eq!(state(&lowest, 3), (false, 1));
        // Above the floor on the map seen: cell 2 (90 over 10) and cell 3 (blocked over free).
        assert_eq!(
            floor.change_to(&second),
            Some(MapChange::between(&lowest, &second).unwrap())
        );
        // Back up everywhere: nothing lower, the same floor map.
        let third = grid(&[true, false, false, true], &[0, 60, 90, 1]);
        floor.see(&third, None);
        assert!(Arc::ptr_eq(floor.grid(), &lowest));
        assert_eq!(
            floor.change_to(&third),
            Some(MapChange::between(&lowest, &third).unwrap())
        );
        assert_eq!(floor.change_to(&second), None);
        // Found without the change: cell 1 down to 5.
        let fourth = grid(&[true, false, false, true], &[0, 5, 90, 1]);
        floor.see(&fourth, None);
        assert_eq!(state(floor.grid(), 1), (false, 5));
        assert_eq!(state(floor.grid(), 0), (false, 30));
        assert_eq!(
            floor.change_to(&fourth),
            Some(MapChange::between(floor.grid(), &fourth).unwrap())
        );
        // Other cost factors: the floor map is that map.
        let other = Arc::new(Grid::from_blocked(4, 1, vec![true; 4], Connectivity::Eight).unwrap());
        floor.see(&other, None);
        assert!(Arc::ptr_eq(floor.grid(), &other));
    }
}
