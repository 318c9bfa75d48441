//! nav2_costmap_2d's raw costmap (`costmap_raw`, nav2_msgs/Costmap, and its patches on
//! `costmap_raw_updates`, nav2_msgs/CostmapUpdate) read as the OccupancyGrid the same costmap
//! publishes on `costmap`.
//!
//! Interpretation: the raw costs 0..255 go through Nav2's own `cost_translation_table_`
//! (`costmap_2d_publisher.cpp`: 0 free, 1..252 to `1 + 97 (c - 1) / 251`, 253 inscribed to 99,
//! 254 lethal to 100, 255 unknown to -1), so a node on `costmap_raw` plans on exactly the grid
//! it would get from `costmap`: the planner's cost factors are defined on 0..100. What is lost
//! is resolution inside the cost range (252 raw levels become 98); the inscribed, lethal and
//! unknown classes are kept as they are.

use crate::ros::msgs::map_msgs::OccupancyGridUpdate;
use crate::ros::msgs::nav2_msgs::{Costmap, CostmapUpdate};
use crate::ros::msgs::nav_msgs::{MapMetaData, OccupancyGrid};

/// Nav2's translation of one raw cost into OccupancyGrid terms.
pub fn occupancy_of_cost(cost: u8) -> i8 {
    match cost {
        0 => 0,
        253 => 99,
        254 => 100,
        255 => -1,
        // 1..=252: 1 + 97 * 251 / 251 = 98 at most, so the cast is exact.
        c => (1 + (97 * (i32::from(c) - 1)) / 251) as i8,
    }
}

/// The OccupancyGrid of a raw costmap.
pub fn grid_of_costmap(msg: Costmap) -> OccupancyGrid {
    let m = msg.metadata;
    OccupancyGrid {
        header: msg.header,
        info: MapMetaData {
            map_load_time: m.map_load_time,
            resolution: m.resolution,
            width: m.size_x,
            height: m.size_y,
            origin: m.origin,
        },
        data: msg.data.into_iter().map(occupancy_of_cost).collect(),
    }
}

/// The OccupancyGridUpdate of a raw costmap patch, or why it has none (a corner past what an
/// OccupancyGridUpdate can hold).
pub fn update_of_costmap_update(msg: CostmapUpdate) -> Result<OccupancyGridUpdate, String> {
    let corner =
        |v: u32| i32::try_from(v).map_err(|_| format!("costmap update at cell {v} is off any map"));
    Ok(OccupancyGridUpdate {
        header: msg.header,
        x: corner(msg.x)?,
        y: corner(msg.y)?,
        width: msg.size_x,
        height: msg.size_y,
        data: msg.data.into_iter().map(occupancy_of_cost).collect(),
    })
}

/// Whether `topic` is a raw costmap (its last name is `costmap_raw`).
pub fn is_raw_topic(topic: &str) -> bool {
    topic.rsplit('/').next() == Some("costmap_raw")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_translation_is_nav2s_table() {
        // Values computed from costmap_2d_publisher.cpp's loop by hand.
        assert_eq!(occupancy_of_cost(0), 0);
        assert_eq!(occupancy_of_cost(1), 1);
        assert_eq!(i32::from(occupancy_of_cost(128)), 1 + (97 * 127) / 251);
        assert_eq!(occupancy_of_cost(252), 98);
        assert_eq!(occupancy_of_cost(253), 99);
        assert_eq!(occupancy_of_cost(254), 100);
        assert_eq!(occupancy_of_cost(255), -1);
        let mut last = 0;
        for c in 1..=252u8 {
            let v = occupancy_of_cost(c);
            assert!((1..=98).contains(&v) && v >= last, "{c} -> {v}");
            last = v;
        }
    }

    #[test]
    fn a_patch_past_i32_is_refused() {
        let u = CostmapUpdate {
            x: u32::MAX,
            ..Default::default()
        };
        assert!(update_of_costmap_update(u).is_err());
    }
}
