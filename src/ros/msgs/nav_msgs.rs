//! `nav_msgs`.

use super::builtin_interfaces::Time;
use super::geometry_msgs::{Pose, PoseStamped};
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/MapMetaData`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Metres per cell.
    pub resolution: f32,
    /// Cells along x.
    pub width: u32,
    /// Cells along y.
    pub height: u32,
    /// Pose of cell (0,0)'s corner in the map frame.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Frame and time.
    pub header: Header,
    /// Size, resolution, origin.
    pub info: MapMetaData,
    /// Row-major occupancy, row 0 first: 0..=100, -1 unknown.
    pub data: Vec<i8>,
}

/// `nav_msgs/msg/Path`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Frame and time.
    pub header: Header,
    /// The poses, start first.
    pub poses: Vec<PoseStamped>,
}

/// `nav_msgs/msg/Goals` (Kilted): poses to reach in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Goals {
    /// When the goals were computed, and their default frame.
    pub header: Header,
    /// The goals, in order.
    pub goals: Vec<PoseStamped>,
}

/// `nav_msgs/srv/GetPlan` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GetPlanRequest {
    /// Start pose (an empty `frame_id` means: take the robot's pose).
    pub start: PoseStamped,
    /// Goal pose.
    pub goal: PoseStamped,
    /// Metres the goal may be moved to reach a free cell.
    pub tolerance: f32,
}

/// `nav_msgs/srv/GetPlan` response.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GetPlanResponse {
    /// The plan; empty when none was found.
    pub plan: Path,
}

super::messages!(OccupancyGrid, Path, GetPlanRequest, GetPlanResponse);
