//! `tql_planner_node`: maps and goals in, paths, Q-value markers and status out.
//!
//! One tokio task owns all state and selects over the subscriptions, the `get_plan` service,
//! finished learning jobs and parameter changes. Learning runs on tokio's blocking pool, so the
//! node stays responsive; a new goal cancels the job in progress (the latest goal wins).

use super::args::{LogLevel, RosArgs};
use super::convert::{self, MapFrame, MarkerCaps};
use super::jobs::{self, JobInput, JobOutput};
use super::msgs::builtin_interfaces::Time;
use super::msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use super::msgs::nav_msgs::{GetPlanRequest, GetPlanResponse, OccupancyGrid, Path};
use super::msgs::rosgraph_msgs::Clock;
use super::msgs::std_msgs::Header;
use super::msgs::tf2_msgs::TFMessage;
use super::msgs::tql_planner::PlannerStatus;
use super::msgs::visualization_msgs::MarkerArray;
use super::names::Resolver;
use super::params::{declared, NodeParams};
use super::tf::TfBuffer;
use crate::core::cell::{CellId, Coord};
use crate::core::episodes::EpisodeReport;
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::core::planner::Query;
use crate::core::qtable::QTable;
use crate::core::transfer::penalize_moves_into;
use crate::settings::ParamValue;
use futures::StreamExt;
use ros2_client::qos::{Durability, History};
use ros2_client::{
    rosout, Context, ContextOptions, MessageTypeName, Name, Node, NodeLoggingHandle, NodeName,
    NodeOptions, ParameterValue, Publisher, QosProfile, ServiceMapping, ServiceTypeName,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::mpsc;

/// Why the node could not start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// A parameter file or `-p` value was refused.
    #[error("parameters: {0}")]
    Parameters(String),
    /// A name or namespace is invalid.
    #[error("{0}")]
    Name(#[from] super::names::NameError),
    /// DDS or node creation failed.
    #[error("ROS 2 setup failed: {0}")]
    Setup(String),
    /// `map_yaml` could not be loaded.
    #[error("map_yaml: {0}")]
    MapYaml(String),
}

fn setup<E: std::fmt::Debug>(e: E) -> NodeError {
    NodeError::Setup(format!("{e:?}"))
}

/// Builds the node's parameters: defaults, then `--params-file`s in order, then `-p`s.
pub fn load_params(
    args: &RosArgs,
    node_name: &str,
) -> Result<(NodeParams, Vec<String>), NodeError> {
    let mut p = NodeParams::default();
    let mut ignored = Vec::new();
    for file in &args.params_files {
        let text = std::fs::read_to_string(file)
            .map_err(|e| NodeError::Parameters(format!("{}: {e}", file.display())))?;
        ignored.extend(
            p.apply_params_file(&text, node_name)
                .map_err(|e| NodeError::Parameters(format!("{}: {e}", file.display())))?,
        );
    }
    for (name, value) in &args.params {
        p.set(name, value)
            .map_err(|e| NodeError::Parameters(e.to_string()))?;
    }
    Ok((p, ignored))
}

fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(d) => ParameterValue::Double(*d),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
    }
}

fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        _ => return None,
    })
}

/// Logs to stderr and `/rosout` at or above the chosen level.
struct Logger {
    handle: Arc<NodeLoggingHandle>,
    level: LogLevel,
    name: String,
}

impl Logger {
    fn log(&self, level: LogLevel, msg: &str) {
        if level < self.level {
            return;
        }
        let (tag, ros) = match level {
            LogLevel::Debug => ("DEBUG", ros2_client::log::LogLevel::Debug),
            LogLevel::Info => ("INFO", ros2_client::log::LogLevel::Info),
            LogLevel::Warn => ("WARN", ros2_client::log::LogLevel::Warn),
            LogLevel::Error => ("ERROR", ros2_client::log::LogLevel::Error),
            LogLevel::Fatal => ("FATAL", ros2_client::log::LogLevel::Fatal),
        };
        eprintln!("[{tag}] [{}]: {msg}", self.name);
        rosout!(*self.handle, ros, "{}", msg);
    }
    fn info(&self, msg: &str) {
        self.log(LogLevel::Info, msg);
    }
    fn warn(&self, msg: &str) {
        self.log(LogLevel::Warn, msg);
    }
}

/// The map as the node holds it.
struct MapState {
    frame: MapFrame,
    occupancy: OccupancyMap,
    grid: Arc<Grid>,
}

/// The plan the node holds, for replanning when the map changes.
struct PlanState {
    query: Query,
    goal_yaw: f64,
    q_table: QTable,
    path: Vec<CellId>,
}

