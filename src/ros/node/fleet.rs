//! One planner for a fleet (`robot_namespaces`): the node serves each robot's planner
//! interfaces under the robot's namespace, as each robot's own planner_server would in Nav2's
//! multi-robot bring-up (`/robot1/compute_path_to_pose`, `/robot1/plan`, ...), the robot's
//! start read from TF as `<namespace>/<robot_base_frame>` (`robot1/base_link`). The map (or
//! costmap), TF and the goal-value cache are shared: a goal one robot learned is cached for
//! every other. Requests from different robots plan in parallel, up to `max_parallel_plans`.
//!
//! With no `robot_namespaces` the node is one robot's planner, as before: its interfaces under
//! the node's namespace, its start from `robot_base_frame`.
//!
//! One lifecycle serves the fleet: the node is one process holding one map and one cache, so it
//! is configured, activated and bonded once, by one lifecycle manager, and every robot's
//! servers come and go with it. A robot's navigator waits for its servers
//! (`wait_for_server`), which exist from configure, so it needs no lifecycle of its own here.

use crate::ros::params::NodeParams;
use tokio::sync::mpsc;

/// Which robot a request is for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Robot {
    /// Its place in `robot_namespaces`; `None` for the node's own robot (no fleet).
    pub(super) index: Option<usize>,
    /// Its namespace (`robot1`); empty for the node's own robot.
    pub(super) namespace: String,
}

impl Robot {
    /// The node's own robot (no `robot_namespaces`).
    pub(super) fn own() -> Robot {
        Robot {
            index: None,
            namespace: String::new(),
        }
    }

    /// The robots a node serves: one per `robot_namespaces` entry, or its own.
    pub(super) fn all(params: &NodeParams) -> Vec<Robot> {
        if params.robot_namespaces.is_empty() {
            return vec![Robot::own()];
        }
        params
            .robot_namespaces
            .iter()
            .enumerate()
            .map(|(i, ns)| Robot {
                index: Some(i),
                namespace: ns.clone(),
            })
            .collect()
    }

    /// The TF frame its start is read from: `robot_base_frame`, under the robot's namespace.
    pub(super) fn base_frame(&self, params: &NodeParams) -> String {
        if self.namespace.is_empty() {
            params.robot_base_frame.clone()
        } else {
            format!("{}/{}", self.namespace, params.robot_base_frame)
        }
    }

    /// A name relative to the robot's namespace: `robot1/get_plan` (or `get_plan`), for its
    /// topics and servers and for what log lines and statuses call them.
    pub(super) fn relative(&self, name: &str) -> String {
        if self.namespace.is_empty() {
            name.to_string()
        } else {
            format!("{}/{name}", self.namespace)
        }
    }
}

/// A sender for one robot's events that hands them to `shared`, tagged with the robot's index:
/// each robot's servers keep their own untagged channel, and the node's loop reads one.
pub(super) fn tagged<E: Send + 'static>(
    index: usize,
    shared: &mpsc::UnboundedSender<(usize, E)>,
) -> mpsc::UnboundedSender<E> {
    let (tx, mut rx) = mpsc::unbounded_channel::<E>();
    let shared = shared.clone();
    // Ends once every sender of this robot's channel has gone (its servers and their jobs).
    tokio::spawn(async move {
        while let Some(e) = rx.recv().await {
            if shared.send((index, e)).is_err() {
                break;
            }
        }
    });
    tx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fleet_robot_reads_its_start_and_names_under_its_namespace() {
        let mut p = NodeParams::default();
        assert_eq!(Robot::all(&p), vec![Robot::own()]);
        assert_eq!(Robot::own().base_frame(&p), "base_link");
        assert_eq!(Robot::own().relative("plan"), "plan");
        p.robot_namespaces = vec!["robot1".into(), "robot2".into()];
        let robots = Robot::all(&p);
        assert_eq!(robots.len(), 2);
        assert_eq!(robots[1].index, Some(1));
        assert_eq!(robots[1].base_frame(&p), "robot2/base_link");
        assert_eq!(
            robots[0].relative("compute_path_to_pose"),
            "robot1/compute_path_to_pose"
        );
    }
}
