//! ROS message types: hand-written serde structs in exact `.msg` field order, one module per
//! package. CDR serialisation follows the field order, so the order here is the wire format.

pub mod bond;
pub mod builtin_interfaces;
pub mod geometry_msgs;
pub mod lifecycle_msgs;
pub mod map_msgs;
pub mod nav2_msgs;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod tql_planner;
pub mod visualization_msgs;

/// Declares `ros2_client::Message` for message structs.
macro_rules! messages {
    ($($t:ty),* $(,)?) => {
        $(impl ros2_client::Message for $t {})*
    };
}
pub(crate) use messages;