/// What a running job is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum JobKind {
    Goal,
    Replan { new_obstacles: usize },
}

struct ActiveJob {
    id: u64,
    cancel: Arc<AtomicBool>,
    kind: JobKind,
    query: Query,
    goal_yaw: f64,
}

enum Event {
    Progress(u64, EpisodeReport),
    Done(u64, Box<JobOutput>),
}

struct Publishers {
    plan: Publisher<Path>,
    markers: Publisher<MarkerArray>,
    status: Publisher<PlannerStatus>,
}

/// A start or goal pose in some frame.
struct FramedPose {
    frame: String,
    x: f64,
    y: f64,
    yaw: f64,
}

impl FramedPose {
    fn of(p: &PoseStamped) -> FramedPose {
        FramedPose {
            frame: p.header.frame_id.trim_start_matches('/').to_string(),
            x: p.pose.position.x,
            y: p.pose.position.y,
            yaw: p.pose.orientation.yaw(),
        }
    }
    fn finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }
}

struct NodeState {
    params: Arc<Mutex<NodeParams>>,
    log: Logger,
    map: Option<MapState>,
    plan: Option<PlanState>,
    active: Option<ActiveJob>,
    next_job: u64,
    tf: TfBuffer,
    initial_pose: Option<FramedPose>,
    sim_time: Option<Time>,
    use_sim_time: Arc<AtomicBool>,
    events: mpsc::UnboundedSender<Event>,
    last_replan_episodes: u32,
    /// Parameters as last logged.
    announced: NodeParams,
}

fn wall_time() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_secs_f64(d.as_secs_f64())
}

