//! `rosgraph_msgs`.

use super::builtin_interfaces::Time;
use serde::{Deserialize, Serialize};

/// `rosgraph_msgs/msg/Clock`, the simulation time on `/clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    /// The current time.
    pub clock: Time,
}

super::messages!(Clock);
