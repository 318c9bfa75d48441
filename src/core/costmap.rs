//! A global costmap from a map, as nav2_costmap_2d builds one: the static layer, then the
//! inflation layer, then Nav2's translation of costs to OccupancyGrid values.
//!
//! - **Static layer** (`trinary_costmap`, `track_unknown_space` as in nav2_bringup): a cell the
//!   map marks occupied (at or above `occupied_threshold`) is LETHAL (254), unknown is
//!   NO_INFORMATION (255), the rest FREE (0).
//! - **Inflation layer** (`InflationLayer::computeCost`): a cell at Euclidean distance `d` cells
//!   from the nearest lethal cell, with `d * resolution <= inscribed radius`, is INSCRIBED (253);
//!   out to `ceil(inflation_radius / resolution)` cells it costs
//!   `(unsigned char)(252 * exp(-K * (d * resolution - inscribed_radius)))`; beyond, nothing. The
//!   layer keeps the larger of the old and new cost; an unknown cell takes the new cost only
//!   when it is at least INSCRIBED (`inflate_unknown` false).
//! - **Translation** (`Costmap2DPublisher`'s table): 0 -> 0, 1..=252 -> `1 + 97 * (c - 1) / 251`
//!   (integer division), 253 -> 99, 254 -> 100, 255 -> -1.

use crate::core::maps::OccupancyMap;

/// LETHAL_OBSTACLE.
pub const LETHAL: u8 = 254;
/// INSCRIBED_INFLATED_OBSTACLE.
pub const INSCRIBED: u8 = 253;
/// NO_INFORMATION.
pub const NO_INFORMATION: u8 = 255;

/// The inflation layer's settings, in metres (defaults: nav2_bringup's global costmap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inflation {
    /// The robot's radius: the inscribed radius of a round footprint.
    pub robot_radius: f64,
    /// How far from obstacles costs reach.
    pub inflation_radius: f64,
    /// How fast the cost falls off with distance.
    pub cost_scaling_factor: f64,
}

impl Default for Inflation {
    fn default() -> Self {
        Inflation {
            robot_radius: 0.22,
            inflation_radius: 0.7,
            cost_scaling_factor: 3.0,
        }
    }
}

/// Why a costmap could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostmapError {
    /// A radius or the scaling factor is negative or not finite.
    #[error("{0} must be a finite number >= 0, got {1}")]
    Setting(&'static str, f64),
    /// The map's resolution is not a positive number.
    #[error("the map's resolution must be > 0, got {0}")]
    Resolution(f64),
    /// The inflation radius covers more cells than this maker stamps (`MAX_RADIUS_CELLS`).
    #[error("the inflation radius is {0} cells; at most {MAX_RADIUS_CELLS} are supported")]
    TooWide(u64),
}

/// Largest inflation radius in cells.
pub const MAX_RADIUS_CELLS: u64 = 1000;

/// The cost of a cell `distance` cells from the nearest lethal one (`computeCost`).
pub fn inflation_cost(distance: f64, resolution: f64, inflation: &Inflation) -> u8 {
    if distance == 0.0 {
        return LETHAL;
    }
    if distance * resolution <= inflation.robot_radius {
        return INSCRIBED;
    }
    let factor =
        (-inflation.cost_scaling_factor * (distance * resolution - inflation.robot_radius)).exp();
    (f64::from(INSCRIBED - 1) * factor) as u8
}

/// Nav2's translation of a costmap cost (0..=255) to an OccupancyGrid value.
pub fn translate(cost: u8) -> i8 {
    match cost {
        0 => 0,
        NO_INFORMATION => -1,
        LETHAL => 100,
        INSCRIBED => 99,
        c => (1 + (97 * (c as i32 - 1)) / 251) as i8,
    }
}

