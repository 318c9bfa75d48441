//! The `compute_path_to_pose` action (`nav2_msgs/action/ComputePathToPose`), as Nav2's planner
//! server offers it: accepted goals are planned by the same job code as `goal_pose` and
//! `get_plan`; every failure is an aborted goal with Nav2's error code and a message.
//!
//! - A goal that arrives while another runs preempts it: the old one is aborted.
//! - A navigator asks again and again for the same goal (Nav2's default tree replans once a
//!   second): the Q-table of the last goal is kept, and a request for the same goal cell on the
//!   same map starts from it; when the map has new obstacles since, formula 5 is applied to the
//!   moves into them first (the transfer the `goal_pose` path does on a map update). A map with
//!   another geometry, or one where cells became free, starts afresh.
//! - A cancel request for the running goal stops its learning; the goal ends canceled.
//! - Results go out from one task, in order: ros2-client hands a result over only once the client
//!   asked for it, and reading those requests from one place keeps one goal's request from being
//!   taken by another goal's sender. A client that never asks is given up on after a while.

use super::action_server::{
    action_qos, cancel, early_end, resume_goal, serve, start_running, take_goal, warn_if_slow,
    ActionGoal, Asked, ResultSender, Taken, Tasks, Waited, DEACTIVATED, RUNNING,
};
use super::fleet::Robot;
use super::plan_output::{published, OutputSpec};
use super::state::{ActionOutput, Event, FramedPose, NodeState, QueryError};
use super::{setup, NodeError};
use crate::core::params::Method;
use crate::core::planner::PlanError;
use crate::core::value_cache::CachedGoal;
use crate::ros::convert::MarkerCaps;
use crate::ros::jobs::{JobInput, JobOutput};
use crate::ros::msgs::builtin_interfaces::Duration as RosDuration;
use crate::ros::msgs::geometry_msgs::PoseStamped;
use crate::ros::msgs::nav2_msgs::{
    ComputePathToPoseFeedback, ComputePathToPoseGoal, ComputePathToPoseResult as Res,
};
use crate::ros::msgs::nav_msgs::Path;
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tql_planner::PlannerStatus;
use ros2_client::action::{AsyncActionServer, CancelHandle, GoalEndStatus, NewGoalHandle};
use ros2_client::action_msgs::GoalId;
use ros2_client::{ActionTypeName, Name, Node, QosProfile, ServiceMapping};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::mpsc;

/// The action server's type.
pub(super) type PathServer =
    AsyncActionServer<ComputePathToPoseGoal, Res, ComputePathToPoseFeedback>;

/// What the action's receiving tasks hand to the node's loop.
pub(super) enum ActionEvent {
    /// A new goal, not yet accepted.
    Goal(NewGoalHandle<ComputePathToPoseGoal>),
    /// A cancel request.
    Cancel(CancelHandle),
    /// A goal's planning ended (its result is on its way), with what it learned if it succeeded.
    Done(GoalId, Option<Box<CachedGoal>>),
    /// An accepted goal that waited for a first map.
    Waited(Box<Waited<ComputePathToPoseGoal>>),
}

/// The action server and its helpers.
pub(super) struct PathAction {
    server: Arc<PathServer>,
    results: ResultSender<ComputePathToPoseGoal, Res>,
    events: mpsc::UnboundedSender<ActionEvent>,
    running: Option<ActionGoal>,
    /// The robot it plans for.
    robot: Robot,
    /// Its name in log lines and statuses (`robot1/compute_path_to_pose` for a fleet robot).
    what: String,
    /// The goal and cancel receivers, ended with the action.
    _tasks: Tasks,
}

impl PathAction {
    /// Creates the server under `name` and starts its receiving and result tasks, which send
    /// goals and cancel requests to `events`.
    pub(super) fn create(
        node: &mut Node,
        name: &Name,
        (service_qos, status_qos): (QosProfile, QosProfile),
        events: mpsc::UnboundedSender<ActionEvent>,
        robot: Robot,
    ) -> Result<Self, NodeError> {
        let qos = action_qos(service_qos, status_qos);
        let server = Arc::new(AsyncActionServer::new(
            node.create_action_server(
                ServiceMapping::Enhanced,
                name,
                &ActionTypeName::new("nav2_msgs", "ComputePathToPose"),
                qos,
            )
            .map_err(setup)?,
        ));
        let (results, tasks) = serve(&server, &events, ActionEvent::Goal, ActionEvent::Cancel);
        Ok(PathAction {
            server,
            results,
            events,
            running: None,
            what: robot.relative("compute_path_to_pose"),
            robot,
            _tasks: tasks,
        })
    }

