//! Whether a path is still valid on the current map, as Nav2's planner_server answers
//! `is_path_valid`: from the pose nearest the robot on, every pose on the map, not blocked for
//! the planner, and below `max_cost` in costmap units (0..=255, the map's OccupancyGrid values
//! taken back through Nav2's cost translation); inscribed and lethal cells always fail (a round
//! robot: Nav2's `use_radius` case), unknown cells fail only when asked to.

use crate::core::cell::Coord;
use crate::core::costmap::{untranslate, INSCRIBED, NO_INFORMATION};
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;

/// What `is_path_valid` asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ValidityQuery {
    /// A pose on a cell of this cost or more is invalid (Nav2's default 254: lethal only).
    pub max_cost: u8,
    /// Whether an unknown cell is an obstacle.
    pub unknown_is_obstacle: bool,
}

/// The indices of the invalid poses among `cells` (each pose's cell, `None` off the map), from
/// index `from` on (the pose nearest the robot; poses already passed are not checked).
pub fn invalid_poses(
    map: &OccupancyMap,
    grid: &Grid,
    cells: &[Option<Coord>],
    from: usize,
    query: ValidityQuery,
) -> Vec<usize> {
    let invalid = |cell: Option<Coord>| {
        let Some(id) = cell.and_then(|c| grid.cell(c)) else {
            return true;
        };
        let cost = untranslate(map.data[id.index()]);
        if cost == NO_INFORMATION {
            return query.unknown_is_obstacle;
        }
        cost >= query.max_cost || cost >= INSCRIBED || grid.is_blocked(id)
    };
    cells
        .iter()
        .enumerate()
        .skip(from)
        .filter(|(_, c)| invalid(**c))
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::grid::GridParams;

    fn map(data: Vec<i8>) -> (OccupancyMap, Grid) {
        let m = OccupancyMap {
            width: data.len() as u32,
            height: 1,
            resolution: 0.05,
            origin: [0.0; 3],
            data,
        };
        let params = GridParams {
            occupied_threshold: 99,
            allow_unknown: true,
            ..GridParams::default()
        };
        let g = m.to_grid(&params).unwrap();
        (m, g)
    }

    #[test]
    fn lethal_inscribed_costly_unknown_and_off_map_poses_are_found_from_the_robot_on() {
        let (m, g) = map(vec![0, 50, 99, 100, -1, 0]);
        let cells: Vec<Option<Coord>> = (0..7).map(|x| (x < 6).then(|| Coord::new(x, 0))).collect();
        let q = ValidityQuery {
            max_cost: 254,
            unknown_is_obstacle: false,
        };
        assert_eq!(invalid_poses(&m, &g, &cells, 0, q), vec![2, 3, 6]);
        let strict = ValidityQuery {
            max_cost: 100,
            unknown_is_obstacle: true,
        };
        assert_eq!(
            invalid_poses(&m, &g, &cells, 0, strict),
            vec![1, 2, 3, 4, 6]
        );
        assert_eq!(invalid_poses(&m, &g, &cells, 4, q), vec![6]);
        assert!(invalid_poses(&m, &g, &cells[..2], 0, q).is_empty());
    }
}
