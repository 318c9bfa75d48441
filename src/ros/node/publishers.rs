//! Where the node's outputs go: its DDS publishers (the node's own and, for a fleet, each
//! robot's `plan` and `planner_status`), or a list (offline replay).

use super::live::NodeLive;
use crate::ros::msgs::nav_msgs::Path;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use ros2_client::Publisher;
use std::sync::{Arc, Mutex};

/// Where the node's outputs go: its DDS publishers, or a list (offline replay).
pub(super) enum Publishers {
    /// The node's topics.
    Dds(Box<DdsPublishers>),
    /// Kept in order, for offline replay.
    Collect(Mutex<Vec<Output>>),
}

/// The node's publishers.
pub(super) struct DdsPublishers {
    pub(super) plan: Publisher<Path>,
    pub(super) markers: Publisher<MarkerArray>,
    pub(super) status: Publisher<PlannerStatus>,
    /// The live view, which shows every plan and status published.
    pub(super) live: Option<Arc<NodeLive>>,
    /// Each fleet robot's `plan` and `planner_status`, by its place in `robot_namespaces`.
    pub(super) robots: Vec<RobotPublishers>,
}

/// A fleet robot's own outputs, under its namespace.
pub(super) struct RobotPublishers {
    /// `<namespace>/plan`.
    pub(super) plan: Publisher<Path>,
    /// `<namespace>/planner_status`.
    pub(super) status: Publisher<PlannerStatus>,
}

/// One message the node published.
pub(super) enum Output {
    Plan(Path),
    Markers,
    Status(PlannerStatus),
}

impl Publishers {
    fn keep(&self, out: Output) {
        if let Publishers::Collect(list) = self {
            match list.lock() {
                Ok(mut l) => l.push(out),
                Err(poisoned) => poisoned.into_inner().push(out),
            }
        }
    }

    /// What has been kept since the last call (offline replay); nothing for DDS.
    pub(super) fn take_collected(&self) -> Vec<Output> {
        match self {
            Publishers::Collect(list) => match list.lock() {
                Ok(mut l) => std::mem::take(&mut *l),
                Err(poisoned) => std::mem::take(&mut *poisoned.into_inner()),
            },
            Publishers::Dds(_) => Vec::new(),
        }
    }

    pub(super) async fn plan(&self, msg: Path) {
        self.plan_for(None, msg).await;
    }

    /// A plan for `robot` (its place in `robot_namespaces`; `None`: the node's own `plan`).
    pub(super) async fn plan_for(&self, robot: Option<usize>, msg: Path) {
        match self {
            Publishers::Dds(p) => {
                if let Some(live) = &p.live {
                    live.on_plan(&msg);
                }
                let publisher = robot
                    .and_then(|i| p.robots.get(i))
                    .map_or(&p.plan, |r| &r.plan);
                let _ = publisher.async_publish(msg).await;
            }
            _ => self.keep(Output::Plan(msg)),
        }
    }

    pub(super) async fn markers(&self, msg: MarkerArray) {
        match self {
            Publishers::Dds(p) => {
                let _ = p.markers.async_publish(msg).await;
            }
            _ => self.keep(Output::Markers),
        }
    }

    pub(super) async fn status(&self, msg: PlannerStatus) {
        self.status_for(None, msg).await;
    }

    /// A status for `robot`: on its own `planner_status`, and on the node's, which reports
    /// every plan.
    pub(super) async fn status_for(&self, robot: Option<usize>, msg: PlannerStatus) {
        match self {
            Publishers::Dds(p) => {
                if let Some(live) = &p.live {
                    live.on_status(&msg);
                }
                if let Some(r) = robot.and_then(|i| p.robots.get(i)) {
                    let _ = r.status.async_publish(msg.clone()).await;
                }
                let _ = p.status.async_publish(msg).await;
            }
            _ => self.keep(Output::Status(msg)),
        }
    }
}
