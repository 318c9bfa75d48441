//! A rectangular patch of an occupancy map, as `map_msgs/OccupancyGridUpdate` carries one
//! (nav2_costmap_2d's `costmap_updates`): written into the map in place.

use super::OccupancyMap;

/// Why a patch does not fit the map.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PatchError {
    /// The patch's corner is at a negative column or row.
    #[error("patch corner ({x}, {y}) is outside the map")]
    NegativeCorner {
        /// Column.
        x: i64,
        /// Row.
        y: i64,
    },
    /// The patch reaches past the map's edge.
    #[error("patch {width}x{height} at ({x}, {y}) reaches past the {map_width}x{map_height} map")]
    OutsideMap {
        /// Column of its corner.
        x: u64,
        /// Row of its corner.
        y: u64,
        /// Its width.
        width: u64,
        /// Its height.
        height: u64,
        /// The map's width.
        map_width: u32,
        /// The map's height.
        map_height: u32,
    },
    /// Its data does not hold width x height values.
    #[error("patch data holds {got} values, not {width}x{height}")]
    WrongSize {
        /// Values given.
        got: usize,
        /// Its width.
        width: u64,
        /// Its height.
        height: u64,
    },
}

/// A patch: its corner cell, size and row-major values.
#[derive(Clone, Copy, Debug)]
pub struct Patch<'a> {
    /// Column of the first cell.
    pub x: i64,
    /// Row of the first cell.
    pub y: i64,
    /// Columns.
    pub width: u64,
    /// Rows.
    pub height: u64,
    /// Row-major values, `width * height` of them.
    pub data: &'a [i8],
}

impl OccupancyMap {
    /// Writes `patch` into the map; on an error the map is unchanged. Returns whether any
    /// value changed.
    pub fn apply_patch(&mut self, patch: &Patch<'_>) -> Result<bool, PatchError> {
        let (x, y) = match (u64::try_from(patch.x), u64::try_from(patch.y)) {
            (Ok(x), Ok(y)) => (x, y),
            _ => {
                return Err(PatchError::NegativeCorner {
                    x: patch.x,
                    y: patch.y,
                })
            }
        };
        let (w, h) = (patch.width, patch.height);
        if x.saturating_add(w) > u64::from(self.width)
            || y.saturating_add(h) > u64::from(self.height)
        {
            return Err(PatchError::OutsideMap {
                x,
                y,
                width: w,
                height: h,
                map_width: self.width,
                map_height: self.height,
            });
        }
        // Both sides are within the map (at most u32 x u32), so the product fits.
        if patch.data.len() as u64 != w * h {
            return Err(PatchError::WrongSize {
                got: patch.data.len(),
                width: w,
                height: h,
            });
        }
        let mut changed = false;
        let map_width = self.width as usize;
        for row in 0..h as usize {
            let from = &patch.data[row * w as usize..(row + 1) * w as usize];
            let start = (y as usize + row) * map_width + x as usize;
            let to = &mut self.data[start..start + w as usize];
            if to != from {
                to.copy_from_slice(from);
                changed = true;
            }
        }
        Ok(changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> OccupancyMap {
        OccupancyMap {
            width: 4,
            height: 3,
            resolution: 0.05,
            origin: [0.0; 3],
            data: vec![0; 12],
        }
    }

    #[test]
    fn a_patch_is_written_row_by_row_at_its_corner() {
        let mut m = map();
        let p = Patch {
            x: 1,
            y: 1,
            width: 2,
            height: 2,
            data: &[100, 99, 50, -1],
        };
        assert_eq!(m.apply_patch(&p), Ok(true));
        assert_eq!(m.data, vec![0, 0, 0, 0, 0, 100, 99, 0, 0, 50, -1, 0]);
        assert_eq!(m.apply_patch(&p), Ok(false));
    }

    #[test]
    fn a_patch_that_does_not_fit_leaves_the_map_unchanged() {
        let mut m = map();
        let bad = [
            Patch {
                x: -1,
                y: 0,
                width: 1,
                height: 1,
                data: &[1],
            },
            Patch {
                x: 3,
                y: 0,
                width: 2,
                height: 1,
                data: &[1, 1],
            },
            Patch {
                x: 0,
                y: 2,
                width: 1,
                height: 2,
                data: &[1, 1],
            },
            Patch {
                x: 0,
                y: 0,
                width: 2,
                height: 2,
                data: &[1, 1, 1],
            },
            Patch {
                x: 0,
                y: 0,
                width: u64::MAX,
                height: 2,
                data: &[],
            },
        ];
        for p in bad {
            assert!(m.apply_patch(&p).is_err(), "{p:?}");
            assert_eq!(m, map());
        }
    }
}
