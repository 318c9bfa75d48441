//! `nav2_msgs`: the `ComputePathToPose` action, as Nav2 (Kilted) defines it.

use super::builtin_interfaces::Duration;
use super::geometry_msgs::PoseStamped;
use super::nav_msgs::Path;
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

super::messages!(
    ComputePathToPoseGoal,
    ComputePathToPoseResult,
    ComputePathToPoseFeedback
);
