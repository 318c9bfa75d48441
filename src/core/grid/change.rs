//! What changed between two grids of one shape: the cells whose moves became dearer (new
//! obstacles, higher costs) and those whose moves became cheaper (removed obstacles, lower costs).
//! A replan repairs a kept Q-table from this ([`crate::core::repair`]). Part of the grid, which
//! makes one when a patch comes ([`Grid::patched`]) and hands one on to its derived data.

use super::Grid;
use crate::core::cell::{CellId, Coord};

/// Why two grids cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChangeError {
    /// The grids differ in width, height or connectivity.
    #[error("the grids differ in shape: {old_width}x{old_height} and {new_width}x{new_height}, or in connectivity")]
    Shape {
        /// Width of the old grid.
        old_width: u32,
        /// Height of the old grid.
        old_height: u32,
        /// Width of the new grid.
        new_width: u32,
        /// Height of the new grid.
        new_height: u32,
    },
}

/// A cell's state on a map no longer held, for [`MapChange::since`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellBefore {
    /// The cell's index.
    pub cell: u32,
    /// Whether it was blocked.
    pub blocked: bool,
    /// Its cost factor (what entering it multiplied a move's length by).
    pub factor: f64,
}

/// The cells that changed between two grids, each list sorted by cell index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapChange {
    /// Cells that became obstacles or cost more to enter.
    raised: Vec<CellId>,
    /// Cells that became free or cost less to enter.
    lowered: Vec<CellId>,
    /// Of `raised`, those that became obstacles.
    new_obstacles: Vec<CellId>,
    /// Of `lowered`, those that were obstacles.
    freed: Vec<CellId>,
}

impl MapChange {
    /// The change from `old` to `new`: one pass over both grids' cells.
    pub fn between(old: &Grid, new: &Grid) -> Result<MapChange, ChangeError> {
        if old.width() != new.width()
            || old.height() != new.height()
            || old.connectivity() != new.connectivity()
        {
            return Err(ChangeError::Shape {
                old_width: old.width(),
                old_height: old.height(),
                new_width: new.width(),
                new_height: new.height(),
            });
        }
        let mut change = MapChange::default();
        let costs = old.has_costs() || new.has_costs();
        for i in 0..new.len() as u32 {
            let c = CellId(i);
            let (was, now) = (old.is_blocked(c), new.is_blocked(c));
            if was != now || costs {
                change.add(c, (was, old.cost_factor(c)), (now, new.cost_factor(c)));
            }
        }
        Ok(change)
    }

    /// [`MapChange::between`] over `cells` alone (in increasing order), for grids of one shape
    /// that differ nowhere else (a patch's rectangle, [`Grid::patched`]).
    pub fn between_over(old: &Grid, new: &Grid, cells: impl Iterator<Item = CellId>) -> MapChange {
        let mut change = MapChange::default();
        let costs = old.has_costs() || new.has_costs();
        for c in cells {
            let (was, now) = (old.is_blocked(c), new.is_blocked(c));
            if was != now || costs {
                change.add(c, (was, old.cost_factor(c)), (now, new.cost_factor(c)));
            }
        }
        change
    }

    /// The change to `now` from the states `before` recorded of some cells (each with whether it
    /// was blocked and its cost factor then, sorted by cell): [`MapChange::between`] for a map
    /// that is no longer held, over the cells that may have changed since.
    pub fn since(now: &Grid, before: &[CellBefore]) -> MapChange {
        let mut change = MapChange::default();
        for b in before {
            let c = CellId(b.cell);
            change.add(
                c,
                (b.blocked, b.factor),
                (now.is_blocked(c), now.cost_factor(c)),
            );
        }
        change
    }

    /// Files `c` by its state before and now (blocked, cost factor), cells taken in order.
    fn add(&mut self, c: CellId, before: (bool, f64), now: (bool, f64)) {
        match (before.0, now.0) {
            (false, true) => {
                self.raised.push(c);
                self.new_obstacles.push(c);
            }
            (true, false) => {
                self.lowered.push(c);
                self.freed.push(c);
            }
            (false, false) if now.1 > before.1 => self.raised.push(c),
            (false, false) if now.1 < before.1 => self.lowered.push(c),
            _ => {}
        }
    }

    /// Every cell this change names (raised or lowered), sorted.
    pub fn cells(&self) -> Vec<CellId> {
        let mut all: Vec<CellId> = self.raised.iter().chain(&self.lowered).copied().collect();
        all.sort_unstable();
        all
    }

