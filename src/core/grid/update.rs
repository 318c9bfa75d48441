//! A map update confined to a rectangle, as a costmap's patches are (`costmap_updates`): the
//! new grid and its change from the old one computed over the rectangle alone. Built whole
//! and compared cell by cell, each patch of a 5 cm costmap of 4.5 million cells cost 30 ms
//! for the grid and 18 ms for the comparison.

use super::change::MapChange;
use super::{check_params, factors, is_obstacle, Grid, GridError, GridParams, LETHAL_OCCUPANCY};
use crate::core::cell::CellId;
use std::sync::Arc;

/// A rectangle of a map's cells: its corner's column and row, its width and height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellRect {
    /// Column of its corner.
    pub x: u32,
    /// Row of its corner.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Grid {
    /// What [`Grid::from_occupancy`] builds of `data` with `params`, and the change to it from
    /// this grid ([`MapChange::between`]), when this grid was built with the same `params` from
    /// data that differs from `data` only inside `rect`: computed over `rect`, the rest of the
    /// grid copied. `Ok(None)` where the rectangle alone cannot tell: obstacles are inflated
    /// (`robot_radius_cells` above 0, so cells outside it may change), the connectivity or
    /// the cost multiplier is not this grid's, or costs appear on a map that had none or
    /// leave it. The move table and labels are not built ([`Grid::succeed`] takes them over).
    pub fn patched(
        &self,
        data: &[i8],
        params: &GridParams,
        rect: CellRect,
    ) -> Result<Option<(Grid, MapChange)>, GridError> {
        check_params(params)?;
        self.check_cells(data.len())?;
        let m = params.cost_travel_multiplier;
        let (w, h) = (self.width, self.height);
        let fits = u64::from(rect.x) + u64::from(rect.width) <= u64::from(w)
            && u64::from(rect.y) + u64::from(rect.height) <= u64::from(h);
        if !fits || params.robot_radius_cells > 0 || params.connectivity != self.connectivity {
            return Ok(None);
        }
        let (threshold, unknown) = (params.occupied_threshold, params.allow_unknown);
        let cells = || {
            (rect.y..rect.y + rect.height)
                .flat_map(move |y| (rect.x..rect.x + rect.width).map(move |x| (y * w + x) as usize))
        };
        if let Some(index) = cells().find(|&i| data[i] > 100 || data[i] < -1) {
            return Err(GridError::CellValue {
                index,
                value: data[index],
            });
        }
        // As `from_occupancy` decides it: any free cell with a value above 0 (the scan ends at
        // the first, which on a costmap is near the top).
        let costed = m > 0.0
            && data
                .iter()
                .any(|&v| v > 0 && !is_obstacle(v, threshold, unknown));
        if costed != self.has_costs() || (costed && self.cost_factor != factors(m)) {
            return Ok(None);
        }
        let mut next = Grid {
            width: w,
            height: h,
            blocked: self.blocked.clone(),
            band: self.band.clone(),
            cost_value: Arc::from(Vec::new()),
            cost_factor: self.cost_factor,
            connectivity: self.connectivity,
            derived: Default::default(),
        };
        let mut values = costed.then(|| self.cost_value.to_vec());
        for i in cells() {
            let v = data[i];
            let blocked = is_obstacle(v, threshold, unknown);
            next.blocked[i] = blocked;
            // The map's own cost band: blocked by the threshold, yet below lethal.
            if blocked && v >= 0 && i16::from(v) < LETHAL_OCCUPANCY {
                next.band.insert(i);
            } else {
                next.band.remove(i);
            }
            if let Some(values) = values.as_mut() {
                values[i] = v.max(0) as u8;
            }
        }
        if let Some(values) = values {
            next.cost_value = Arc::from(values);
        }
        let change = MapChange::between_over(self, &next, cells().map(|i| CellId(i as u32)));
        Ok(Some((next, change)))
    }
}

/// A cell's state in [`Grid::state`] when it is blocked: above every cost value (0..=100).
pub const BLOCKED_STATE: u8 = u8::MAX;

impl Grid {
    /// `cell`'s state, ordered as the floor of a value layer orders them: its cost value when
    /// free, [`BLOCKED_STATE`] when blocked (lower is cheaper to enter).
    #[inline]
    pub fn state(&self, cell: CellId) -> u8 {
        if self.is_blocked(cell) {
            BLOCKED_STATE
        } else {
            self.cost_value(cell)
        }
    }

    /// Whether a cell's state here can be compared with its state on `other`, as
    /// [`Grid::lowest_with`] does: the same shape and connectivity, and the same costs (both
    /// without, or both with the same factors).
    pub fn states_comparable(&self, other: &Grid) -> bool {
        self.width == other.width
            && self.height == other.height
            && self.connectivity == other.connectivity
            && self.has_costs() == other.has_costs()
            && self.cost_factor == other.cost_factor
    }

    /// This grid with each of `cells` whose state on `now` is lower (free where it is blocked
    /// here, a cost value below this one) in `now`'s state: kept update after update, the
    /// lowest state each cell has had (the goal-value cache's floor map,
    /// [`crate::core::value_cache`]). `None` when no cell of `cells` is lower on `now`, or
    /// when the two are not [`Grid::states_comparable`]. The move table is taken over,
    /// patched around the cells freed.
    pub fn lowest_with(&self, now: &Grid, cells: &[CellId]) -> Option<Grid> {
        if !self.states_comparable(now) {
            return None;
        }
        let mut lower: Vec<usize> = cells
            .iter()
            .filter(|c| c.index() < self.blocked.len() && now.state(**c) < self.state(**c))
            .map(|c| c.index())
            .collect();
        lower.sort_unstable();
        lower.dedup();
        if lower.is_empty() {
            return None;
        }
        let mut next = Grid {
            derived: Default::default(),
            ..self.clone()
        };
        let mut values = self.has_costs().then(|| self.cost_value.to_vec());
        for &i in &lower {
            next.blocked[i] = false;
            next.band.remove(i);
            if let Some(values) = values.as_mut() {
                values[i] = now.cost_value[i];
            }
        }
        if let Some(values) = values {
            next.cost_value = Arc::from(values);
        }
        let change = MapChange::between_over(self, &next, lower.iter().map(|&i| CellId(i as u32)));
        next.inherit_derived(self, &change);
        Some(next)
    }
}
