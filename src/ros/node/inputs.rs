//! The node's DDS inputs: subscriptions, the map inputs (an OccupancyGrid and its patches, or
//! Nav2's raw costmap and its), and the QoS profiles they are made with.

use super::{setup, NodeError};
use crate::ros::costmap_raw;
use crate::ros::msgs::map_msgs::OccupancyGridUpdate;
use crate::ros::msgs::nav2_msgs::{Costmap, CostmapUpdate};
use crate::ros::msgs::nav_msgs::OccupancyGrid;
use futures::StreamExt;
use ros2_client::qos::{Durability, History};
use ros2_client::{Node, QosProfile};

pub(super) fn subscribe<T: 'static>(
    node: &mut Node,
    topic: &ros2_client::dds::rustdds::Topic,
) -> Result<ros2_client::Subscription<T>, NodeError> {
    node.create_subscription::<T>(topic, None).map_err(setup)
}

/// The map subscriptions: an OccupancyGrid and its patches, or Nav2's raw costmap and its.
pub(super) enum MapInputs {
    Grid(
        ros2_client::Subscription<OccupancyGrid>,
        ros2_client::Subscription<OccupancyGridUpdate>,
    ),
    Raw(
        ros2_client::Subscription<Costmap>,
        ros2_client::Subscription<CostmapUpdate>,
    ),
}

/// A stream of maps or patches, each read or why not.
pub(super) type Inputs<'a, T> =
    std::pin::Pin<Box<dyn futures::Stream<Item = Result<T, String>> + Send + 'a>>;

impl MapInputs {
    /// The maps and the patches, as OccupancyGrid messages.
    pub(super) fn streams(&self) -> (Inputs<'_, OccupancyGrid>, Inputs<'_, OccupancyGridUpdate>) {
        fn why<E: std::fmt::Debug>(e: E) -> String {
            format!("{e:?}")
        }
        match self {
            MapInputs::Grid(maps, updates) => (
                Box::pin(
                    maps.async_stream()
                        .map(move |r| r.map(|(m, _)| m).map_err(why)),
                ),
                Box::pin(
                    updates
                        .async_stream()
                        .map(move |r| r.map(|(m, _)| m).map_err(why)),
                ),
            ),
            MapInputs::Raw(maps, updates) => (
                Box::pin(
                    maps.async_stream()
                        .map(move |r| r.map(|(m, _)| costmap_raw::grid_of_costmap(m)).map_err(why)),
                ),
                Box::pin(updates.async_stream().map(move |r| {
                    r.map_err(why)
                        .and_then(|(u, _)| costmap_raw::update_of_costmap_update(u))
                })),
            ),
        }
    }
}

pub(super) fn qos(reliable: bool, transient_local: bool, depth: usize) -> QosProfile {
    let base = QosProfile::subscription_default();
    let base = if reliable {
        base.reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
    } else {
        base.reliability_best_effort()
    };
    base.durability(if transient_local {
        Durability::TransientLocal
    } else {
        Durability::Volatile
    })
    .history(History::KeepLast { depth })
}
