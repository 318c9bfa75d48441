//! `lifecycle_msgs` (ros2/rcl_interfaces, Kilted): the managed-node state machine's messages and
//! services, as rclcpp_lifecycle serves them.

use serde::{Deserialize, Serialize};

/// `lifecycle_msgs/msg/State`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// One of the `PRIMARY_STATE_*` or `TRANSITION_STATE_*` ids.
    pub id: u8,
    /// Its name, as rcl_lifecycle spells it ("unconfigured", "configuring", ...).
    pub label: String,
}

impl State {
    /// Not a state of the machine.
    pub const PRIMARY_STATE_UNKNOWN: u8 = 0;
    /// Created, not configured.
    pub const PRIMARY_STATE_UNCONFIGURED: u8 = 1;
    /// Configured, not serving.
    pub const PRIMARY_STATE_INACTIVE: u8 = 2;
    /// Serving.
    pub const PRIMARY_STATE_ACTIVE: u8 = 3;
    /// Shut down.
    pub const PRIMARY_STATE_FINALIZED: u8 = 4;
    /// Running `configure`.
    pub const TRANSITION_STATE_CONFIGURING: u8 = 10;
    /// Running `cleanup`.
    pub const TRANSITION_STATE_CLEANINGUP: u8 = 11;
    /// Running `shutdown`.
    pub const TRANSITION_STATE_SHUTTINGDOWN: u8 = 12;
    /// Running `activate`.
    pub const TRANSITION_STATE_ACTIVATING: u8 = 13;
    /// Running `deactivate`.
    pub const TRANSITION_STATE_DEACTIVATING: u8 = 14;
    /// Handling an error.
    pub const TRANSITION_STATE_ERRORPROCESSING: u8 = 15;
}

/// `lifecycle_msgs/msg/Transition`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// One of the `TRANSITION_*` ids.
    pub id: u8,
    /// Its name ("configure", "shutdown", "transition_success", ...); when a request names one,
    /// rclcpp_lifecycle looks the transition up by it and ignores `id`.
    pub label: String,
}

impl Transition {
    /// Creation (never requested).
    pub const TRANSITION_CREATE: u8 = 0;
    /// UNCONFIGURED to INACTIVE.
    pub const TRANSITION_CONFIGURE: u8 = 1;
    /// INACTIVE to UNCONFIGURED.
    pub const TRANSITION_CLEANUP: u8 = 2;
    /// INACTIVE to ACTIVE.
    pub const TRANSITION_ACTIVATE: u8 = 3;
    /// ACTIVE to INACTIVE.
    pub const TRANSITION_DEACTIVATE: u8 = 4;
    /// UNCONFIGURED to FINALIZED.
    pub const TRANSITION_UNCONFIGURED_SHUTDOWN: u8 = 5;
    /// INACTIVE to FINALIZED.
    pub const TRANSITION_INACTIVE_SHUTDOWN: u8 = 6;
    /// ACTIVE to FINALIZED.
    pub const TRANSITION_ACTIVE_SHUTDOWN: u8 = 7;
    /// Destruction (never requested).
    pub const TRANSITION_DESTROY: u8 = 8;
    /// `configure`'s callback succeeded.
    pub const TRANSITION_ON_CONFIGURE_SUCCESS: u8 = 10;
    /// `cleanup`'s callback succeeded.
    pub const TRANSITION_ON_CLEANUP_SUCCESS: u8 = 20;
    /// `activate`'s callback succeeded.
    pub const TRANSITION_ON_ACTIVATE_SUCCESS: u8 = 30;
    /// `deactivate`'s callback succeeded.
    pub const TRANSITION_ON_DEACTIVATE_SUCCESS: u8 = 40;
    /// `shutdown`'s callback succeeded.
    pub const TRANSITION_ON_SHUTDOWN_SUCCESS: u8 = 50;
}

/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// The state it starts from.
    pub start_state: State,
    /// The state it leads to (the transition state it passes through, as rcl_lifecycle says).
    pub goal_state: State,
}

/// `lifecycle_msgs/msg/TransitionEvent`, on `~/transition_event` at each step.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// Nanoseconds (the node's clock).
    pub timestamp: u64,
    /// The step taken.
    pub transition: Transition,
    /// Where it started.
    pub start_state: State,
    /// Where it ended.
    pub goal_state: State,
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition asked for.
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the transition was taken.
    pub success: bool,
}

/// An empty request (`GetState`, `GetAvailableStates`, `GetAvailableTransitions`): as rosidl
/// does for empty messages, one placeholder byte on the wire.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// rosidl's placeholder member of an empty message.
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The node's state.
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// Every state of the machine.
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions allowed from the current state.
    pub available_transitions: Vec<TransitionDescription>,
}

super::messages!(
    TransitionEvent,
    ChangeStateRequest,
    ChangeStateResponse,
    EmptyRequest,
    GetStateResponse,
    GetAvailableStatesResponse,
    GetAvailableTransitionsResponse
);
