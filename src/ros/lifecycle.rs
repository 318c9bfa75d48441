//! The managed-node state machine of rcl_lifecycle's default: primary states UNCONFIGURED,
//! INACTIVE, ACTIVE, FINALIZED, the transition states between them, and which transition is
//! allowed from where. Plain logic; the node serves it (`ros::node::lifecycle`).
//!
//! A transition runs through its transition state (`configure`: UNCONFIGURED, CONFIGURING,
//! INACTIVE), so each one makes two `TransitionEvent`s as rcl_lifecycle publishes them: the
//! request's, then the callback's result (`transition_success`). This node's callbacks do not
//! fail, so the error states are listed (as `get_available_states` must) but never entered.

use crate::ros::msgs::lifecycle_msgs::{State, Transition, TransitionDescription};

/// A primary state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Primary {
    /// Created, not configured: no map is held and goals are refused.
    Unconfigured,
    /// Configured (maps taken), not serving goals.
    Inactive,
    /// Serving goals, bonded to the manager.
    Active,
    /// Shut down; only exiting is left.
    Finalized,
}

impl Primary {
    /// Its `lifecycle_msgs/State`.
    pub fn state(self) -> State {
        match self {
            Primary::Unconfigured => state(State::PRIMARY_STATE_UNCONFIGURED),
            Primary::Inactive => state(State::PRIMARY_STATE_INACTIVE),
            Primary::Active => state(State::PRIMARY_STATE_ACTIVE),
            Primary::Finalized => state(State::PRIMARY_STATE_FINALIZED),
        }
    }
}

/// rcl_lifecycle's label of a state id.
fn label_of_state(id: u8) -> &'static str {
    match id {
        State::PRIMARY_STATE_UNCONFIGURED => "unconfigured",
        State::PRIMARY_STATE_INACTIVE => "inactive",
        State::PRIMARY_STATE_ACTIVE => "active",
        State::PRIMARY_STATE_FINALIZED => "finalized",
        State::TRANSITION_STATE_CONFIGURING => "configuring",
        State::TRANSITION_STATE_CLEANINGUP => "cleaningup",
        State::TRANSITION_STATE_SHUTTINGDOWN => "shuttingdown",
        State::TRANSITION_STATE_ACTIVATING => "activating",
        State::TRANSITION_STATE_DEACTIVATING => "deactivating",
        State::TRANSITION_STATE_ERRORPROCESSING => "errorprocessing",
        _ => "unknown",
    }
}

fn state(id: u8) -> State {
    State {
        id,
        label: label_of_state(id).to_string(),
    }
}

/// A transition a client may request: its id and label, where it starts, the transition state
/// it runs in, where it ends, and the id of its success step.
struct Edge {
    id: u8,
    label: &'static str,
    from: Primary,
    via: u8,
    to: Primary,
    success: u8,
}

const EDGES: &[Edge] = &[
    Edge {
        id: Transition::TRANSITION_CONFIGURE,
        label: "configure",
        from: Primary::Unconfigured,
        via: State::TRANSITION_STATE_CONFIGURING,
        to: Primary::Inactive,
        success: Transition::TRANSITION_ON_CONFIGURE_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_UNCONFIGURED_SHUTDOWN,
        label: "shutdown",
        from: Primary::Unconfigured,
        via: State::TRANSITION_STATE_SHUTTINGDOWN,
        to: Primary::Finalized,
        success: Transition::TRANSITION_ON_SHUTDOWN_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_CLEANUP,
        label: "cleanup",
        from: Primary::Inactive,
        via: State::TRANSITION_STATE_CLEANINGUP,
        to: Primary::Unconfigured,
        success: Transition::TRANSITION_ON_CLEANUP_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_ACTIVATE,
        label: "activate",
        from: Primary::Inactive,
        via: State::TRANSITION_STATE_ACTIVATING,
        to: Primary::Active,
        success: Transition::TRANSITION_ON_ACTIVATE_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_INACTIVE_SHUTDOWN,
        label: "shutdown",
        from: Primary::Inactive,
        via: State::TRANSITION_STATE_SHUTTINGDOWN,
        to: Primary::Finalized,
        success: Transition::TRANSITION_ON_SHUTDOWN_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_DEACTIVATE,
        label: "deactivate",
        from: Primary::Active,
        via: State::TRANSITION_STATE_DEACTIVATING,
        to: Primary::Inactive,
        success: Transition::TRANSITION_ON_DEACTIVATE_SUCCESS,
    },
    Edge {
        id: Transition::TRANSITION_ACTIVE_SHUTDOWN,
        label: "shutdown",
        from: Primary::Active,
        via: State::TRANSITION_STATE_SHUTTINGDOWN,
        to: Primary::Finalized,
        success: Transition::TRANSITION_ON_SHUTDOWN_SUCCESS,
    },
];

/// What a client may do: one of the five requested transitions, by its effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// UNCONFIGURED to INACTIVE.
    Configure,
    /// INACTIVE to UNCONFIGURED.
    Cleanup,
    /// INACTIVE to ACTIVE.
    Activate,
    /// ACTIVE to INACTIVE.
    Deactivate,
    /// Any of UNCONFIGURED, INACTIVE, ACTIVE to FINALIZED.
    Shutdown,
}

/// A transition that was taken: what to do, and the two events to publish.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Taken {
    /// Its effect.
    pub step: Step,
    /// The state it left.
    pub from: Primary,
    /// The state it reached.
    pub to: Primary,
    /// The request's event (start state to transition state), then the success step's
    /// (transition state to goal state), as (transition, start, goal).
    pub events: [(Transition, State, State); 2],
}