    /// Forgets the running goal once its planning has ended (what it learned goes to the
    /// node's cache).
    pub(super) fn finished(&mut self, id: GoalId) {
        if self.running.as_ref().is_some_and(|g| g.id == id) {
            self.running = None;
        }
    }

    /// Stops the running goal's learning (shutdown, or a lifecycle deactivate): it ends aborted.
    pub(super) fn stop(&self) {
        if let Some(g) = &self.running {
            let _ =
                g.end
                    .compare_exchange(RUNNING, DEACTIVATED, Ordering::Relaxed, Ordering::Relaxed);
            g.cancel.store(true, Ordering::Relaxed);
        }
    }
}

/// A failure: the code and its message.
pub(super) type Failure = (u16, String);

pub(super) fn failed(code: u16, message: impl Into<String>, header: Header) -> Res {
    Res {
        path: Path {
            header,
            poses: Vec::new(),
        },
        planning_time: RosDuration::default(),
        error_code: code,
        error_msg: message.into(),
    }
}

/// Nav2's code for a planning error.
pub(super) fn code_of(e: &PlanError) -> u16 {
    match e {
        PlanError::StartOutsideMap(_) => Res::START_OUTSIDE_MAP,
        PlanError::GoalOutsideMap(_) => Res::GOAL_OUTSIDE_MAP,
        PlanError::StartOccupied(_) => Res::START_OCCUPIED,
        PlanError::GoalOccupied(_) => Res::GOAL_OCCUPIED,
        PlanError::GoalUnreachable { .. } => Res::NO_VALID_PATH,
        PlanError::NoPathWithinBudget { .. } => Res::TIMEOUT,
        PlanError::InvalidParameters(_) => Res::UNKNOWN,
    }
}

pub(super) fn duration_of(ms: f64) -> RosDuration {
    let t = crate::ros::msgs::builtin_interfaces::Time::from_secs_f64(ms / 1e3);
    RosDuration {
        sec: t.sec,
        nanosec: t.nanosec,
    }
}

impl NodeState {
    /// The method a `planner_id` names (`None`: the configured one), or INVALID_PLANNER.
    pub(super) fn planner_of(&self, id: &str) -> Result<Option<Method>, Failure> {
        let params = self.params();
        if let Ok(m) = Method::from_name(id) {
            return Ok(Some(m));
        }
        if id.is_empty() || params.planner_plugins.iter().any(|p| p == id) {
            return Ok(None);
        }
        Err((
            Res::INVALID_PLANNER,
            format!(
                "planner_id '{id}' is not a planner of this server ({}, or one of q_boltzmann, q_egreedy, tql, tql_rwkt)",
                params.planner_plugins.join(", ")
            ),
        ))
    }

    /// A goal pose in the global frame (x, y, yaw), or the code of what is wrong with it.
    pub(super) fn action_goal_pose(&self, goal: &PoseStamped) -> Result<(f64, f64, f64), Failure> {
        let g = FramedPose::of(goal);
        if let Some(problem) = g.problem() {
            return Err((Res::UNKNOWN, format!("goal {problem}")));
        }
        self.to_global(&g).map_err(|e| (Res::TF_ERROR, e))
    }

    /// Where an action plans from: `start` when `use_start`, else the robot's pose.
    pub(super) fn action_start(
        &self,
        (action, robot): (&str, &Robot),
        start: &PoseStamped,
        use_start: bool,
    ) -> Result<(f64, f64), Failure> {
        let (sx, sy) = if use_start {
            let s = FramedPose::of(start);
            if !(s.x.is_finite() && s.y.is_finite()) {
                return Err((Res::UNKNOWN, "start pose is not finite (NaN or inf)".into()));
            }
            let (x, y, _) = self.to_global(&s).map_err(|e| (Res::TF_ERROR, e))?;
            (x, y)
        } else {
            self.robot_start_of(robot).map_err(|e| (Res::TF_ERROR, e))?
        };
        let whose = if use_start { " given" } else { " of the robot" };
        self.log
            .info(&format!("{action}: start ({sx:.3}, {sy:.3}){whose}"));
        Ok((sx, sy))
    }

