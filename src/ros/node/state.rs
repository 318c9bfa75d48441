//! The node's shared state (map, held plan, running job, poses, publishers) and the handlers that only read or set it; a job's life is in `goal_pose.rs`, map intake in `map_intake.rs`.

use super::fleet::Robot;
use super::live::NodeLive;
pub(super) use super::publishers::{DdsPublishers, Output, Publishers, RobotPublishers};
use crate::core::cell::{CellId, Coord};
use crate::core::episodes::EpisodeReport;
use crate::core::escape;
use crate::core::goal_values::GoalValues;
use crate::core::grid::{Grid, GridParams};
use crate::core::maps::OccupancyMap;
use crate::core::planner::{FreshWork, Query};
use crate::core::qtable::QTable;
use crate::core::value_cache::{Completion, ValueCache};
use crate::ros::args::LogLevel;
use crate::ros::convert::MapFrame;
use crate::ros::jobs::{self, JobInput, JobOutput};
use crate::ros::lifecycle::{Lifecycle, Primary};
use crate::ros::msgs::builtin_interfaces::Time;
use crate::ros::msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use crate::ros::msgs::nav_msgs::{GetPlanRequest, Path};
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::params::NodeParams;
use crate::ros::tf::TfBuffer;
use ros2_client::{rosout, NodeLoggingHandle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::mpsc;

/// Logs to stderr and `/rosout` at or above the chosen level.
#[derive(Clone)]
pub(super) struct Logger {
    /// `/rosout`, absent offline.
    pub(super) handle: Option<Arc<NodeLoggingHandle>>,
    pub(super) level: LogLevel,
    pub(super) name: String,
}

impl Logger {
    pub(super) fn log(&self, level: LogLevel, msg: &str) {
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
        if let Some(handle) = &self.handle {
            rosout!(**handle, ros, "{}", msg);
        }
    }
    pub(super) fn info(&self, msg: &str) {
        self.log(LogLevel::Info, msg);
    }
    pub(super) fn warn(&self, msg: &str) {
        self.log(LogLevel::Warn, msg);
    }
}

/// The map as the node holds it.
pub(super) struct MapState {
    pub(super) frame: MapFrame,
    pub(super) occupancy: OccupancyMap,
    pub(super) grid: Arc<Grid>,
    /// What the grid was built with: a patch under other parameters builds it whole.
    pub(super) grid_params: GridParams,
}

/// The plan the node holds, for replanning when the map changes.
pub(super) struct PlanState {
    /// The map it was planned on (or, for its layer, last brought up to): the next change is
    /// taken from it, so no change between two maps is missed.
    pub(super) grid: Arc<Grid>,
    pub(super) query: Query,
    pub(super) goal_yaw: f64,
    pub(super) q_table: QTable,
    pub(super) path: Vec<CellId>,
    /// Whether the path converged: its values are then exact along it, and a replan may reuse it.
    pub(super) converged: bool,
    /// What the last fresh plan to this goal tested (bounds a replan's work).
    pub(super) fresh_work: Option<FreshWork>,
    /// The goal-rooted value layer (`replan_goal_values`), handed to the next replan.
    pub(super) goal_values: Option<GoalValues>,
}

/// What a running job is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum JobKind {
    Goal,
    Replan {
        new_obstacles: usize,
        changed: usize,
    },
}

pub(super) struct ActiveJob {
    pub(super) id: u64,
    pub(super) cancel: Arc<AtomicBool>,
    pub(super) kind: JobKind,
    pub(super) query: Query,
    pub(super) goal_yaw: f64,
    /// The map the job plans on.
    pub(super) grid: Arc<Grid>,
}

pub(super) enum Event {
    Progress(u64, EpisodeReport),
    Done(u64, Box<JobOutput>),
    /// What an action goal's planning produced, to publish as the `goal_pose` path does.
    Publish(Box<ActionOutput>),
    /// A cached goal's layer, completed off the executor (cells processed, milliseconds), to
    /// put into its entry.
    Completed(Box<Completion>, u64, f64),
    /// What a fleet robot's `goal_pose` plan learned, for the goal-value cache.
    Learned(Box<crate::core::value_cache::CachedGoal>),
}

/// An action goal's plan: the path for `plan` (as planner_server does), its Q-value markers and
/// its `planner_status`.
pub(super) struct ActionOutput {
    /// The path, when one was found.
    pub(super) path: Option<Path>,
    /// The Q-value markers of the learned table.
    pub(super) markers: Option<MarkerArray>,
    /// SUCCEEDED or FAILED, with the plan's figures.
    pub(super) status: PlannerStatus,
    /// Whether the goal learned from a kept table after new obstacles (a replan).
    pub(super) replan: bool,
    /// The fleet robot it is for (`None`: the node's own robot).
    pub(super) robot: Option<usize>,
}

