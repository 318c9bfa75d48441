//! `sensor_msgs` (only what `visualization_msgs/Marker` embeds).

use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/CompressedImage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Frame and time.
    pub header: Header,
    /// Image format.
    pub format: String,
    /// Compressed bytes.
    pub data: Vec<u8>,
}