impl NodeState {
    fn params(&self) -> NodeParams {
        match self.params.lock() {
            Ok(p) => p.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    fn now(&self) -> Time {
        match (self.use_sim_time.load(Ordering::Relaxed), self.sim_time) {
            (true, Some(t)) => t,
            _ => wall_time(),
        }
    }

    fn header(&self, frame: &str) -> Header {
        Header {
            stamp: self.now(),
            frame_id: frame.to_string(),
        }
    }

    fn status(&self, state: u8, message: &str) -> PlannerStatus {
        PlannerStatus {
            stamp: self.now(),
            state,
            method: self.params().settings.learning.method.name().to_string(),
            episode: 0,
            episode_steps: 0,
            path_length: self.plan.as_ref().map_or(-1, |p| p.path.len() as i32 - 1),
            optimal_length: -1,
            converged: false,
            replan_episodes: self.last_replan_episodes,
            message: message.to_string(),
        }
    }

    /// A refused input: status REJECTED and a warning, state unchanged.
    async fn reject(&self, pubs: &Publishers, message: &str) {
        self.log.warn(message);
        let _ = pubs
            .status
            .async_publish(self.status(PlannerStatus::REJECTED, message))
            .await;
    }

    /// `pose` in the global frame (through TF when it is in another frame).
    fn to_global(&self, pose: &FramedPose) -> Result<(f64, f64, f64), String> {
        let p = self.params();
        if pose.frame.is_empty() || pose.frame == p.global_frame {
            return Ok((pose.x, pose.y, pose.yaw));
        }
        let now = self.now().as_secs_f64();
        let t = self
            .tf
            .lookup(&p.global_frame, &pose.frame, now, p.transform_tolerance)
            .map_err(|e| {
                format!(
                    "cannot transform from '{}' to '{}': {e}",
                    pose.frame, p.global_frame
                )
            })?;
        let q = t.apply([pose.x, pose.y, 0.0]);
        Ok((q[0], q[1], pose.yaw + t.yaw()))
    }

    /// The robot's start: TF first, then the last `initialpose`.
    fn robot_start(&self) -> Result<(f64, f64), String> {
        let p = self.params();
        let now = self.now().as_secs_f64();
        let tf_err = match self.tf.lookup(
            &p.global_frame,
            &p.robot_base_frame,
            now,
            p.transform_tolerance,
        ) {
            Ok(t) => {
                let o = t.apply([0.0; 3]);
                return Ok((o[0], o[1]));
            }
            Err(e) => e,
        };
        match &self.initial_pose {
            Some(ip) => self.to_global(ip).map(|(x, y, _)| (x, y)),
            None => Err(format!(
                "no start: no transform {} -> {} ({tf_err}) and no initialpose received",
                p.global_frame, p.robot_base_frame
            )),
        }
    }

    /// Resolves world start and goal positions into a query on the current map.
    fn query(
        &self,
        start: (f64, f64),
        goal: (f64, f64),
        tolerance_m: f64,
    ) -> Result<Query, String> {
        let map = self.map.as_ref().ok_or("no map received yet")?;
        let cell = |(x, y): (f64, f64), what: &str| {
            map.frame
                .cell_of(x, y)
                .ok_or_else(|| format!("{what} ({x:.3}, {y:.3}) is outside the map"))
        };
        let s = cell(start, "start")?;
        let g = cell(goal, "goal")?;
        let free = |c: Coord| map.grid.cell(c).is_some_and(|id| !map.grid.is_blocked(id));
        if !free(s) {
            return Err(format!(
                "start ({:.3}, {:.3}) is in an obstacle",
                start.0, start.1
            ));
        }
        let snapped = jobs::snap_to_free(&map.grid, g, tolerance_m / map.frame.resolution)
            .ok_or_else(|| format!("goal ({:.3}, {:.3}) is in an obstacle", goal.0, goal.1))?;
        Ok(Query {
            start: s,
            goal: snapped,
        })
    }

    fn start_job(
        &mut self,
        query: Query,
        goal_yaw: f64,
        kind: JobKind,
        warm: Option<QTable>,
    ) -> Option<Publishers> {
        let map = self.map.as_ref()?;
        if let Some(old) = self.active.take() {
            old.cancel.store(true, Ordering::Relaxed);
        }
        self.next_job += 1;
        let id = self.next_job;
        let cancel = Arc::new(AtomicBool::new(false));
        let params = self.params();
        let input = JobInput {
            grid: Arc::clone(&map.grid),
            query,
            settings: params.settings.clone(),
            warm,
        };
        let events = self.events.clone();
        let flag = Arc::clone(&cancel);
        let every = params.status_every_episodes.max(1) as u32;
        tokio::task::spawn_blocking(move || {
            let progress_events = events.clone();
            // Every `every` episodes, and at most ten times a second, so that fast learners
            // cannot flood the node with status messages.
            let mut last = None::<std::time::Instant>;
            let mut progress = |r: &EpisodeReport| {
                let due = last.is_none_or(|t| t.elapsed() >= std::time::Duration::from_millis(100));
                if (r.episode.is_multiple_of(every) || r.episode == 1) && due {
                    last = Some(std::time::Instant::now());
                    let _ = progress_events.send(Event::Progress(id, r.clone()));
                }
            };
            let out = jobs::run(input, &flag, &mut progress);
            let _ = events.send(Event::Done(id, Box::new(out)));
        });
        self.active = Some(ActiveJob {
            id,
            cancel,
            kind,
            query,
            goal_yaw,
        });
        None
    }

    async fn on_goal(&mut self, pubs: &Publishers, msg: PoseStamped) {
        let goal = FramedPose::of(&msg);
        if !goal.finite() {
            return self
                .reject(pubs, "goal rejected: pose is not finite (NaN or inf)")
                .await;
        }
        let (gx, gy, gyaw) = match self.to_global(&goal) {
            Ok(g) => g,
            Err(e) => return self.reject(pubs, &format!("goal rejected: {e}")).await,
        };
        let start = match self.robot_start() {
            Ok(s) => s,
            Err(e) => return self.reject(pubs, &format!("goal rejected: {e}")).await,
        };
        let tolerance = self.params().goal_tolerance;
        let query = match self.query(start, (gx, gy), tolerance) {
            Ok(q) => q,
            Err(e) => return self.reject(pubs, &format!("goal rejected: {e}")).await,
        };
        self.log.info(&format!(
            "new goal: cell {} from cell {}",
            query.goal, query.start
        ));
        self.last_replan_episodes = 0;
        self.start_job(query, gyaw, JobKind::Goal, None);
        let mut st = self.status(PlannerStatus::LEARNING, "learning a plan for the new goal");
        st.path_length = -1;
        let _ = pubs.status.async_publish(st).await;
    }

    async fn on_map(&mut self, pubs: &Publishers, msg: OccupancyGrid) {
        let params = self.params();
        let frame_id = msg.header.frame_id.trim_start_matches('/');
        if !frame_id.is_empty() && frame_id != params.global_frame {
            let m = format!(
                "map rejected: frame '{frame_id}' is not global_frame '{}'",
                params.global_frame
            );
            return self.reject(pubs, &m).await;
        }
        let occupancy = match convert::occupancy_from_msg(&msg) {
            Ok(o) => o,
            Err(e) => return self.reject(pubs, &format!("map rejected: {e}")).await,
        };
        self.take_map(pubs, MapFrame::from_info(&msg.info), occupancy)
            .await;
    }

    fn build_grid(&self, occupancy: &OccupancyMap) -> Result<Grid, String> {
        let p = self.params();
        let mut gp = p.settings.grid.clone();
        gp.robot_radius_cells = p.radius_cells(occupancy.resolution);
        occupancy.to_grid(&gp).map_err(|e| e.to_string())
    }

    async fn take_map(&mut self, pubs: &Publishers, frame: MapFrame, occupancy: OccupancyMap) {
        let grid = match self.build_grid(&occupancy) {
            Ok(g) => g,
            Err(e) => return self.reject(pubs, &format!("map rejected: {e}")).await,
        };
        let same_geometry = self
            .map
            .as_ref()
            .is_some_and(|m| m.frame.same_geometry(&frame));
        if same_geometry
            && self
                .map
                .as_ref()
                .is_some_and(|m| m.occupancy.data == occupancy.data)
        {
            return; // an unchanged map changes nothing
        }
        let new_obstacles: Vec<CellId> = match (&self.map, same_geometry) {
            (Some(old), true) => (0..grid.len() as u32)
                .map(CellId)
                .filter(|c| grid.is_blocked(*c) && !old.grid.is_blocked(*c))
                .collect(),
            _ => Vec::new(),
        };
        self.log.info(&format!(
            "map {}x{} at {:.4} m/cell ({} free cells){}",
            frame.width,
            frame.height,
            frame.resolution,
            grid.free_count(),
            if same_geometry {
                format!(", {} new obstacle cells", new_obstacles.len())
            } else {
                String::new()
            }
        ));
        let grid = Arc::new(grid);
        let received = format!("map {}x{} received", frame.width, frame.height);
        self.map = Some(MapState {
            frame,
            occupancy,
            grid: Arc::clone(&grid),
        });
        if self.active.is_none() {
            let _ = pubs
                .status
                .async_publish(self.status(PlannerStatus::IDLE, &received))
                .await;
        }
        if !same_geometry {
            // Size, resolution or origin changed: start afresh.
            self.plan = None;
            let target = self.active.as_ref().map(|a| (a.query, a.goal_yaw));
            if let Some((query, yaw)) = target {
                self.replan_cold(pubs, query, yaw, "map geometry changed")
                    .await;
            }
            return;
        }
        let Some(plan) = &self.plan else { return };
        let near_path = |c: &CellId| {
            let p = grid.coord(*c);
            plan.path.iter().any(|q| {
                let q = grid.coord(*q);
                (q.x - p.x).abs() <= 1 && (q.y - p.y).abs() <= 1
            })
        };
        if !new_obstacles.iter().any(near_path) {
            return;
        }
        // The design's key feature: keep the Q-table, apply formula 5 to the moves into the new
        // obstacles, and re-learn from there.
        let mut q = plan.q_table.clone();
        let r_b = self.params().settings.learning.r_b;
        penalize_moves_into(&grid, &mut q, &new_obstacles, r_b);
        let (query, yaw) = (plan.query, plan.goal_yaw);
        self.log.info(&format!(
            "{} new obstacle cells on or near the path: replanning with the kept Q-table",
            new_obstacles.len()
        ));
        match crate::core::planner::resolve(&grid, query) {
            Ok(_) => {
                self.start_job(
                    query,
                    yaw,
                    JobKind::Replan {
                        new_obstacles: new_obstacles.len(),
                    },
                    Some(q),
                );
                let st = self.status(PlannerStatus::LEARNING, "replanning after a map change");
                let _ = pubs.status.async_publish(st).await;
            }
            Err(e) => {
                self.plan = None;
                let m = format!("replan impossible after the map change: {e}");
                self.log.warn(&m);
                let _ = pubs
                    .status
                    .async_publish(self.status(PlannerStatus::FAILED, &m))
                    .await;
            }
        }
    }

    async fn replan_cold(&mut self, pubs: &Publishers, query: Query, yaw: f64, why: &str) {
        let Some(map) = &self.map else { return };
        match crate::core::planner::resolve(&map.grid, query) {
            Ok(_) => {
                self.start_job(query, yaw, JobKind::Goal, None);
                let st = self.status(
                    PlannerStatus::LEARNING,
                    &format!("replanning from scratch: {why}"),
                );
                let _ = pubs.status.async_publish(st).await;
            }
            Err(e) => {
                let m = format!("cannot replan ({why}): {e}");
                self.log.warn(&m);
                let _ = pubs
                    .status
                    .async_publish(self.status(PlannerStatus::FAILED, &m))
                    .await;
            }
        }
    }

    async fn on_event(&mut self, pubs: &Publishers, event: Event) {
        match event {
            Event::Progress(id, r) => {
                if self.active.as_ref().is_some_and(|a| a.id == id) {
                    let mut st = self.status(PlannerStatus::LEARNING, "learning");
                    st.episode = r.episode;
                    st.episode_steps = r.steps;
                    st.path_length = r.greedy_length.map_or(-1, |l| l as i32);
                    let _ = pubs.status.async_publish(st).await;
                }
            }
            Event::Done(id, out) => {
                let Some(active) = self.active.take_if(|a| a.id == id) else {
                    return; // preempted by a newer goal
                };
                self.finish(pubs, active, *out).await;
            }
        }
    }

    async fn finish(&mut self, pubs: &Publishers, job: ActiveJob, out: JobOutput) {
        let plan = match out.result {
            Ok(p) => p,
            Err(e) => {
                let m = format!("planning failed: {e}");
                self.log.warn(&m);
                let _ = pubs
                    .status
                    .async_publish(self.status(PlannerStatus::FAILED, &m))
                    .await;
                return;
            }
        };
        let Some(map) = &self.map else { return };
        let Some(path) = plan.learning.path.clone() else {
            return;
        };
        let params = self.params();
        let header = self.header(&params.global_frame);
        let msg = convert::path_msg(
            &map.frame,
            &map.grid,
            path.cells(),
            header.clone(),
            Some(job.goal_yaw),
        );
        let _ = pubs.plan.async_publish(msg).await;
        let caps = MarkerCaps {
            cells: params.max_marker_cells as usize,
            arrows: params.max_marker_arrows as usize,
        };
        let markers = convert::q_markers(&map.frame, &map.grid, &plan.q_table, caps, header);
        let _ = pubs.markers.async_publish(markers).await;
        if let JobKind::Replan { .. } = job.kind {
            self.last_replan_episodes = plan.learning.episodes;
        }
        self.plan = Some(PlanState {
            query: job.query,
            goal_yaw: job.goal_yaw,
            q_table: plan.q_table,
            path: path.cells().to_vec(),
        });
        let l = &plan.learning;
        let what = match job.kind {
            JobKind::Goal => "plan".to_string(),
            JobKind::Replan { new_obstacles } => {
                format!("replan after {new_obstacles} new obstacle cells")
            }
        };
        let message = format!(
            "{what}: {} moves (A*: {}), {} after {} episodes, {:.1} ms",
            path.moves(),
            out.optimal_length.map_or("?".into(), |o| o.to_string()),
            if l.converged() {
                "converged"
            } else {
                "not converged"
            },
            l.episodes,
            out.learn_ms
        );
        self.log.info(&message);
        let mut st = self.status(PlannerStatus::SUCCEEDED, &message);
        st.episode = l.episodes;
        st.episode_steps = l.episode_lengths.last().copied().unwrap_or(0);
        st.path_length = path.moves() as i32;
        st.optimal_length = out.optimal_length.map_or(-1, |o| o as i32);
        st.converged = l.converged();
        let _ = pubs.status.async_publish(st).await;
    }

    /// The query of a `get_plan` request: its start if it names a frame, else the robot's.
    fn service_query(&self, req: &GetPlanRequest) -> Result<(JobInput, f64), String> {
        let goal = FramedPose::of(&req.goal);
        let start = FramedPose::of(&req.start);
        if !goal.finite() || !start.finite() || !req.tolerance.is_finite() || req.tolerance < 0.0 {
            return Err("request has a non-finite pose or a negative tolerance".into());
        }
        let (gx, gy, gyaw) = self.to_global(&goal)?;
        let s = if start.frame.is_empty() {
            self.robot_start()?
        } else {
            let (x, y, _) = self.to_global(&start)?;
            (x, y)
        };
        let query = self.query(s, (gx, gy), req.tolerance as f64)?;
        let map = self.map.as_ref().ok_or("no map received yet")?;
        Ok((
            JobInput {
                grid: Arc::clone(&map.grid),
                query,
                settings: self.params().settings.clone(),
                warm: None,
            },
            gyaw,
        ))
    }

    fn on_parameter(&mut self, name: &str) {
        let p = self.params();
        if p.get(name) == self.announced.get(name) {
            return; // the spinner re-applies declared values at start
        }
        self.log
            .info(&format!("parameter '{name}' set to {:?}", p.get(name)));
        self.announced = p.clone();
        if [
            "occupied_threshold",
            "allow_unknown",
            "connectivity",
            "robot_radius",
        ]
        .contains(&name)
        {
            if let Some(map) = &self.map {
                match self.build_grid(&map.occupancy) {
                    Ok(g) => {
                        let frame = map.frame.clone();
                        let occupancy = map.occupancy.clone();
                        self.map = Some(MapState {
                            frame,
                            occupancy,
                            grid: Arc::new(g),
                        });
                        self.plan = None;
                    }
                    Err(e) => self.log.warn(&format!("grid not rebuilt: {e}")),
                }
            }
        }
    }
}

fn qos(reliable: bool, transient_local: bool, depth: usize) -> QosProfile {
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

/// Runs the node until SIGINT or SIGTERM.
pub async fn run(args: RosArgs, domain_id: u16) -> Result<(), NodeError> {
    let node_name = args
        .node_name
        .clone()
        .unwrap_or_else(|| "tql_planner".to_string());
    let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
    let resolver = Resolver::new(&namespace, &node_name, &args.remaps)?;
    let (params, ignored) = load_params(&args, &node_name)?;
    let shared = Arc::new(Mutex::new(params.clone()));
    let (param_tx, mut param_rx) = mpsc::unbounded_channel::<String>();
    let mut options = NodeOptions::new().enable_rosout(true);
    for (name, _) in declared() {
        if let Some(v) = params.get(name) {
            options = options.declare_parameter(name, to_ros(&v));
        }
    }
    let validator_params = Arc::clone(&shared);
    let action_params = Arc::clone(&shared);
    let use_sim_time = Arc::new(AtomicBool::new(false));
    let sim_flag = Arc::clone(&use_sim_time);
    options = options
        .parameter_validator(Box::new(move |name, value| {
            let v = from_ros(value).ok_or_else(|| format!("unsupported type for '{name}'"))?;
            let mut trial = validator_params
                .lock()
                .map_err(|_| "internal lock error".to_string())?
                .clone();
            trial.set(name, &v).map_err(|e| e.to_string())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            if name == "use_sim_time" {
                sim_flag.store(
                    matches!(value, ParameterValue::Boolean(true)),
                    Ordering::Relaxed,
                );
                return Ok(());
            }
            let v = from_ros(value).ok_or_else(|| format!("unsupported type for '{name}'"))?;
            action_params
                .lock()
                .map_err(|_| "internal lock error".to_string())?
                .set(name, &v)
                .map_err(|e| e.to_string())?;
            let _ = param_tx.send(name.to_string());
            Ok(())
        }));
    let context =
        Context::with_options(ContextOptions::new().domain_id(domain_id)).map_err(setup)?;
    let mut node = context
        .new_node(
            NodeName::new(resolver.namespace(), &node_name).map_err(setup)?,
            options,
        )
        .map_err(setup)?;
    if params.use_sim_time {
        node.set_parameter("use_sim_time", ParameterValue::Boolean(true))
            .map_err(NodeError::Parameters)?;
        use_sim_time.store(true, Ordering::Relaxed);
    }
    let log = Logger {
        handle: Arc::new(node.logging_handle()),
        level: args.log_level.unwrap_or(LogLevel::Info),
        name: node.fully_qualified_name(),
    };
    for name in ignored {
        log.warn(&format!(
            "parameter '{name}' in a parameters file is not declared by this node; ignored"
        ));
    }
    let name = |n: &str| -> Result<Name, NodeError> {
        let abs = resolver.resolve(n)?;
        Name::parse(&abs).map_err(setup)
    };
    let topic = |node: &Node, n: &str, pkg: &str, ty: &str, q: &QosProfile| {
        node.create_topic(&name(n)?, MessageTypeName::new(pkg, ty), q)
            .map_err(setup)
    };
    let latched = qos(true, true, 1);
    let reliable = qos(true, false, 10);
    let map_topic = topic(&node, "map", "nav_msgs", "OccupancyGrid", &latched)?;
    let map_sub = node
        .create_subscription::<OccupancyGrid>(&map_topic, None)
        .map_err(setup)?;
    let goal_topic = topic(
        &node,
        "goal_pose",
        "geometry_msgs",
        "PoseStamped",
        &reliable,
    )?;
    let goal_sub = node
        .create_subscription::<PoseStamped>(&goal_topic, None)
        .map_err(setup)?;
    let init_topic = topic(
        &node,
        "initialpose",
        "geometry_msgs",
        "PoseWithCovarianceStamped",
        &reliable,
    )?;
    let init_sub = node
        .create_subscription::<PoseWithCovarianceStamped>(&init_topic, None)
        .map_err(setup)?;
    let tf_topic = topic(
        &node,
        "/tf",
        "tf2_msgs",
        "TFMessage",
        &qos(true, false, 100),
    )?;
    let tf_sub = node
        .create_subscription::<TFMessage>(&tf_topic, None)
        .map_err(setup)?;
    let tf_static_topic = topic(
        &node,
        "/tf_static",
        "tf2_msgs",
        "TFMessage",
        &qos(true, true, 100),
    )?;
    let tf_static_sub = node
        .create_subscription::<TFMessage>(&tf_static_topic, None)
        .map_err(setup)?;
    let clock_topic = topic(
        &node,
        "/clock",
        "rosgraph_msgs",
        "Clock",
        &qos(false, false, 1),
    )?;
    let clock_sub = node
        .create_subscription::<Clock>(&clock_topic, None)
        .map_err(setup)?;
    let plan_topic = topic(&node, "plan", "nav_msgs", "Path", &latched)?;
    let markers_topic = topic(
        &node,
        "q_value_markers",
        "visualization_msgs",
        "MarkerArray",
        &latched,
    )?;
    let status_topic = topic(
        &node,
        "planner_status",
        "tql_planner",
        "PlannerStatus",
        &qos(true, false, 20),
    )?;
    let pubs = Publishers {
        plan: node.create_publisher(&plan_topic, None).map_err(setup)?,
        markers: node.create_publisher(&markers_topic, None).map_err(setup)?,
        status: node.create_publisher(&status_topic, None).map_err(setup)?,
    };
    let map_pub: Option<Publisher<OccupancyGrid>> = if params.map_yaml.is_empty() {
        None
    } else {
        Some(node.create_publisher(&map_topic, None).map_err(setup)?)
    };
    let service_qos = qos(true, false, 10);
    let server = Arc::new(
        node.create_server::<GetPlanRequest, GetPlanResponse>(
            ServiceMapping::Enhanced,
            &name("get_plan")?,
            &ServiceTypeName::new("nav_msgs", "GetPlan"),
            service_qos.clone(),
            service_qos,
        )
        .map_err(setup)?,
    );
    let spinner = node.spinner().map_err(setup)?;
    let spinner_task = tokio::spawn(spinner.spin());

    let (events_tx, mut events_rx) = mpsc::unbounded_channel();
    let mut state = NodeState {
        params: Arc::clone(&shared),
        log,
        map: None,
        plan: None,
        active: None,
        next_job: 0,
        tf: TfBuffer::default(),
        initial_pose: None,
        sim_time: None,
        use_sim_time,
        events: events_tx,
        last_replan_episodes: 0,
        announced: params.clone(),
    };
    if let Some(publisher) = &map_pub {
        let map = crate::io::load_map(std::path::Path::new(&params.map_yaml))
            .map_err(|e| NodeError::MapYaml(e.to_string()))?;
        let msg = convert::msg_from_occupancy(&map, &params.global_frame, state.now());
        let frame = MapFrame::from_info(&msg.info);
        let _ = publisher.async_publish(msg).await;
        state.take_map(&pubs, frame, map).await;
    }
    state.log.info(&format!(
        "ready: map {}, goals {}, plan {} (method {}, domain {domain_id})",
        resolver.resolve("map")?,
        resolver.resolve("goal_pose")?,
        resolver.resolve("plan")?,
        params.settings.learning.method.name()
    ));
    let _ = pubs
        .status
        .async_publish(state.status(PlannerStatus::IDLE, "ready"))
        .await;

    let mut service_cancels: Vec<Arc<AtomicBool>> = Vec::new();
    {
        let mut maps = std::pin::pin!(map_sub.async_stream());
        let mut goals = std::pin::pin!(goal_sub.async_stream());
        let mut inits = std::pin::pin!(init_sub.async_stream());
        let mut tfs = std::pin::pin!(tf_sub.async_stream());
        let mut tf_statics = std::pin::pin!(tf_static_sub.async_stream());
        let mut clocks = std::pin::pin!(clock_sub.async_stream());
        let mut requests = std::pin::pin!(server.receive_request_stream());
        // Both signal streams are made once: a signal that arrives while the loop body runs is
        // kept for the next poll (a fresh ctrl_c() future per iteration could miss it).
        let mut sigint = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())
            .map_err(|e| NodeError::Setup(e.to_string()))?;
        let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .map_err(|e| NodeError::Setup(e.to_string()))?;
        loop {
            tokio::select! {
                _ = sigint.recv() => break,
                _ = sigterm.recv() => break,
                Some(m) = maps.next() => match m {
                    Ok((msg, _)) => state.on_map(&pubs, msg).await,
                    Err(e) => state.reject(&pubs, &format!("map message could not be read: {e:?}")).await,
                },
                Some(g) = goals.next() => match g {
                    Ok((msg, _)) => state.on_goal(&pubs, msg).await,
                    Err(e) => state.reject(&pubs, &format!("goal message could not be read: {e:?}")).await,
                },
                Some(Ok((msg, _))) = inits.next() => {
                    let pose = FramedPose::of(&PoseStamped { header: msg.header.clone(), pose: msg.pose.pose });
                    if pose.finite() {
                        state.log.info(&format!("initial pose ({:.3}, {:.3}) in '{}'", pose.x, pose.y, pose.frame));
                        state.initial_pose = Some(pose);
                    } else {
                        state.reject(&pubs, "initialpose rejected: pose is not finite").await;
                    }
                }
                Some(Ok((msg, _))) = tfs.next() => {
                    state.tf.insert(&msg.transforms, false);
                }
                Some(Ok((msg, _))) = tf_statics.next() => {
                    state.tf.insert(&msg.transforms, true);
                }
                Some(Ok((msg, _))) = clocks.next() => state.sim_time = Some(msg.clock),
                Some(req) = requests.next() => {
                    let (req_id, req) = match req {
                        Ok(r) => r,
                        Err(e) => {
                            state.reject(&pubs, &format!("get_plan request could not be read: {e:?}")).await;
                            continue;
                        }
                    };
                    let params = state.params();
                    let header = state.header(&params.global_frame);
                    match state.service_query(&req) {
                        Err(e) => {
                            state.reject(&pubs, &format!("get_plan rejected: {e}")).await;
                            let _ = server.async_send_response(req_id, GetPlanResponse { plan: Path { header, poses: Vec::new() } }).await;
                        }
                        Ok((input, yaw)) => {
                            let cancel = Arc::new(AtomicBool::new(false));
                            service_cancels.retain(|c| Arc::strong_count(c) > 1);
                            service_cancels.push(Arc::clone(&cancel));
                            let Some(map) = &state.map else { continue };
                            let frame = map.frame.clone();
                            let server = Arc::clone(&server);
                            let handle = Arc::clone(&state.log.handle);
                            tokio::spawn(async move {
                                let grid = Arc::clone(&input.grid);
                                let out = tokio::task::spawn_blocking(move || jobs::run(input, &cancel, &mut |_| {})).await;
                                let poses = match out {
                                    Ok(JobOutput { result: Ok(plan), .. }) => plan.learning.path.map(|p| {
                                        convert::path_msg(&frame, &grid, p.cells(), header.clone(), Some(yaw)).poses
                                    }),
                                    Ok(JobOutput { result: Err(e), .. }) => {
                                        rosout!(*handle, ros2_client::log::LogLevel::Warn, "get_plan failed: {}", e);
                                        None
                                    }
                                    Err(_) => None,
                                };
                                let plan = Path { header, poses: poses.unwrap_or_default() };
                                if let Err(e) = server.async_send_response(req_id, GetPlanResponse { plan }).await {
                                    rosout!(*handle, ros2_client::log::LogLevel::Warn, "get_plan response not sent: {:?}", e);
                                }
                            });
                        }
                    }
                }
                Some(event) = events_rx.recv() => state.on_event(&pubs, event).await,
                Some(name) = param_rx.recv() => state.on_parameter(&name),
            }
        }
    }
    state.log.info("shutting down");
    if let Some(a) = &state.active {
        a.cancel.store(true, Ordering::Relaxed);
    }
    for c in &service_cancels {
        c.store(true, Ordering::Relaxed);
    }
    // Remove every endpoint and the participant explicitly, then give the DDS threads a moment
    // to tell the peers, so that they see the node leave instead of waiting for a lease timeout.
    drop((
        map_sub,
        goal_sub,
        init_sub,
        tf_sub,
        tf_static_sub,
        clock_sub,
        pubs,
        map_pub,
        state,
    ));
    drop(server);
    // RustDDS sends an endpoint's dispose from its event loop; let it run before the participant
    // goes (its own shutdown stops the loop right after queueing the disposes).
    tokio::time::sleep(std::time::Duration::from_millis(400)).await;
    node.stop_spinner();
    let _ = tokio::time::timeout(std::time::Duration::from_secs(2), spinner_task).await;
    drop(node);
    drop(context);
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    Ok(())
}
