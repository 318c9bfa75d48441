//! The planner's servers: the `compute_path_to_pose` and `compute_path_through_poses` actions and
//! the `get_plan` and `is_path_valid` services.
//!
//! They exist while the node is configured (INACTIVE or ACTIVE), as nav2_planner's
//! planner_server creates its action servers and `is_path_valid` service in `on_configure` and
//! resets them in `on_cleanup` and `on_shutdown`: a client started before configure waits for
//! the server (`wait_for_server`, `wait_for_service`) instead of having its goal rejected.
//! With `lifecycle: false` the node starts ACTIVE, so they exist from the start. INACTIVE
//! servers reject goals, as Nav2's deactivated action servers do.
//!
//! Service requests are forwarded to the node's loop by tasks that end with the servers, so that
//! dropping them removes their DDS endpoints.
//!
//! For a fleet (`robot_namespaces`) there is one set of servers per robot, under its namespace
//! (`fleet.rs`); their events reach the node's loop tagged with the robot's place in the list.

use super::action::{ActionEvent, PathAction};
use super::action_server::Tasks;
use super::fleet::{tagged, Robot};
use super::through_poses::{ThroughAction, ThroughEvent};
use super::{setup, NodeError};
use crate::ros::msgs::nav2_msgs::{IsPathValidRequest, IsPathValidResponse};
use crate::ros::msgs::nav_msgs::{GetPlanRequest, GetPlanResponse};
use ros2_client::service::{RmwRequestId, Server};
use ros2_client::{Name, Node, QosProfile, ServiceMapping, ServiceTypeName};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// The `get_plan` server.
pub(super) type GetPlanServer = Server<GetPlanRequest, GetPlanResponse>;
/// The `is_path_valid` server.
pub(super) type ValidityServer = Server<IsPathValidRequest, IsPathValidResponse>;

/// A service request, forwarded to the node's loop.
pub(super) enum ServiceRequest {
    /// `get_plan`; `waited` once it has waited for a first map (`costmap_update_timeout`).
    GetPlan {
        /// Whom to answer.
        id: RmwRequestId,
        /// The request.
        req: GetPlanRequest,
        /// Whether it already waited for a first map.
        waited: bool,
    },
    /// `is_path_valid`.
    IsPathValid(RmwRequestId, IsPathValidRequest),
    /// A request that could not be read (it has no id to answer), named by its service.
    Unreadable(&'static str, String),
}

/// What the servers are made of: each robot's resolved names, the QoS and where they send what
/// they get.
pub(super) struct ServerFactory {
    /// Per robot (one, or one per `robot_namespaces` entry): the robot, and its `get_plan`,
    /// `is_path_valid`, `compute_path_to_pose`, `compute_path_through_poses`.
    pub(super) robots: Vec<(Robot, [Name; 4])>,
    /// The services' and action services' QoS.
    pub(super) service_qos: QosProfile,
    /// The actions' status QoS.
    pub(super) status_qos: QosProfile,
    /// `compute_path_to_pose` events, by robot.
    pub(super) to_pose: mpsc::UnboundedSender<(usize, ActionEvent)>,
    /// `compute_path_through_poses` events, by robot.
    pub(super) through_poses: mpsc::UnboundedSender<(usize, ThroughEvent)>,
    /// Service requests, by robot.
    pub(super) requests: mpsc::UnboundedSender<(usize, ServiceRequest)>,
}

/// Every robot's servers, while they exist.
pub(super) struct PlannerServers {
    /// By robot, in the factory's order.
    pub(super) robots: Vec<RobotServers>,
}

/// One robot's servers.
pub(super) struct RobotServers {
    /// Whom they serve.
    pub(super) robot: Robot,
    /// Where this robot's service requests go (a `get_plan` back from waiting for a map).
    pub(super) requests: mpsc::UnboundedSender<ServiceRequest>,
    /// `get_plan`.
    pub(super) get_plan: Arc<GetPlanServer>,
    /// `is_path_valid`.
    pub(super) is_path_valid: Arc<ValidityServer>,
    /// `compute_path_to_pose`.
    pub(super) to_pose: PathAction,
    /// `compute_path_through_poses`.
    pub(super) through_poses: ThroughAction,
    /// The service request forwarders.
    _forwarders: Tasks,
}

impl ServerFactory {
    /// Creates every robot's four servers on `node` and starts their forwarders.
    pub(super) fn create(&self, node: &mut Node) -> Result<PlannerServers, NodeError> {
        let robots = self
            .robots
            .iter()
            .enumerate()
            .map(|(i, (robot, names))| self.create_robot(node, i, robot, names))
            .collect::<Result<_, _>>()?;
        Ok(PlannerServers { robots })
    }