/// The least costmap cost that [`translate`] maps to OccupancyGrid value `value` (its inverse on
/// a costmap input: -1 is NO_INFORMATION, 99 INSCRIBED, 100 LETHAL, values past 100 LETHAL).
pub fn untranslate(value: i8) -> u8 {
    match value {
        v if v < 0 => NO_INFORMATION,
        0 => 0,
        99 => INSCRIBED,
        v if v >= 100 => LETHAL,
        // The least c with 1 + 97 (c - 1) / 251 >= v, for v in 1..=98.
        v => (1 + (251 * (i32::from(v) - 1) + 96) / 97) as u8,
    }
}

/// The costs (0..=255) of `map`'s cells, row-major as its data.
pub fn costs(
    map: &OccupancyMap,
    occupied_threshold: i16,
    inflation: &Inflation,
) -> Result<Vec<u8>, CostmapError> {
    for (name, v) in [
        ("robot_radius", inflation.robot_radius),
        ("inflation_radius", inflation.inflation_radius),
        ("cost_scaling_factor", inflation.cost_scaling_factor),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(CostmapError::Setting(name, v));
        }
    }
    let res = map.resolution;
    if !(res.is_finite() && res > 0.0) {
        return Err(CostmapError::Resolution(res));
    }
    let radius = (inflation.inflation_radius / res).ceil();
    if radius > MAX_RADIUS_CELLS as f64 {
        return Err(CostmapError::TooWide(radius as u64));
    }
    let r = radius as i64;
    let (w, h) = (map.width as i64, map.height as i64);
    let mut cost: Vec<u8> = map
        .data
        .iter()
        .map(|&v| match v {
            v if v < 0 => NO_INFORMATION,
            v if i16::from(v) >= occupied_threshold => LETHAL,
            _ => 0,
        })
        .collect();
    let lethal: Vec<bool> = cost.iter().map(|&c| c == LETHAL).collect();
    // The kernel: each offset within the radius with its cost.
    let kernel: Vec<(i64, i64, u8)> = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter_map(|(dx, dy)| {
            let d = ((dx * dx + dy * dy) as f64).sqrt();
            (d <= radius && d > 0.0).then(|| (dx, dy, inflation_cost(d, res, inflation)))
        })
        .filter(|(_, _, c)| *c > 0)
        .collect();
    for y in 0..h {
        for x in 0..w {
            if !lethal[(y * w + x) as usize] {
                continue;
            }
            // Lethal cells inside a block of lethal cells reach nothing their border does not.
            let interior = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().all(|(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx < 0 || ny < 0 || nx >= w || ny >= h || lethal[(ny * w + nx) as usize]
            });
            if interior {
                continue;
            }
            for &(dx, dy, c) in &kernel {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let i = (ny * w + nx) as usize;
                let old = cost[i];
                cost[i] = if old == NO_INFORMATION {
                    if c >= INSCRIBED {
                        c
                    } else {
                        old
                    }
                } else {
                    old.max(c)
                };
            }
        }
    }
    Ok(cost)
}

/// `map` as the global costmap publishes it: the same frame, the costs translated to 0..=100
/// (and -1).
pub fn costmap(
    map: &OccupancyMap,
    occupied_threshold: i16,
    inflation: &Inflation,
) -> Result<OccupancyMap, CostmapError> {
    let c = costs(map, occupied_threshold, inflation)?;
    Ok(OccupancyMap {
        data: c.into_iter().map(translate).collect(),
        ..map.clone()
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn untranslate_gives_the_least_cost_of_each_value() {
        for v in -1i8..=100 {
            let c = untranslate(v);
            assert_eq!(translate(c), v, "value {v}");
            if (2..=98).contains(&v) {
                assert!(translate(c - 1) < v, "value {v}: {c} is not the least");
            }
        }
    }

    use super::*;

    #[test]
    fn translation_follows_nav2s_table() {
        assert_eq!(translate(0), 0);
        assert_eq!(translate(1), 1);
        assert_eq!(translate(252), 98);
        assert_eq!(translate(128), 50); // 1 + 97 * 127 / 251 = 1 + 49
        assert_eq!(translate(253), 99);
        assert_eq!(translate(254), 100);
        assert_eq!(translate(255), -1);
    }
}
