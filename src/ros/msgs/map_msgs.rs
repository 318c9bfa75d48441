//! `map_msgs` (ros-planning/navigation_msgs, ROS 2): a patch of an occupancy grid.

use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `map_msgs/msg/OccupancyGridUpdate`, as nav2_costmap_2d publishes on `costmap_updates`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGridUpdate {
    /// Frame and time.
    pub header: Header,
    /// Column of the patch's first cell.
    pub x: i32,
    /// Row of the patch's first cell.
    pub y: i32,
    /// Columns in the patch.
    pub width: u32,
    /// Rows in the patch.
    pub height: u32,
    /// Row-major values, as in `OccupancyGrid.data`.
    pub data: Vec<i8>,
}

super::messages!(OccupancyGridUpdate);
