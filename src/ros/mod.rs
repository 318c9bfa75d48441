//! The ROS 2 node: the only async code. The submodules other than [`node`] are plain logic.
//!
//! - [`args`]: `--ros-args` and `ROS_DOMAIN_ID`.
//! - [`bag`]: rosbag2 bags (MCAP, sqlite3) read and written without ROS.
//! - [`lifecycle`]: the managed-node state machine.
//! - [`names`]: name resolution and remapping.
//! - [`params`]: the node's parameters.
//! - [`msgs`]: message types.
//! - [`tf`]: the TF buffer.
//! - [`convert`]: between messages and the core.
//! - [`costmap_raw`]: Nav2's raw costmap read as its OccupancyGrid.
//! - [`jobs`]: planning jobs.
//! - [`node`]: the node itself.

pub mod args;
pub mod bag;
pub mod convert;
pub mod costmap_raw;
pub mod jobs;
pub mod lifecycle;
pub mod msgs;
pub mod names;
pub mod node;
pub mod params;
pub mod tf;
