//! `nav2_msgs`: the planner server's actions (`ComputePathToPose`, `ComputePathThroughPoses`),
//! the `IsPathValid` service and the costmap's raw messages (`Costmap`, `CostmapUpdate`), as
//! Nav2 (Kilted) defines them.

use super::builtin_interfaces::{Duration, Time};
use super::geometry_msgs::{Pose, PoseStamped};
use super::nav_msgs::{Goals, Path};
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `nav2_msgs/action/ComputePathToPose` goal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathToPoseGoal {
    /// Where to plan to.
    pub goal: PoseStamped,
    /// Where to plan from, when `use_start` is true.
    pub start: PoseStamped,
    /// Which planner: "" or "GridBased" (the default), or one of this planner's method names.
    pub planner_id: String,
    /// Whether `start` is used; otherwise the robot's pose is.
    pub use_start: bool,
}

/// `nav2_msgs/action/ComputePathToPose` result.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathToPoseResult {
    /// The path, empty on failure.
    pub path: Path,
    /// How long planning took.
    pub planning_time: Duration,
    /// One of the `ComputePathToPoseResult::*` codes.
    pub error_code: u16,
    /// What went wrong, empty on success.
    pub error_msg: String,
}

impl ComputePathToPoseResult {
    /// No error.
    pub const NONE: u16 = 0;
    /// Anything not named below.
    pub const UNKNOWN: u16 = 200;
    /// `planner_id` names no planner of this server.
    pub const INVALID_PLANNER: u16 = 201;
    /// A transform (the robot's pose, a pose's frame) is not available.
    pub const TF_ERROR: u16 = 202;
    /// The start is outside the map.
    pub const START_OUTSIDE_MAP: u16 = 203;
    /// The goal is outside the map.
    pub const GOAL_OUTSIDE_MAP: u16 = 204;
    /// The start is in an obstacle.
    pub const START_OCCUPIED: u16 = 205;
    /// The goal is in an obstacle.
    pub const GOAL_OCCUPIED: u16 = 206;
    /// The time budget ran out before any path was found.
    pub const TIMEOUT: u16 = 207;
    /// No path joins start and goal.
    pub const NO_VALID_PATH: u16 = 208;
}

/// `nav2_msgs/action/ComputePathToPose` feedback: empty, so (as rosidl does for empty messages)
/// one placeholder byte on the wire.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathToPoseFeedback {
    /// rosidl's placeholder member of an empty message.
    pub structure_needs_at_least_one_member: u8,
}

/// `nav2_msgs/action/ComputePathThroughPoses` goal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathThroughPosesGoal {
    /// The poses to pass through, in order; the last is the goal.
    pub goals: Goals,
    /// Where to plan from, when `use_start` is true.
    pub start: PoseStamped,
    /// Which planner, as for `ComputePathToPose`.
    pub planner_id: String,
    /// Whether `start` is used; otherwise the robot's pose is.
    pub use_start: bool,
}

/// `nav2_msgs/action/ComputePathThroughPoses` result.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathThroughPosesResult {
    /// The joined path, empty on failure.
    pub path: Path,
    /// How long planning took.
    pub planning_time: Duration,
    /// One of the `ComputePathThroughPosesResult::*` codes.
    pub error_code: u16,
    /// What went wrong, empty on success.
    pub error_msg: String,
}

impl ComputePathThroughPosesResult {
    /// No error.
    pub const NONE: u16 = 0;
    /// Anything not named below.
    pub const UNKNOWN: u16 = 300;
    /// `planner_id` names no planner of this server.
    pub const INVALID_PLANNER: u16 = 301;
    /// A transform is not available.
    pub const TF_ERROR: u16 = 302;
    /// The start is outside the map.
    pub const START_OUTSIDE_MAP: u16 = 303;
    /// A goal is outside the map.
    pub const GOAL_OUTSIDE_MAP: u16 = 304;
    /// The start is in an obstacle.
    pub const START_OCCUPIED: u16 = 305;
    /// A goal is in an obstacle.
    pub const GOAL_OCCUPIED: u16 = 306;
    /// The time budget ran out.
    pub const TIMEOUT: u16 = 307;
    /// No path joins two consecutive poses.
    pub const NO_VALID_PATH: u16 = 308;
    /// `goals` is empty.
    pub const NO_VIAPOINTS_GIVEN: u16 = 309;
}

/// `nav2_msgs/action/ComputePathThroughPoses` feedback: empty (one placeholder byte).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputePathThroughPosesFeedback {
    /// rosidl's placeholder member of an empty message.
    pub structure_needs_at_least_one_member: u8,
}

/// `nav2_msgs/srv/IsPathValid` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IsPathValidRequest {
    /// The path to check.
    pub path: Path,
    /// Poses on cells of this costmap cost or more are invalid (Nav2's default 254).
    pub max_cost: u8,
    /// Whether unknown cells are obstacles.
    pub consider_unknown_as_obstacle: bool,
}

/// `nav2_msgs/srv/IsPathValid` response.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IsPathValidResponse {
    /// Whether every pose from the robot on is valid.
    pub is_valid: bool,
    /// The invalid poses' indices.
    pub invalid_pose_indices: Vec<i32>,
}

/// `nav2_msgs/msg/CostmapMetaData`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CostmapMetaData {
    /// When the static map was loaded.
    pub map_load_time: Time,
    /// When the costmap was last updated.
    pub update_time: Time,
    /// The layer's name ("master" for the combined costmap).
    pub layer: String,
    /// Metres per cell.
    pub resolution: f32,
    /// Cells along x.
    pub size_x: u32,
    /// Cells along y.
    pub size_y: u32,
    /// Pose of cell (0,0)'s corner in the frame.
    pub origin: Pose,
}

/// `nav2_msgs/msg/Costmap`, as nav2_costmap_2d publishes on `costmap_raw`: costs 0..255
/// (0 free, 1..252 costs, 253 inscribed, 254 lethal, 255 unknown).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Costmap {
    /// Frame and time.
    pub header: Header,
    /// Size, resolution, origin.
    pub metadata: CostmapMetaData,
    /// Row-major costs, row 0 first.
    pub data: Vec<u8>,
}

/// `nav2_msgs/msg/CostmapUpdate`, as nav2_costmap_2d publishes on `costmap_raw_updates`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CostmapUpdate {
    /// Frame and time.
    pub header: Header,
    /// Column of the patch's first cell.
    pub x: u32,
    /// Row of the patch's first cell.
    pub y: u32,
    /// Columns in the patch.
    pub size_x: u32,
    /// Rows in the patch.
    pub size_y: u32,
    /// Row-major costs 0..255, as in `Costmap.data`.
    pub data: Vec<u8>,
}

super::messages!(
    Costmap,
    CostmapMetaData,
    CostmapUpdate,
    ComputePathToPoseGoal,
    ComputePathToPoseResult,
    ComputePathToPoseFeedback,
    ComputePathThroughPosesGoal,
    ComputePathThroughPosesResult,
    ComputePathThroughPosesFeedback,
    IsPathValidRequest,
    IsPathValidResponse
);
