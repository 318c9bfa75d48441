//! Offline replay of a rosbag2 bag through the node's own state and planning code, without DDS:
//! maps, TF, initial poses and goals are fed in log-time order to the same handlers the node's
//! subscriptions call (`on_map`, `on_goal`, ... in `state.rs`), so goals, rejections and the
//! transfer replan after a map update under a held goal happen exactly as in the node.
//!
//! Interpretations, for a deterministic answer:
//! - The node's clock is the bag's log time (as with `use_sim_time` and a recorded `/clock`), so
//!   TF is looked up at the time each goal was received, within `transform_tolerance`.
//! - Each input is handled to the end of the learning it starts before the next one is fed (the
//!   live node may be preempted by a goal that arrives while it learns; a bag replays as if it
//!   learned fast enough), and the wall-time budget is off (`max_episodes` bounds learning), so
//!   the same bag and settings give the same plans on any machine.
//! - Known topics are matched by their last name component (`map`, `goal_pose`, `initialpose`,
//!   `tf`, `tf_static`); one of those with another type is an error, other topics are ignored.

use super::state::{Event, Logger, NodeState, Output, Publishers};
use crate::ros::args::LogLevel;
use crate::ros::bag::{self, Bag, BagMessage};
use crate::ros::msgs::builtin_interfaces::Time;
use crate::ros::msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use crate::ros::msgs::nav_msgs::{OccupancyGrid, Path};
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::params::NodeParams;
use crate::settings::ParamValue;
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use tokio::sync::mpsc;

/// One plan the node made (or refused) for a goal or after a map update.
#[derive(Clone, Debug, Serialize)]
pub struct PlanEntry {
    /// Log time of the goal, or of the map that caused the replan.
    pub goal_time_ns: u64,
    /// Log time of the map in force, if any.
    pub map_time_ns: Option<u64>,
    /// Goal in metres in the global frame (the goal cell's centre once resolved).
    pub goal: Option<[f64; 2]>,
    /// Start in metres in the global frame (the start cell's centre).
    pub start: Option<[f64; 2]>,
    /// "SUCCEEDED", "REJECTED" or "FAILED".
    pub state: &'static str,
    /// The path's cells, `[column, row]` of the OccupancyGrid (row 0 at the bottom).
    pub cells: Vec<[i64; 2]>,
    /// The points the node publishes on `plan`, in metres: the cells smoothed as `smoother`
    /// says (the cell centres with `smoother: none`).
    pub path: Vec<[f64; 2]>,
    /// Moves of the path.
    pub path_length: Option<u32>,
    /// A* moves for the same query.
    pub optimal_length: Option<u32>,
    /// Cost of the path in cells (move lengths times cost factors).
    pub path_cost: Option<f64>,
    /// The reference A*'s cost for the same query.
    pub optimal_cost: Option<f64>,
    /// Episodes learned.
    pub episodes: u32,
    /// Whether a map update caused this plan.
    pub replan: bool,
    /// The node's status message.
    pub message: String,
    /// The published path, for `--out` (not in the JSON).
    #[serde(skip)]
    pub msg: Option<Path>,
}

/// An input that was not used, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    /// Its log time.
    pub time_ns: u64,
    /// Its topic.
    pub topic: String,
    /// Why.
    pub reason: String,
}

/// What a replay produced.
#[derive(Debug, Serialize)]
pub struct ReplayReport {
    /// One entry per goal and per replan, in order.
    pub plans: Vec<PlanEntry>,
    /// Messages that did not decode, and inputs the node refused that are not goals.
    pub skipped: Vec<Skipped>,
    /// Messages read from the bag.
    pub messages: usize,
}

/// Why a bag cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The bag cannot be read.
    #[error(transparent)]
    Bag(#[from] bag::BagError),
    /// A known topic carries another type.
    #[error("topic '{topic}' has type '{found}', expected '{expected}'")]
    UnexpectedType {
        /// The topic.
        topic: String,
        /// Its recorded type.
        found: String,
        /// The type the node subscribes with.
        expected: &'static str,
    },
    /// The async runtime could not start.
    #[error("runtime: {0}")]
    Runtime(String),
}