    /// A change given cell by cell (a partial map update that names its cells); each list is
    /// sorted and deduplicated here. `new_obstacles` must be among `raised`. Every lowered cell
    /// counts as freed (it may have been an obstacle).
    pub fn from_cells(
        mut raised: Vec<CellId>,
        mut lowered: Vec<CellId>,
        mut new_obstacles: Vec<CellId>,
    ) -> MapChange {
        for v in [&mut raised, &mut lowered, &mut new_obstacles] {
            v.sort_unstable();
            v.dedup();
        }
        MapChange {
            freed: lowered.clone(),
            raised,
            lowered,
            new_obstacles,
        }
    }

    /// Cells whose moves became dearer.
    pub fn raised(&self) -> &[CellId] {
        &self.raised
    }

    /// Cells whose moves became cheaper.
    pub fn lowered(&self) -> &[CellId] {
        &self.lowered
    }

    /// Cells that were obstacles and became free (of [`MapChange::lowered`]).
    pub fn freed(&self) -> &[CellId] {
        &self.freed
    }

    /// Cells that became obstacles (formula 5 penalizes the moves into them).
    pub fn new_obstacles(&self) -> &[CellId] {
        &self.new_obstacles
    }

    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        self.raised.is_empty() && self.lowered.is_empty()
    }

    /// Number of changed cells.
    pub fn len(&self) -> usize {
        self.raised.len() + self.lowered.len()
    }

    /// Whether `cell` changed in either direction.
    pub fn touches(&self, cell: CellId) -> bool {
        self.raised.binary_search(&cell).is_ok() || self.lowered.binary_search(&cell).is_ok()
    }

    /// Whether the move from `from` to its neighbour `to` may cost differently or be refused
    /// now: either end changed, or a diagonal's side cell did (corner cutting).
    pub fn touches_move(&self, grid: &Grid, from: CellId, to: CellId) -> bool {
        if self.touches(from) || self.touches(to) {
            return true;
        }
        let (a, b) = (grid.coord(from), grid.coord(to));
        if a.x != b.x && a.y != b.y {
            for side in [Coord::new(b.x, a.y), Coord::new(a.x, b.y)] {
                if grid.cell(side).is_some_and(|s| self.touches(s)) {
                    return true;
                }
            }
        }
        false
    }

    /// Bounding boxes (min and max corner) of the lowered cells, one per `tile`-cell square
    /// tile that holds any: a few small boxes for a few local changes.
    pub fn lowered_boxes(&self, grid: &Grid, tile: i64) -> Vec<(Coord, Coord)> {
        let mut boxes: Vec<((i64, i64), Coord, Coord)> = Vec::new();
        for &c in &self.lowered {
            let p = grid.coord(c);
            let key = (p.x.div_euclid(tile), p.y.div_euclid(tile));
            match boxes.iter_mut().find(|(k, _, _)| *k == key) {
                Some((_, lo, hi)) => {
                    lo.x = lo.x.min(p.x);
                    lo.y = lo.y.min(p.y);
                    hi.x = hi.x.max(p.x);
                    hi.y = hi.y.max(p.y);
                }
                None => boxes.push((key, p, p)),
            }
        }
        boxes.into_iter().map(|(_, lo, hi)| (lo, hi)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;

    #[test]
    fn new_and_removed_obstacles_and_cost_changes_are_told_apart() {
        let old = Grid::from_blocked(
            3,
            2,
            vec![false, true, false, false, false, false],
            Connectivity::Eight,
        )
        .unwrap();
        let mut new = old.clone();
        new.set_blocked(CellId(1), false);
        new.set_blocked(CellId(2), true);
        let new = new.with_costs(&[0, 0, 0, 50, 0, 0], 2.0).unwrap();
        let change = MapChange::between(&old, &new).unwrap();
        assert_eq!(change.raised(), &[CellId(2), CellId(3)]);
        assert_eq!(change.new_obstacles(), &[CellId(2)]);
        assert_eq!(change.lowered(), &[CellId(1)]);
        // The diagonal (0,0) -> (1,1) passes the changed side cells (1,0) and (0,1).
        assert!(change.touches_move(&new, CellId(0), CellId(4)));
        // The straight move (2,1) -> (1,1) touches nothing that changed.
        assert!(!change.touches_move(&new, CellId(5), CellId(4)));
    }

    #[test]
    fn grids_of_different_shapes_are_refused() {
        let a = Grid::from_blocked(2, 2, vec![false; 4], Connectivity::Four).unwrap();
        let b = Grid::from_blocked(4, 1, vec![false; 4], Connectivity::Four).unwrap();
        assert!(matches!(
            MapChange::between(&a, &b),
            Err(ChangeError::Shape { .. })
        ));
    }
}
