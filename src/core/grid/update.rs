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