    /// Robot `index`'s four servers.
    fn create_robot(
        &self,
        node: &mut Node,
        index: usize,
        robot: &Robot,
        names: &[Name; 4],
    ) -> Result<RobotServers, NodeError> {
        let [get_plan, is_path_valid, to_pose, through_poses] = names;
        let requests = tagged(index, &self.requests);
        let q = || self.service_qos.clone();
        let get_plan = Arc::new(
            node.create_server::<GetPlanRequest, GetPlanResponse>(
                ServiceMapping::Enhanced,
                get_plan,
                &ServiceTypeName::new("nav_msgs", "GetPlan"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        let is_path_valid = Arc::new(
            node.create_server::<IsPathValidRequest, IsPathValidResponse>(
                ServiceMapping::Enhanced,
                is_path_valid,
                &ServiceTypeName::new("nav2_msgs", "IsPathValid"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        let mut forwarders = Tasks::default();
        forwarders.push(forward(
            &get_plan,
            &requests,
            |id, req| ServiceRequest::GetPlan {
                id,
                req,
                waited: false,
            },
            |e| Some(ServiceRequest::Unreadable("get_plan", e)),
        ));
        forwarders.push(forward(
            &is_path_valid,
            &requests,
            ServiceRequest::IsPathValid,
            |e| Some(ServiceRequest::Unreadable("is_path_valid", e)),
        ));
        let to_pose = PathAction::create(
            node,
            to_pose,
            (q(), self.status_qos.clone()),
            tagged(index, &self.to_pose),
            robot.clone(),
        )?;
        let through_poses = ThroughAction::create(
            node,
            through_poses,
            (q(), self.status_qos.clone()),
            tagged(index, &self.through_poses),
            robot.clone(),
        )?;
        Ok(RobotServers {
            robot: robot.clone(),
            requests,
            get_plan,
            is_path_valid,
            to_pose,
            through_poses,
            _forwarders: forwarders,
        })
    }
}

impl PlannerServers {
    /// Stops the running goals' learning: they end aborted (deactivate, cleanup, shutdown).
    pub(super) fn stop_goals(&self) {
        for r in &self.robots {
            r.to_pose.stop();
            r.through_poses.stop();
        }
    }
}

/// Forwards each request of `server` to `tx`, made into an event by `wrap`; a request that
/// could not be read (it has no id to answer) becomes `unreadable`'s event, if any. The task
/// ends when `tx`'s receiver goes (or when aborted, [`Tasks`]).
pub(super) fn forward<Req, Resp, E>(
    server: &Arc<Server<Req, Resp>>,
    tx: &mpsc::UnboundedSender<E>,
    wrap: fn(RmwRequestId, Req) -> E,
    unreadable: fn(String) -> Option<E>,
) -> tokio::task::JoinHandle<()>
where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
    E: Send + 'static,
{
    let server = Arc::clone(server);
    let tx = tx.clone();
    tokio::spawn(async move {
        loop {
            let sent = match server.async_receive_request().await {
                Ok((id, req)) => tx.send(wrap(id, req)),
                Err(e) => {
                    let sent = match unreadable(format!("{e:?}")) {
                        Some(event) => tx.send(event),
                        None => Ok(()),
                    };
                    tokio::time::sleep(Duration::from_millis(10)).await;
                    sent
                }
            };
            if sent.is_err() {
                break;
            }
        }
    })
}