/// Why world positions do not make a query on the current map.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub(super) enum QueryError {
    /// No map yet.
    #[error("no map received yet")]
    NoMap,
    /// The start position is not on the map.
    #[error("start ({:.3}, {:.3}) is outside the map", .0.0, .0.1)]
    StartOutside((f64, f64)),
    /// The goal position is not on the map.
    #[error("goal ({:.3}, {:.3}) is outside the map", .0.0, .0.1)]
    GoalOutside((f64, f64)),
    /// The start cell is blocked.
    #[error("start ({:.3}, {:.3}) is in an obstacle", .0.0, .0.1)]
    StartOccupied((f64, f64)),
    /// No free cell within the goal tolerance.
    #[error("goal ({:.3}, {:.3}) is in an obstacle", .0.0, .0.1)]
    GoalOccupied((f64, f64)),
}

/// A start or goal pose in some frame.
pub(super) struct FramedPose {
    pub(super) frame: String,
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) yaw: f64,
}

impl FramedPose {
    pub(super) fn of(p: &PoseStamped) -> FramedPose {
        FramedPose {
            frame: p.header.frame_id.trim_start_matches('/').to_string(),
            x: p.pose.position.x,
            y: p.pose.position.y,
            // NaN for a zero or non-finite quaternion: no heading can be read from it.
            yaw: p.pose.orientation.normalized_yaw().unwrap_or(f64::NAN),
        }
    }
    pub(super) fn finite(&self) -> bool {
        self.problem().is_none()
    }
    /// What makes this pose unusable, if anything.
    pub(super) fn problem(&self) -> Option<&'static str> {
        if !(self.x.is_finite() && self.y.is_finite()) {
            Some("pose is not finite (NaN or inf)")
        } else if !self.yaw.is_finite() {
            Some("orientation is a zero or non-finite quaternion")
        } else {
            None
        }
    }
}

pub(super) struct NodeState {
    pub(super) params: Arc<Mutex<NodeParams>>,
    pub(super) log: Logger,
    pub(super) map: Option<MapState>,
    /// Whether a map is held, for goals waiting for one (`costmap_update_timeout`).
    pub(super) map_ready: tokio::sync::watch::Sender<bool>,
    pub(super) plan: Option<PlanState>,
    pub(super) active: Option<ActiveJob>,
    pub(super) next_job: u64,
    pub(super) tf: TfBuffer,
    pub(super) initial_pose: Option<FramedPose>,
    pub(super) sim_time: Option<Time>,
    pub(super) use_sim_time: Arc<AtomicBool>,
    pub(super) events: mpsc::UnboundedSender<Event>,
    pub(super) last_replan_episodes: u32,
    /// Parameters as last logged.
    pub(super) announced: NodeParams,
    /// Cache completions running off the executor, not yet back (offline replay waits for
    /// them before the next input, as the node's inputs a second apart give them time).
    pub(super) pending_completions: usize,
    /// Whether status messages give learning times (not offline: replay output is the same on
    /// every run).
    pub(super) report_times: bool,
    /// The managed-node state: goals are served only while ACTIVE.
    pub(super) lifecycle: Lifecycle,
    /// The last map message, kept under `lifecycle` so that a configure after a cleanup takes it
    /// again (as a new transient-local subscription would be sent it).
    pub(super) last_map_msg: Option<crate::ros::msgs::nav_msgs::OccupancyGrid>,
    /// The live view (`foxglove_port`), when on.
    pub(super) live: Option<Arc<NodeLive>>,
    /// What the actions' goals learned, by goal ([`super::cache`]).
    pub(super) value_cache: ValueCache,
    /// One permit per plan that may learn at once (`max_parallel_plans`): the actions' and
    /// services' jobs take one before they start.
    pub(super) plan_slots: Arc<tokio::sync::Semaphore>,
}

pub(super) fn wall_time() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_secs_f64(d.as_secs_f64())
}