    /// A job from world start to world goal on the current map, or Nav2's code for the query.
    pub(super) fn action_job(
        &self,
        start: (f64, f64),
        goal: (f64, f64),
        method: Option<Method>,
    ) -> Result<JobInput, Failure> {
        let params = self.params();
        let map = self
            .map
            .as_ref()
            .ok_or((Res::UNKNOWN, "no map received yet".to_string()))?;
        let query = self
            .query(start, goal, params.goal_tolerance)
            .map_err(|e| {
                let code = match e {
                    QueryError::NoMap => Res::UNKNOWN,
                    QueryError::StartOutside(_) => Res::START_OUTSIDE_MAP,
                    QueryError::GoalOutside(_) => Res::GOAL_OUTSIDE_MAP,
                    QueryError::StartOccupied(_) => Res::START_OCCUPIED,
                    QueryError::GoalOccupied(_) => Res::GOAL_OCCUPIED,
                };
                (code, e.to_string())
            })?;
        let mut settings = params.settings.clone();
        if let Some(m) = method {
            settings.learning.method = m;
        }
        Ok(JobInput {
            grid: Arc::clone(&map.grid),
            query,
            settings,
            warm: None,
        })
    }

    /// Checks a goal and resolves it into a job, or names Nav2's error code.
    fn action_query(
        &self,
        goal: &ComputePathToPoseGoal,
        (what, robot): (&str, &Robot),
    ) -> Result<(JobInput, f64), Failure> {
        let method = self.planner_of(&goal.planner_id)?;
        if self.map.is_none() {
            return Err((Res::UNKNOWN, "no map received yet".to_string()));
        }
        let (gx, gy, gyaw) = self.action_goal_pose(&goal.goal)?;
        let start = self.action_start((what, robot), &goal.start, goal.use_start)?;
        Ok((self.action_job(start, (gx, gy), method)?, gyaw))
    }

    /// A new goal: accept it, preempt the running one, then plan it or abort it with a code.
    pub(super) async fn on_action_goal(
        &mut self,
        action: &mut PathAction,
        handle: NewGoalHandle<ComputePathToPoseGoal>,
    ) {
        let events = action.events.clone();
        let asked = Asked {
            what: &action.what,
            robot: action.robot.index,
        };
        let Some(taken) = take_goal(
            self,
            &action.server,
            &action.results,
            handle,
            asked,
            |goal| self.action_query(goal, (&action.what, &action.robot)),
            failed,
            move |w| {
                let _ = events.send(ActionEvent::Waited(Box::new(w)));
            },
        )
        .await
        else {
            return;
        };
        self.run_action_goal(action, taken);
    }

    /// A goal back from waiting for a map: planned, or aborted TIMEOUT.
    pub(super) fn on_action_waited(
        &mut self,
        action: &mut PathAction,
        waited: Waited<ComputePathToPoseGoal>,
    ) {
        let codes = (Res::TIMEOUT, Res::UNKNOWN);
        let asked = Asked {
            what: &action.what,
            robot: action.robot.index,
        };
        let resolve =
            |goal: &ComputePathToPoseGoal| self.action_query(goal, (&action.what, &action.robot));
        if let Some(taken) =
            resume_goal(self, &action.results, waited, asked, codes, resolve, failed)
        {
            self.run_action_goal(action, taken);
        }
    }

