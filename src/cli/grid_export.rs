//! The grid a bench plans on, written for a grid planner run beside it (`bench --export-grid`).
//!
//! The format is the one Nav2's NavFn takes in its standalone timing build: a text header
//! `W H costs` and a newline, then `W * H` bytes, cell `(x, y)` at byte `y * W + x` (the cells'
//! own indices, so queries need no conversion). A blocked cell is 255; a free cell's value `v`
//! (0..98, OccupancyGrid terms) goes back to the costmap cost it stands for: 0 for 0,
//! `1 + 251 (v - 1) / 97` for 1..98, the inverse of the translation nav2_costmap_2d publishes
//! costs with (`cost_translation_table_`, `1 + 97 (c - 1) / 251`; the node's reading of it is
//! `crate::ros::costmap_raw`).

use super::error::CliError;
use crate::core::cell::CellId;
use crate::core::grid::Grid;
use std::io::Write;
use std::path::Path;

/// The costmap cost an OccupancyGrid value of a free cell stands for (the module's formula).
pub fn costmap_cost(value: u8) -> u8 {
    match value {
        0 => 0,
        v => (1 + 251 * (u32::from(v.min(98)) - 1) / 97) as u8,
    }
}

/// Writes `grid` to `path` in the format above.
pub fn write(grid: &Grid, path: &Path) -> Result<(), CliError> {
    let mut bytes = format!("{} {} costs\n", grid.width(), grid.height()).into_bytes();
    bytes.extend((0..grid.len() as u32).map(CellId).map(|c| {
        if grid.is_blocked(c) {
            255
        } else {
            costmap_cost(grid.cost_value(c))
        }
    }));
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(&bytes))
        .map_err(|e| CliError::new("write_failed", format!("{}: {e}", path.display()), 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_follow_the_costmap_translation() {
        assert_eq!(costmap_cost(0), 0);
        assert_eq!(costmap_cost(1), 1);
        assert_eq!(u32::from(costmap_cost(50)), 1 + 251 * 49 / 97);
        assert_eq!(costmap_cost(98), 252);
    }
}