impl NodeState {
    /// A node with no map, plan or job yet.
    pub(super) fn new(
        params: Arc<Mutex<NodeParams>>,
        log: Logger,
        use_sim_time: Arc<AtomicBool>,
        events: mpsc::UnboundedSender<Event>,
    ) -> NodeState {
        let announced = match params.lock() {
            Ok(p) => p.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        };
        NodeState {
            params,
            log,
            map: None,
            map_ready: tokio::sync::watch::channel(false).0,
            plan: None,
            active: None,
            next_job: 0,
            tf: TfBuffer::default(),
            initial_pose: None,
            sim_time: None,
            use_sim_time,
            events,
            last_replan_episodes: 0,
            lifecycle: Lifecycle::new(if announced.lifecycle {
                Primary::Unconfigured
            } else {
                Primary::Active
            }),
            last_map_msg: None,
            live: None,
            value_cache: ValueCache::new(
                usize::try_from(announced.settings.value_cache_bytes).unwrap_or(usize::MAX),
            ),
            plan_slots: Arc::new(tokio::sync::Semaphore::new(announced.parallel_plans())),
            announced,
            report_times: true,
            pending_completions: 0,
        }
    }

    pub(super) fn params(&self) -> NodeParams {
        match self.params.lock() {
            Ok(p) => p.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    pub(super) fn now(&self) -> Time {
        match (self.use_sim_time.load(Ordering::Relaxed), self.sim_time) {
            (true, Some(t)) => t,
            _ => wall_time(),
        }
    }

    pub(super) fn header(&self, frame: &str) -> Header {
        Header {
            stamp: self.now(),
            frame_id: frame.to_string(),
        }
    }

    pub(super) fn status(&self, state: u8, message: &str) -> PlannerStatus {
        PlannerStatus {
            stamp: self.now(),
            state,
            method: self.params().settings.learning.method.name().to_string(),
            episode: 0,
            episode_steps: 0,
            path_length: self.plan.as_ref().map_or(-1, |p| p.path.len() as i32 - 1),
            optimal_length: -1,
            path_cost: -1.0,
            optimal_cost: -1.0,
            converged: false,
            replan_episodes: self.last_replan_episodes,
            cells_tested: 0,
            is_replan: false,
            fell_back: false,
            goal_cached: false,
            astar_expanded: 0,
            message: message.to_string(),
        }
    }

    /// A refused input: status REJECTED and a warning, state unchanged.
    pub(super) async fn reject(&self, pubs: &Publishers, message: &str) {
        self.warn_status(pubs, PlannerStatus::REJECTED, message)
            .await;
    }

    /// Learning that cannot go on: status FAILED and a warning.
    pub(super) async fn fail(&self, pubs: &Publishers, message: &str) {
        self.warn_status(pubs, PlannerStatus::FAILED, message).await;
    }

    async fn warn_status(&self, pubs: &Publishers, state: u8, message: &str) {
        self.log.warn(message);
        pubs.status(self.status(state, message)).await;
    }

    /// `pose` in the global frame (through TF when it is in another frame).
    pub(super) fn to_global(&self, pose: &FramedPose) -> Result<(f64, f64, f64), String> {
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

    /// TF samples: kept, and the robot's pose shown in the live view.
    pub(super) fn on_tf(
        &mut self,
        transforms: &[crate::ros::msgs::geometry_msgs::TransformStamped],
        is_static: bool,
    ) {
        self.tf.insert(transforms, is_static);
        let Some(live) = &self.live else { return };
        let p = self.params();
        let now = self.now().as_secs_f64();
        if let Ok(t) = self.tf.lookup(
            &p.global_frame,
            &p.robot_base_frame,
            now,
            p.transform_tolerance,
        ) {
            let o = t.apply([0.0; 3]);
            live.on_robot(&p.robot_base_frame, (o[0], o[1], t.yaw()));
        }
    }

    /// The node's own robot's start: TF first, then the last `initialpose`.
    pub(super) fn robot_start(&self) -> Result<(f64, f64), String> {
        self.robot_start_of(&Robot::own())
    }

    /// `robot`'s start: TF first (its base frame), then, for the node's own robot, the last
    /// `initialpose`.
    pub(super) fn robot_start_of(&self, robot: &Robot) -> Result<(f64, f64), String> {
        let p = self.params();
        let now = self.now().as_secs_f64();
        let base = robot.base_frame(&p);
        let tf_err = match self
            .tf
            .lookup(&p.global_frame, &base, now, p.transform_tolerance)
        {
            Ok(t) => {
                let o = t.apply([0.0; 3]);
                return Ok((o[0], o[1]));
            }
            Err(e) => e,
        };
        let initial_pose = self.initial_pose.as_ref().filter(|_| robot.index.is_none());
        if initial_pose.is_some() {
            self.log.info(&format!(
                "start from the last initialpose: no transform {} -> {base} ({tf_err})",
                p.global_frame
            ));
        }
        match initial_pose {
            Some(ip) => self.to_global(ip).map(|(x, y, _)| (x, y)),
            None if robot.index.is_some() => Err(format!(
                "no start: no transform {} -> {base} ({tf_err})",
                p.global_frame
            )),
            None => Err(format!(
                "no start: no transform {} -> {base} ({tf_err}) and no initialpose received",
                p.global_frame
            )),
        }
    }

    /// Resolves world start and goal positions into a query on the current map.
    pub(super) fn query(
        &self,
        start: (f64, f64),
        goal: (f64, f64),
        tolerance_m: f64,
    ) -> Result<Query, QueryError> {
        let map = self.map.as_ref().ok_or(QueryError::NoMap)?;
        let s = map
            .frame
            .cell_of(start.0, start.1)
            .ok_or(QueryError::StartOutside(start))?;
        let g = map
            .frame
            .cell_of(goal.0, goal.1)
            .ok_or(QueryError::GoalOutside(goal))?;
        let free = |c: Coord| map.grid.cell(c).is_some_and(|id| !map.grid.is_blocked(id));
        // A start or goal in the inscribed band escapes it (`escape_inscribed`) in the plan.
        let escapes = self.params().settings.learning.escape_inscribed;
        let escapable = |c: Coord| {
            escapes
                && map
                    .grid
                    .cell(c)
                    .is_some_and(|id| escape::may_escape(&map.grid, id))
        };
        // Goals count as reachable from where the start's escape ends.
        let from = if free(s) {
            s
        } else {
            let exit = escapable(s)
                .then(|| map.grid.cell(s))
                .flatten()
                .and_then(|id| escape::from_start(&map.grid, id, |_| true))
                .and_then(|e| e.cells.last().copied())
                .ok_or(QueryError::StartOccupied(start))?;
            map.grid.coord(exit)
        };
        let radius = tolerance_m / map.frame.resolution;
        let snapped = jobs::snap_to_free(&map.grid, g, radius, Some(from))
            .or_else(|| escapable(g).then_some(g))
            .ok_or(QueryError::GoalOccupied(goal))?;
        Ok(Query {
            start: s,
            goal: snapped,
        })
    }

    pub(super) async fn on_initial_pose(
        &mut self,
        pubs: &Publishers,
        msg: PoseWithCovarianceStamped,
    ) {
        let pose = FramedPose::of(&PoseStamped {
            header: msg.header,
            pose: msg.pose.pose,
        });
        if pose.finite() {
            self.log.info(&format!(
                "initial pose ({:.3}, {:.3}) in '{}'",
                pose.x, pose.y, pose.frame
            ));
            self.initial_pose = Some(pose);
        } else {
            let problem = pose.problem().unwrap_or_default();
            self.reject(pubs, &format!("initialpose rejected: {problem}"))
                .await;
        }
    }

    /// The query of a `get_plan` request: its start if it names a frame, else the robot's.
    pub(super) fn service_query(
        &self,
        req: &GetPlanRequest,
        robot: &Robot,
    ) -> Result<(JobInput, f64), String> {
        let goal = FramedPose::of(&req.goal);
        let start = FramedPose::of(&req.start);
        // The start's orientation is not used, and is often left all zero.
        let start_ok = start.x.is_finite() && start.y.is_finite();
        if let Some(problem) = goal.problem() {
            return Err(format!("goal {problem}"));
        }
        if !start_ok || !req.tolerance.is_finite() || req.tolerance < 0.0 {
            return Err("request has a non-finite start or a negative tolerance".into());
        }
        let (gx, gy, gyaw) = self.to_global(&goal)?;
        let s = if start.frame.is_empty() {
            self.robot_start_of(robot)?
        } else {
            let (x, y, _) = self.to_global(&start)?;
            (x, y)
        };
        let query = self
            .query(s, (gx, gy), req.tolerance as f64)
            .map_err(|e| e.to_string())?;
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

    pub(super) fn on_parameter(&mut self, name: &str) {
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
            "cost_travel_multiplier",
        ]
        .contains(&name)
        {
            if let Some(map) = &self.map {
                match self.build_grid(&map.occupancy) {
                    Ok(g) => {
                        let frame = map.frame.clone();
                        let occupancy = map.occupancy.clone();
                        let grid_params = self.grid_params(&occupancy);
                        let grid = Arc::new(g);
                        if let Some(live) = &self.live {
                            live.on_map(&frame, &grid);
                        }
                        self.map = Some(MapState {
                            frame,
                            occupancy,
                            grid,
                            grid_params,
                        });
                        self.plan = None;
                        self.value_cache.clear();
                    }
                    Err(e) => self.log.warn(&format!("grid not rebuilt: {e}")),
                }
            }
        }
    }
}
