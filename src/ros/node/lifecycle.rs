//! The node as a managed (lifecycle) node, as rclcpp_lifecycle serves one and
//! nav2_lifecycle_manager drives it: `~/change_state`, `~/get_state`, `~/get_available_states`,
//! `~/get_available_transitions` and `~/transition_event`, and what each transition does here.
//!
//! - configure: takes the last map message (maps are held, not planned on, while UNCONFIGURED)
//!   and creates the planner's action servers and services (`servers.rs`);
//! - activate: goals are served, and the bond to the manager starts (`bond.rs`);
//! - deactivate: goals are refused, the running one is stopped, the bond is broken;
//! - cleanup: the map, the held plan and every kept Q-table are dropped, and the servers go;
//! - shutdown: as deactivate and cleanup; the node stays up, FINALIZED, until it is stopped.
//!
//! The services are answered whatever `lifecycle` says; with `lifecycle: false` the node starts
//! ACTIVE (and without a bond until a manager activates it).

use super::bond::Bond;
use super::servers::{forward, PlannerServers, ServerFactory};
use super::state::{NodeState, Publishers};
use super::{setup, NodeError};
use crate::ros::lifecycle::{Primary, Step, Taken};
use crate::ros::msgs::lifecycle_msgs::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, TransitionEvent,
};
use crate::ros::msgs::nav_msgs::OccupancyGrid;
use crate::ros::msgs::tql_planner::PlannerStatus;
use ros2_client::service::{Server, ServiceMapping};
use ros2_client::{Name, Node, Publisher, QosProfile, ServiceTypeName};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use tokio::sync::mpsc;

/// The planner's servers, which a transition creates, stops or removes.
pub(super) struct Servers<'a> {
    /// The servers, while configured.
    pub(super) servers: &'a mut Option<PlannerServers>,
    /// How they are made.
    pub(super) factory: &'a ServerFactory,
    /// The node they are made on.
    pub(super) node: &'a mut Node,
}

/// A lifecycle service request, forwarded to the node's loop.
pub(super) enum LifecycleRequest {
    /// `~/change_state`.
    Change(ros2_client::service::RmwRequestId, ChangeStateRequest),
    /// `~/get_state`.
    GetState(ros2_client::service::RmwRequestId),
    /// `~/get_available_states`.
    States(ros2_client::service::RmwRequestId),
    /// `~/get_available_transitions`.
    Transitions(ros2_client::service::RmwRequestId),
}

/// The lifecycle services and the transition event publisher.
pub(super) struct LifecycleServices {
    change_state: Arc<Server<ChangeStateRequest, ChangeStateResponse>>,
    get_state: Arc<Server<EmptyRequest, GetStateResponse>>,
    states: Arc<Server<EmptyRequest, GetAvailableStatesResponse>>,
    transitions: Arc<Server<EmptyRequest, GetAvailableTransitionsResponse>>,
    events: Publisher<TransitionEvent>,
}