impl ReplayError {
    /// A stable machine-readable code for JSON output.
    pub fn code(&self) -> &'static str {
        match self {
            ReplayError::Bag(e) => e.code(),
            ReplayError::UnexpectedType { .. } => "unexpected_type",
            ReplayError::Runtime(_) => "runtime",
        }
    }
}

/// The inputs the node subscribes to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Input {
    Map,
    Goal,
    InitialPose,
    Tf,
    TfStatic,
}

impl Input {
    fn of(topic: &str) -> Option<(Input, &'static str)> {
        match topic.rsplit('/').next().unwrap_or(topic) {
            "map" => Some((Input::Map, "nav_msgs/msg/OccupancyGrid")),
            "goal_pose" => Some((Input::Goal, "geometry_msgs/msg/PoseStamped")),
            "initialpose" => Some((
                Input::InitialPose,
                "geometry_msgs/msg/PoseWithCovarianceStamped",
            )),
            "tf" => Some((Input::Tf, "tf2_msgs/msg/TFMessage")),
            "tf_static" => Some((Input::TfStatic, "tf2_msgs/msg/TFMessage")),
            _ => None,
        }
    }
}

/// Checks every known topic's type before anything is replayed.
fn check_types(bag: &Bag) -> Result<(), ReplayError> {
    for m in &bag.messages {
        if let Some((_, expected)) = Input::of(&m.topic) {
            if m.msgtype != expected {
                return Err(ReplayError::UnexpectedType {
                    topic: m.topic.clone(),
                    found: m.msgtype.clone(),
                    expected,
                });
            }
        }
    }
    Ok(())
}

/// Replays `bag` with the node parameters `params`.
pub fn replay(bag: &Bag, mut params: NodeParams) -> Result<ReplayReport, ReplayError> {
    check_types(bag)?;
    // The wall-time budget would make the answer depend on the machine.
    params
        .set("time_budget_s", &ParamValue::Double(0.0))
        .map_err(|e| ReplayError::Runtime(e.to_string()))?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .build()
        .map_err(|e| ReplayError::Runtime(e.to_string()))?;
    rt.block_on(run(bag, params))
}

async fn run(bag: &Bag, params: NodeParams) -> Result<ReplayReport, ReplayError> {
    let (events_tx, mut events_rx) = mpsc::unbounded_channel();
    let log = Logger {
        handle: None,
        level: LogLevel::Error,
        name: "tql_planner replay".into(),
    };
    let params = Arc::new(Mutex::new(params));
    let mut state = NodeState::new(params, log, Arc::new(AtomicBool::new(true)), events_tx);
    state.report_times = false;
    let pubs = Publishers::Collect(Mutex::new(Vec::new()));
    let mut report = ReplayReport {
        plans: Vec::new(),
        skipped: Vec::new(),
        messages: bag.messages.len(),
    };
    let mut map_time: Option<u64> = None;
    for m in &bag.messages {
        let Some((input, _)) = Input::of(&m.topic) else {
            continue;
        };
        state.sim_time = Some(Time::from_nanos(m.log_time_ns));
        let map_before = state.map.as_ref().map(|s| Arc::as_ptr(&s.grid));
        let mut goal_xy = None;
        if let Err(reason) = feed(&mut state, &pubs, input, m, &mut goal_xy).await {
            report.skipped.push(Skipped {
                time_ns: m.log_time_ns,
                topic: m.topic.clone(),
                reason,
            });
            continue;
        }
        if state.map.as_ref().map(|s| Arc::as_ptr(&s.grid)) != map_before {
            map_time = Some(m.log_time_ns);
        }
        let query = state.active.as_ref().map(|a| a.query);
        // The node's inputs come a second or so apart, time for a cache completion to come
        // back before the next: replay waits for it, so that the next input finds it as the node
        // does (a held goal's replan answers from the completed layer).
        while state.active.is_some() || state.pending_completions > 0 {
            match events_rx.recv().await {
                Some(Event::Progress(..)) => {} // progress is not part of the answer
                Some(ev) => state.on_event(&pubs, ev).await,
                None => break,
            }
        }
        let outputs = pubs.take_collected();
        let mut last_path = None;
        for out in outputs {
            match out {
                Output::Plan(p) => last_path = Some(p),
                Output::Markers => {}
                Output::Status(st) => {
                    let Some(state_name) = terminal(&st) else {
                        continue;
                    };
                    if input != Input::Goal && state_name == "REJECTED" {
                        report.skipped.push(Skipped {
                            time_ns: m.log_time_ns,
                            topic: m.topic.clone(),
                            reason: st.message.clone(),
                        });
                        continue;
                    }
                    let entry = entry(
                        &state,
                        m.log_time_ns,
                        map_time,
                        state_name,
                        &st,
                        query,
                        goal_xy,
                        input == Input::Map,
                        last_path.take(),
                    );
                    report.plans.push(entry);
                }
            }
        }
    }
    Ok(report)
}