    /// Plans a taken goal in a job of its own; its result goes out when the job ends.
    fn run_action_goal(
        &mut self,
        action: &mut PathAction,
        taken: Taken<ComputePathToPoseGoal, (JobInput, f64)>,
    ) {
        let Taken {
            executing,
            resolved: (input, yaw),
            params,
            header,
        } = taken;
        let Some(map) = &self.map else { return };
        let frame = map.frame.clone();
        let final_approach = params.use_final_approach_orientation;
        let smoother = params.settings.smoother;
        let expected_hz = params.expected_planner_frequency;
        let mut input = input;
        let mut replan = false;
        let mut cached = false;
        let what = action.what.clone();
        let robot = action.robot.index;
        if let Some(warm) = self.warm_from_cache(&input) {
            self.log.info(&format!(
                "{what}: learning from the kept Q-table ({})",
                warm.why
            ));
            input.warm = Some(warm.kept);
            replan = warm.changed;
            cached = true;
        }
        let mut status = self.status(PlannerStatus::SUCCEEDED, "");
        status.method = input.settings.learning.method.name().to_string();
        let caps = MarkerCaps {
            cells: params.max_marker_cells as usize,
            arrows: params.max_marker_arrows as usize,
        };
        let spec = OutputSpec {
            what: what.clone(),
            frame,
            smoother,
            header: header.clone(),
            yaw,
            final_approach,
            cached,
            caps,
            goal_cell: input.query.goal,
        };
        let (end, cancel) = start_running(&mut action.running, executing.goal_id());
        let results = action.results.clone();
        let done = action.events.clone();
        let goal_id = executing.goal_id();
        let events = self.events.clone();
        let log = self.log.clone();
        let live = self.live.clone();
        let slots = Arc::clone(&self.plan_slots);
        tokio::spawn(async move {
            let grid = Arc::clone(&input.grid);
            let t0 = Instant::now();
            // A slot among `max_parallel_plans` first (the wait counts in planning_time, as a
            // busy planner_server's queue does).
            let run = what.clone();
            let out = super::live::run_job_in_slot(slots, live, run, input, cancel).await;
            let elapsed = t0.elapsed().as_secs_f64();
            let planning_time = duration_of(elapsed * 1e3);
            warn_if_slow(&log, expected_hz, elapsed);
            let mut learned = None;
            let mut report = None;
            let ended = end.load(Ordering::Relaxed);
            let (end_status, result) = match (early_end(ended), out) {
                (Some((status, unknown, message)), _) => {
                    let code = if unknown { Res::UNKNOWN } else { Res::NONE };
                    (status, failed(code, message, header))
                }
                (None, Ok(out @ JobOutput { result: Ok(_), .. })) => {
                    match published(out, &grid, &spec, &mut status, &log) {
                        Some(p) => {
                            learned = Some(p.learned);
                            report = Some((Some(p.path.clone()), Some(p.markers)));
                            (
                                GoalEndStatus::Succeeded,
                                Res {
                                    path: p.path,
                                    planning_time,
                                    error_code: Res::NONE,
                                    error_msg: String::new(),
                                },
                            )
                        }
                        None => (
                            GoalEndStatus::Aborted,
                            failed(Res::NO_VALID_PATH, "no path", header),
                        ),
                    }
                }
                (None, Ok(JobOutput { result: Err(e), .. })) => {
                    log.warn(&format!("{what} aborted: {e}"));
                    (
                        GoalEndStatus::Aborted,
                        failed(code_of(&e), e.to_string(), header),
                    )
                }
                (None, Err(e)) => (
                    GoalEndStatus::Aborted,
                    failed(Res::UNKNOWN, format!("planning job failed: {e}"), header),
                ),
            };
            // A preempted or canceled goal has no plan of its own to report.
            if ended == RUNNING {
                let (path, markers) = report.unwrap_or_default();
                if path.is_none() {
                    status.state = PlannerStatus::FAILED;
                    status.message = format!("{what}: {}", result.error_msg);
                }
                let out = ActionOutput {
                    path,
                    markers,
                    status,
                    replan,
                    robot,
                };
                let _ = events.send(Event::Publish(Box::new(out)));
            }
            let _ = results.send((executing, end_status, result));
            let _ = done.send(ActionEvent::Done(goal_id, learned));
        });
    }

    /// A cancel request: the running goal, if named, stops and ends canceled.
    pub(super) async fn on_action_cancel(&mut self, action: &mut PathAction, handle: CancelHandle) {
        cancel(
            &action.server,
            &mut action.running,
            handle,
            &self.log,
            &action.what,
        )
        .await;
    }
}