impl LifecycleServices {
    /// Creates the services under the node's private namespace (`name("~/change_state")` ...)
    /// and starts forwarding their requests to `tx`.
    pub(super) fn create(
        node: &mut Node,
        name: &dyn Fn(&str) -> Result<Name, NodeError>,
        service_qos: QosProfile,
        event_topic: &ros2_client::dds::rustdds::Topic,
        tx: mpsc::UnboundedSender<LifecycleRequest>,
    ) -> Result<Self, NodeError> {
        let ty = |t: &str| ServiceTypeName::new("lifecycle_msgs", t);
        let q = || service_qos.clone();
        let change_state = Arc::new(
            node.create_server(
                ServiceMapping::Enhanced,
                &name("~/change_state")?,
                &ty("ChangeState"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        let get_state = Arc::new(
            node.create_server(
                ServiceMapping::Enhanced,
                &name("~/get_state")?,
                &ty("GetState"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        let states = Arc::new(
            node.create_server(
                ServiceMapping::Enhanced,
                &name("~/get_available_states")?,
                &ty("GetAvailableStates"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        let transitions = Arc::new(
            node.create_server(
                ServiceMapping::Enhanced,
                &name("~/get_available_transitions")?,
                &ty("GetAvailableTransitions"),
                q(),
                q(),
            )
            .map_err(setup)?,
        );
        // For the node's life (the lifecycle services are always there); an unreadable request
        // has no id to answer, and its client times out.
        forward(&change_state, &tx, LifecycleRequest::Change, |_| None);
        forward(
            &get_state,
            &tx,
            |id, _| LifecycleRequest::GetState(id),
            |_| None,
        );
        forward(&states, &tx, |id, _| LifecycleRequest::States(id), |_| None);
        forward(
            &transitions,
            &tx,
            |id, _| LifecycleRequest::Transitions(id),
            |_| None,
        );
        Ok(LifecycleServices {
            change_state,
            get_state,
            states,
            transitions,
            events: node.create_publisher(event_topic, None).map_err(setup)?,
        })
    }

    /// Answers one request; a change of state is carried out before its answer goes.
    pub(super) async fn handle(
        &self,
        req: LifecycleRequest,
        state: &mut NodeState,
        pubs: &Publishers,
        servers: Servers<'_>,
        bond: &mut Bond,
    ) {
        let sent = match req {
            LifecycleRequest::GetState(id) => {
                let current_state = state.lifecycle.current().state();
                self.get_state
                    .async_send_response(id, GetStateResponse { current_state })
                    .await
            }
            LifecycleRequest::States(id) => {
                let available_states = crate::ros::lifecycle::Lifecycle::available_states();
                self.states
                    .async_send_response(id, GetAvailableStatesResponse { available_states })
                    .await
            }
            LifecycleRequest::Transitions(id) => {
                let available_transitions = state.lifecycle.available_transitions();
                self.transitions
                    .async_send_response(
                        id,
                        GetAvailableTransitionsResponse {
                            available_transitions,
                        },
                    )
                    .await
            }
            LifecycleRequest::Change(id, req) => {
                let success = match state.lifecycle.request(&req.transition) {
                    Some(taken) => {
                        self.carry_out(&taken, state, pubs, servers, bond).await;
                        true
                    }
                    None => {
                        state.log.warn(&format!(
                            "lifecycle: transition {} '{}' is not allowed from {}; nothing changed",
                            req.transition.id,
                            req.transition.label,
                            state.lifecycle.current().state().label
                        ));
                        false
                    }
                };
                self.change_state
                    .async_send_response(id, ChangeStateResponse { success })
                    .await
            }
        };
        if let Err(e) = sent {
            state
                .log
                .warn(&format!("lifecycle: response not sent: {e:?}"));
        }
    }

    /// Does what the transition means for the node, then publishes its two events.
    pub(super) async fn carry_out(
        &self,
        taken: &Taken,
        state: &mut NodeState,
        pubs: &Publishers,
        servers: Servers<'_>,
        bond: &mut Bond,
    ) {
        match taken.step {
            Step::Configure => {
                if let Some(msg) = state.last_map_msg.take() {
                    state.on_map(pubs, &msg).await;
                    state.last_map_msg = Some(msg);
                }
                if servers.servers.is_none() {
                    match servers.factory.create(servers.node) {
                        Ok(s) => *servers.servers = Some(s),
                        Err(e) => state.log.warn(&format!(
                            "lifecycle: the planner's servers not created: {e}"
                        )),
                    }
                }
            }
            Step::Activate => bond.start(),
            Step::Deactivate => {
                bond.stop().await;
                state.stop_goals(servers.servers);
            }
            Step::Cleanup => {
                state.drop_learned(servers.servers);
                *servers.servers = None;
            }
            Step::Shutdown => {
                bond.stop().await;
                state.drop_learned(servers.servers);
                *servers.servers = None;
            }
        }
        let now = state.now();
        let timestamp = (now.sec.max(0) as u64) * 1_000_000_000 + u64::from(now.nanosec);
        for (transition, start_state, goal_state) in taken.events.iter().cloned() {
            let event = TransitionEvent {
                timestamp,
                transition,
                start_state,
                goal_state,
            };
            if let Err(e) = self.events.async_publish(event).await {
                state
                    .log
                    .warn(&format!("lifecycle: transition event not sent: {e:?}"));
            }
        }
        let to = taken.to.state().label;
        state
            .log
            .info(&format!("lifecycle: {} -> {to}", taken.from.state().label));
        let st = if taken.to == Primary::Active {
            PlannerStatus::IDLE
        } else {
            PlannerStatus::REJECTED
        };
        pubs.status(state.status(st, &format!("lifecycle state {to}")))
            .await;
    }
}

impl NodeState {
    /// Why goals are not served now, if they are not.
    pub(super) fn not_serving(&self) -> Option<String> {
        match self.lifecycle.current() {
            Primary::Active => None,
            other => Some(format!(
                "the node is {} (lifecycle); goals are served only while active",
                other.state().label
            )),
        }
    }

    /// A map message: planned on once configured, held (moved, not copied) under `lifecycle`
    /// for the next configure.
    pub(super) async fn on_map_message(&mut self, pubs: &Publishers, msg: OccupancyGrid) {
        match self.lifecycle.current() {
            Primary::Inactive | Primary::Active => self.on_map(pubs, &msg).await,
            Primary::Unconfigured | Primary::Finalized => {}
        }
        if self.params().lifecycle {
            self.last_map_msg = Some(msg);
        }
    }

    /// Stops the running goal (deactivate): its job is cancelled and the held goal forgotten, so
    /// no replan starts while inactive.
    fn stop_goals(&mut self, servers: &Option<PlannerServers>) {
        if let Some(job) = self.active.take() {
            job.cancel.store(true, Ordering::Relaxed);
        }
        self.plan = None;
        if let Some(s) = servers {
            s.stop_goals();
        }
    }

    /// Drops the map, the held plan and every kept Q-table (cleanup).
    fn drop_learned(&mut self, servers: &Option<PlannerServers>) {
        self.value_cache.clear();
        self.stop_goals(servers);
        self.map = None;
        self.map_ready.send_replace(false);
    }
}