/// The state machine.
#[derive(Clone, Debug)]
pub struct Lifecycle {
    current: Primary,
}

impl Lifecycle {
    /// A machine in `start`.
    pub fn new(start: Primary) -> Self {
        Lifecycle { current: start }
    }

    /// The current primary state.
    pub fn current(&self) -> Primary {
        self.current
    }

    /// Takes the requested transition if it is allowed from the current state: looked up by
    /// label when the request has one (as rclcpp_lifecycle does, since `ros2 service call` leaves
    /// ids at 0), else by id. `None` when it is not allowed; nothing changes then.
    pub fn request(&mut self, asked: &Transition) -> Option<Taken> {
        let from = self.current;
        let edge = EDGES.iter().find(|e| {
            e.from == from
                && if asked.label.is_empty() {
                    e.id == asked.id
                } else {
                    e.label == asked.label
                }
        })?;
        self.current = edge.to;
        let step = match edge.label {
            "configure" => Step::Configure,
            "cleanup" => Step::Cleanup,
            "activate" => Step::Activate,
            "deactivate" => Step::Deactivate,
            _ => Step::Shutdown,
        };
        let via = state(edge.via);
        Some(Taken {
            step,
            from,
            to: edge.to,
            events: [
                (transition(edge.id, edge.label), from.state(), via.clone()),
                (
                    transition(edge.success, "transition_success"),
                    via,
                    edge.to.state(),
                ),
            ],
        })
    }

    /// Shuts down from wherever the machine is (the node exits on a signal); `None` when it
    /// is already FINALIZED.
    pub fn shut_down(&mut self) -> Option<Taken> {
        let id = EDGES
            .iter()
            .find(|e| e.from == self.current && e.label == "shutdown")?
            .id;
        self.request(&transition(id, ""))
    }

    /// The transitions allowed from the current state, as `get_available_transitions` lists
    /// them.
    pub fn available_transitions(&self) -> Vec<TransitionDescription> {
        EDGES
            .iter()
            .filter(|e| e.from == self.current)
            .map(|e| TransitionDescription {
                transition: transition(e.id, e.label),
                start_state: e.from.state(),
                goal_state: state(e.via),
            })
            .collect()
    }

    /// Every state of the machine, as `get_available_states` lists them.
    pub fn available_states() -> Vec<State> {
        [
            State::PRIMARY_STATE_UNKNOWN,
            State::PRIMARY_STATE_UNCONFIGURED,
            State::PRIMARY_STATE_INACTIVE,
            State::PRIMARY_STATE_ACTIVE,
            State::PRIMARY_STATE_FINALIZED,
            State::TRANSITION_STATE_CONFIGURING,
            State::TRANSITION_STATE_CLEANINGUP,
            State::TRANSITION_STATE_SHUTTINGDOWN,
            State::TRANSITION_STATE_ACTIVATING,
            State::TRANSITION_STATE_DEACTIVATING,
            State::TRANSITION_STATE_ERRORPROCESSING,
        ]
        .into_iter()
        .map(state)
        .collect()
    }
}

fn transition(id: u8, label: &str) -> Transition {
    Transition {
        id,
        label: label.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn by_id(id: u8) -> Transition {
        transition(id, "")
    }

    #[test]
    fn the_bring_up_runs_configure_then_activate_and_each_makes_two_events() {
        let mut m = Lifecycle::new(Primary::Unconfigured);
        let t = m.request(&by_id(Transition::TRANSITION_CONFIGURE)).unwrap();
        assert_eq!((t.step, t.to), (Step::Configure, Primary::Inactive));
        assert_eq!(t.events[0].2.label, "configuring");
        assert_eq!(
            t.events[1].0.id,
            Transition::TRANSITION_ON_CONFIGURE_SUCCESS
        );
        assert_eq!(t.events[1].2.id, State::PRIMARY_STATE_INACTIVE);
        let t = m.request(&by_id(Transition::TRANSITION_ACTIVATE)).unwrap();
        assert_eq!(t.to, Primary::Active);
        assert_eq!(m.current(), Primary::Active);
    }

    #[test]
    fn a_transition_not_allowed_from_the_current_state_changes_nothing() {
        let mut m = Lifecycle::new(Primary::Unconfigured);
        for id in [2, 3, 4, 6, 7, 0, 8, 99] {
            assert!(m.request(&by_id(id)).is_none(), "id {id}");
            assert_eq!(m.current(), Primary::Unconfigured);
        }
        let mut m = Lifecycle::new(Primary::Active);
        assert!(m.request(&transition(0, "configure")).is_none());
        assert!(m
            .request(&by_id(Transition::TRANSITION_INACTIVE_SHUTDOWN))
            .is_none());
        assert_eq!(m.current(), Primary::Active);
    }

    #[test]
    fn a_label_names_the_transition_whatever_the_id() {
        let mut m = Lifecycle::new(Primary::Inactive);
        let t = m.request(&transition(0, "shutdown")).unwrap();
        assert_eq!(t.events[0].0.id, Transition::TRANSITION_INACTIVE_SHUTDOWN);
        assert_eq!(m.current(), Primary::Finalized);
        assert!(m.available_transitions().is_empty());
        assert!(m.shut_down().is_none());
    }

    #[test]
    fn available_transitions_list_the_current_states_edges() {
        let m = Lifecycle::new(Primary::Inactive);
        let ids: Vec<u8> = m
            .available_transitions()
            .iter()
            .map(|d| d.transition.id)
            .collect();
        assert_eq!(ids, vec![2, 3, 6]);
        assert_eq!(Lifecycle::available_states().len(), 11);
    }
}