/// Hands one message to the node's handler for its topic; `Err` when it does not decode.
async fn feed(
    state: &mut NodeState,
    pubs: &Publishers,
    input: Input,
    m: &BagMessage,
    goal_xy: &mut Option<[f64; 2]>,
) -> Result<(), String> {
    let bad = |e: bag::DecodeError| format!("message does not decode as {}: {e}", m.msgtype);
    match input {
        Input::Map => {
            let msg: OccupancyGrid = bag::decode(&m.data).map_err(bad)?;
            state.on_map(pubs, &msg).await;
        }
        Input::Goal => {
            let msg: PoseStamped = bag::decode(&m.data).map_err(bad)?;
            *goal_xy = Some([msg.pose.position.x, msg.pose.position.y]);
            state.on_goal(pubs, msg).await;
        }
        Input::InitialPose => {
            let msg: PoseWithCovarianceStamped = bag::decode(&m.data).map_err(bad)?;
            state.on_initial_pose(pubs, msg).await;
        }
        Input::Tf | Input::TfStatic => {
            let msg: TFMessage = bag::decode(&m.data).map_err(bad)?;
            state.tf.insert(&msg.transforms, input == Input::TfStatic);
        }
    }
    Ok(())
}

fn terminal(st: &PlannerStatus) -> Option<&'static str> {
    match st.state {
        PlannerStatus::SUCCEEDED => Some("SUCCEEDED"),
        PlannerStatus::FAILED => Some("FAILED"),
        PlannerStatus::REJECTED => Some("REJECTED"),
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn entry(
    state: &NodeState,
    time_ns: u64,
    map_time_ns: Option<u64>,
    state_name: &'static str,
    st: &PlannerStatus,
    query: Option<crate::core::planner::Query>,
    goal_xy: Option<[f64; 2]>,
    replan: bool,
    path: Option<Path>,
) -> PlanEntry {
    let frame = state.map.as_ref().map(|m| &m.frame);
    let centre = |c| frame.map(|f| f.centre(c)).map(|(x, y)| [x, y]);
    let (start, goal) = match query {
        Some(q) => (centre(q.start), centre(q.goal)),
        None => (None, goal_xy),
    };
    let succeeded = state_name == "SUCCEEDED";
    let cells = match (&state.plan, &state.map, succeeded) {
        (Some(p), Some(m), true) => p
            .path
            .iter()
            .map(|c| {
                let c = m.grid.coord(*c);
                [c.x, c.y]
            })
            .collect(),
        _ => Vec::new(),
    };
    let points = path
        .as_ref()
        .filter(|_| succeeded)
        .map(|p| {
            p.poses
                .iter()
                .map(|q| [q.pose.position.x, q.pose.position.y])
                .collect()
        })
        .unwrap_or_default();
    let len = |v: i32| u32::try_from(v).ok();
    PlanEntry {
        goal_time_ns: time_ns,
        map_time_ns,
        goal,
        start,
        state: state_name,
        cells,
        path: points,
        path_length: if succeeded { len(st.path_length) } else { None },
        optimal_length: len(st.optimal_length),
        path_cost: (succeeded && st.path_cost >= 0.0).then_some(st.path_cost),
        optimal_cost: (st.optimal_cost >= 0.0).then_some(st.optimal_cost),
        episodes: st.episode,
        replan,
        message: st.message.clone(),
        msg: path.filter(|_| succeeded),
    }
}
