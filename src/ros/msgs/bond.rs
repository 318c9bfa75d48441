//! `bond` (ros/bond_core, ROS 2): the heartbeat a lifecycle manager and its servers exchange.

use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `bond/msg/Status`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// When it was sent (bondcpp stamps it with the steady clock).
    pub header: Header,
    /// The bond's id: the managed node's name.
    pub id: String,
    /// Which side of the bond sent it (a UUID per instance).
    pub instance_id: String,
    /// False once the sender breaks the bond.
    pub active: bool,
    /// The sender's heartbeat timeout, seconds.
    pub heartbeat_timeout: f32,
    /// The sender's heartbeat period, seconds.
    pub heartbeat_period: f32,
}

super::messages!(Status);
