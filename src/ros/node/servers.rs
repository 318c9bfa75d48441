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

use super::action::{ActionEvent, PathAction};
use super::action_server::Tasks;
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

/// What the servers are made of: their resolved names, QoS and where they send what they get.
pub(super) struct ServerFactory {
    /// `get_plan`, `is_path_valid`, `compute_path_to_pose`, `compute_path_through_poses`.
    pub(super) names: [Name; 4],
    /// The services' and action services' QoS.
    pub(super) service_qos: QosProfile,
    /// The actions' status QoS.
    pub(super) status_qos: QosProfile,
    /// `compute_path_to_pose` events.
    pub(super) to_pose: mpsc::UnboundedSender<ActionEvent>,
    /// `compute_path_through_poses` events.
    pub(super) through_poses: mpsc::UnboundedSender<ThroughEvent>,
    /// Service requests.
    pub(super) requests: mpsc::UnboundedSender<ServiceRequest>,
}

/// The servers, while they exist.
pub(super) struct PlannerServers {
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
    /// Creates the four servers on `node` and starts their forwarders.
    pub(super) fn create(&self, node: &mut Node) -> Result<PlannerServers, NodeError> {
        let [get_plan, is_path_valid, to_pose, through_poses] = &self.names;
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
            &self.requests,
            |id, req| ServiceRequest::GetPlan {
                id,
                req,
                waited: false,
            },
            |e| Some(ServiceRequest::Unreadable("get_plan", e)),
        ));
        forwarders.push(forward(
            &is_path_valid,
            &self.requests,
            ServiceRequest::IsPathValid,
            |e| Some(ServiceRequest::Unreadable("is_path_valid", e)),
        ));
        let to_pose = PathAction::create(
            node,
            to_pose,
            q(),
            self.status_qos.clone(),
            self.to_pose.clone(),
        )?;
        let through_poses = ThroughAction::create(
            node,
            through_poses,
            q(),
            self.status_qos.clone(),
            self.through_poses.clone(),
        )?;
        Ok(PlannerServers {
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
        self.to_pose.stop();
        self.through_poses.stop();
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
