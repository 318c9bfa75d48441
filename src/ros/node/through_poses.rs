//! The `compute_path_through_poses` action (`nav2_msgs/action/ComputePathThroughPoses`, Kilted:
//! goals as `nav_msgs/Goals`), as Nav2's planner server offers it: one leg per goal, planned in
//! order by the same job code as every other plan, each from the last leg's end, joined without
//! a duplicated pose. Codes are ComputePathToPose's plus 100 (301-308), and NO_VIAPOINTS_GIVEN
//! (309) for no goals.
//!
//! Each leg's Q-table is kept with its goal cell: the through-poses tree asks again about once a
//! second, and a leg to the same goal cell then learns from its kept table (formula 5 and the
//! repair after a map change), as `compute_path_to_pose` does for its one goal.

use super::action::{code_of, duration_of, Failure};
use super::action_server::{
    action_qos, cancel, early_end, resume_goal, serve, start_running, take_goal, warn_if_slow,
    ActionGoal, Asked, ResultSender, Taken, Tasks, Waited, DEACTIVATED, RUNNING,
};
use super::fleet::Robot;
use super::live::NodeLive;
use super::state::{ActionOutput, Event, NodeState};
use super::{setup, NodeError};
use crate::core::cell::CellId;
use crate::core::path::Path as CorePath;
use crate::core::value_cache::CachedGoal;
use crate::ros::convert;
use crate::ros::jobs::JobInput;
use crate::ros::msgs::nav2_msgs::{
    ComputePathThroughPosesFeedback, ComputePathThroughPosesGoal as Goal,
    ComputePathThroughPosesResult as Res,
};
use crate::ros::msgs::nav_msgs::Path;
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tql_planner::PlannerStatus;
use ros2_client::action::{AsyncActionServer, CancelHandle, GoalEndStatus, NewGoalHandle};
use ros2_client::action_msgs::GoalId;
use ros2_client::{ActionTypeName, Name, Node, QosProfile, ServiceMapping};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::mpsc;

/// The action server's type.
type ThroughServer = AsyncActionServer<Goal, Res, ComputePathThroughPosesFeedback>;

/// What the action's receiving tasks hand to the node's loop.
pub(super) enum ThroughEvent {
    /// A new goal, not yet accepted.
    Goal(NewGoalHandle<Goal>),
    /// A cancel request.
    Cancel(CancelHandle),
    /// A goal's planning ended, with what each leg learned if it succeeded.
    Done(GoalId, Vec<CachedGoal>),
    /// An accepted goal that waited for a first map.
    Waited(Box<Waited<Goal>>),
}

/// The action server, the running goal and the legs' kept tables.
pub(super) struct ThroughAction {
    server: Arc<ThroughServer>,
    results: ResultSender<Goal, Res>,
    events: mpsc::UnboundedSender<ThroughEvent>,
    running: Option<ActionGoal>,
    /// The robot it plans for.
    robot: Robot,
    /// Its name in log lines and statuses (`robot1/compute_path_through_poses` for a fleet robot).
    what: String,
    /// The goal and cancel receivers, ended with the action.
    _tasks: Tasks,
}

fn failed(code: u16, message: impl Into<String>, header: Header) -> Res {
    Res {
        path: Path {
            header,
            poses: Vec::new(),
        },
        planning_time: Default::default(),
        error_code: code,
        error_msg: message.into(),
    }
}

/// ComputePathToPose's code for the same failure, moved to this action's range.
fn through_code((code, message): Failure) -> Failure {
    let code = if code == Res::NONE { code } else { code + 100 };
    (code, message)
}

impl ThroughAction {
    /// Creates the server under `name` and starts its tasks.
    pub(super) fn create(
        node: &mut Node,
        name: &Name,
        (service_qos, status_qos): (QosProfile, QosProfile),
        events: mpsc::UnboundedSender<ThroughEvent>,
        robot: Robot,
    ) -> Result<Self, NodeError> {
        let server = Arc::new(AsyncActionServer::new(
            node.create_action_server(
                ServiceMapping::Enhanced,
                name,
                &ActionTypeName::new("nav2_msgs", "ComputePathThroughPoses"),
                action_qos(service_qos, status_qos),
            )
            .map_err(setup)?,
        ));
        let (results, tasks) = serve(&server, &events, ThroughEvent::Goal, ThroughEvent::Cancel);
        Ok(ThroughAction {
            server,
            results,
            events,
            running: None,
            what: robot.relative("compute_path_through_poses"),
            robot,
            _tasks: tasks,
        })
    }

    /// Forgets the running goal once its planning has ended (what its legs learned goes to
    /// the node's cache).
    pub(super) fn finished(&mut self, id: GoalId) {
        if self.running.as_ref().is_some_and(|g| g.id == id) {
            self.running = None;
        }
    }

    /// Stops the running goal's learning (shutdown or deactivate): it ends aborted.
    pub(super) fn stop(&self) {
        if let Some(g) = &self.running {
            let _ =
                g.end
                    .compare_exchange(RUNNING, DEACTIVATED, Ordering::Relaxed, Ordering::Relaxed);
            g.cancel.store(true, Ordering::Relaxed);
        }
    }
}

impl NodeState {
    /// The legs of a through-poses goal, each a job, and the last goal's yaw.
    fn legs(&self, goal: &Goal, asked: (&str, &Robot)) -> Result<(Vec<JobInput>, f64), Failure> {
        if goal.goals.goals.is_empty() {
            return Err((Res::NO_VIAPOINTS_GIVEN, "no goals given".into()));
        }
        let method = self.planner_of(&goal.planner_id).map_err(through_code)?;
        let Some(map) = &self.map else {
            return Err((Res::UNKNOWN, "no map received yet".into()));
        };
        let mut from = self
            .action_start(asked, &goal.start, goal.use_start)
            .map_err(through_code)?;
        let mut legs = Vec::with_capacity(goal.goals.goals.len());
        let mut yaw = 0.0;
        for pose in &goal.goals.goals {
            let mut pose = pose.clone();
            if pose.header.frame_id.is_empty() {
                pose.header.frame_id = goal.goals.header.frame_id.clone();
            }
            let (gx, gy, gyaw) = self.action_goal_pose(&pose).map_err(through_code)?;
            let job = self
                .action_job(from, (gx, gy), method)
                .map_err(through_code)?;
            // The next leg starts where this one ends (the goal cell, after the tolerance).
            from = map.frame.centre(job.query.goal);
            yaw = gyaw;
            legs.push(job);
        }
        Ok((legs, yaw))
    }

    /// A new goal: accept it, preempt the running one, then plan its legs or abort with a code.
    pub(super) async fn on_through_goal(
        &mut self,
        action: &mut ThroughAction,
        handle: NewGoalHandle<Goal>,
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
            |goal| self.legs(goal, (&action.what, &action.robot)),
            failed,
            move |w| {
                let _ = events.send(ThroughEvent::Waited(Box::new(w)));
            },
        )
        .await
        else {
            return;
        };
        self.run_through_goal(action, taken);
    }

    /// A goal back from waiting for a map: planned, or aborted TIMEOUT.
    pub(super) fn on_through_waited(&mut self, action: &mut ThroughAction, waited: Waited<Goal>) {
        let codes = (Res::TIMEOUT, Res::UNKNOWN);
        let asked = Asked {
            what: &action.what,
            robot: action.robot.index,
        };
        let resolve = |goal: &Goal| self.legs(goal, (&action.what, &action.robot));
        if let Some(taken) =
            resume_goal(self, &action.results, waited, asked, codes, resolve, failed)
        {
            self.run_through_goal(action, taken);
        }
    }

    /// Plans a taken goal's legs in a job of their own; the result goes out when it ends.
    fn run_through_goal(
        &mut self,
        action: &mut ThroughAction,
        taken: Taken<Goal, (Vec<JobInput>, f64)>,
    ) {
        let Taken {
            executing,
            resolved: (mut legs, yaw),
            params,
            header,
        } = taken;
        let what = action.what.clone();
        let robot = action.robot.index;
        for (i, leg) in legs.iter_mut().enumerate() {
            if let Some(warm) = self.warm_from_cache(leg) {
                self.log.info(&format!(
                    "{what}: leg {} learns from its kept Q-table ({})",
                    i + 1,
                    warm.why
                ));
                leg.warm = Some(warm.kept);
            }
        }
        let Some(map) = &self.map else { return };
        let frame = map.frame.clone();
        let (end, cancel) = start_running(&mut action.running, executing.goal_id());
        let results = action.results.clone();
        let done = action.events.clone();
        let goal_id = executing.goal_id();
        let events = self.events.clone();
        let log = self.log.clone();
        let final_approach = params.use_final_approach_orientation;
        let smoother = params.settings.smoother;
        let expected_hz = params.expected_planner_frequency;
        let mut status = self.status(PlannerStatus::SUCCEEDED, "");
        let n_legs = legs.len();
        let live = self.live.clone();
        let slots = Arc::clone(&self.plan_slots);
        tokio::spawn(async move {
            let grid = Arc::clone(&legs[0].grid);
            let t0 = Instant::now();
            let slot = slots.acquire_owned().await;
            let out = tokio::task::spawn_blocking(move || {
                let _slot = slot;
                plan_legs(legs, &cancel, live.as_deref())
            })
            .await;
            let elapsed = t0.elapsed().as_secs_f64();
            warn_if_slow(&log, expected_hz, elapsed);
            let mut learned = Vec::new();
            let mut published = None;
            let mut moves = 0;
            let ended = end.load(Ordering::Relaxed);
            let (end_status, result) = match (early_end(ended), out) {
                (Some((status, unknown, message)), _) => {
                    let code = if unknown { Res::UNKNOWN } else { Res::NONE };
                    (status, failed(code, message, header))
                }
                (None, Ok(Ok((paths, legs_learned)))) => {
                    learned = legs_learned;
                    moves = paths.iter().map(|p| p.moves()).sum::<usize>();
                    let legs: Vec<&[CellId]> = paths.iter().map(|p| p.cells()).collect();
                    let path = convert::path_msg(
                        &frame,
                        &grid,
                        &legs,
                        smoother,
                        header,
                        yaw,
                        final_approach,
                    );
                    let grid_m: f64 =
                        paths.iter().map(|p| p.length(&grid)).sum::<f64>() * frame.resolution;
                    let message = format!(
                        "{what}: {n_legs} legs, {moves} moves{}, {:.1} ms",
                        super::report::lengths(convert::length_m(&path), grid_m, smoother),
                        elapsed * 1e3
                    );
                    log.info(&message);
                    published = Some(path.clone());
                    (
                        GoalEndStatus::Succeeded,
                        Res {
                            path,
                            planning_time: duration_of(elapsed * 1e3),
                            error_code: Res::NONE,
                            error_msg: String::new(),
                        },
                    )
                }
                (None, Ok(Err((code, message)))) => {
                    log.warn(&format!("{what} aborted ({code}): {message}"));
                    (GoalEndStatus::Aborted, failed(code, message, header))
                }
                (None, Err(e)) => (
                    GoalEndStatus::Aborted,
                    failed(Res::UNKNOWN, format!("planning job failed: {e}"), header),
                ),
            };
            if ended == RUNNING {
                match &published {
                    Some(p) => {
                        status.message = format!("{what}: {n_legs} legs, {} poses", p.poses.len());
                        status.path_length = moves as i32;
                    }
                    None => {
                        status.state = PlannerStatus::FAILED;
                        status.message = format!("{what}: {}", result.error_msg);
                    }
                }
                let out = ActionOutput {
                    path: published,
                    markers: None,
                    status,
                    replan: false,
                    robot,
                };
                let _ = events.send(Event::Publish(Box::new(out)));
            }
            let _ = results.send((executing, end_status, result));
            let _ = done.send(ThroughEvent::Done(goal_id, learned));
        });
    }

    /// A cancel request: the running goal, if named, stops and ends canceled.
    pub(super) async fn on_through_cancel(
        &mut self,
        action: &mut ThroughAction,
        handle: CancelHandle,
    ) {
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

/// Plans the legs in order; each leg's path (each from the last leg's end) and learned table,
/// or the first leg's failure.
fn plan_legs(
    legs: Vec<JobInput>,
    cancel: &AtomicBool,
    live: Option<&NodeLive>,
) -> Result<(Vec<CorePath>, Vec<CachedGoal>), Failure> {
    let mut paths: Vec<CorePath> = Vec::new();
    let mut learned = Vec::with_capacity(legs.len());
    let n = legs.len();
    for (i, leg) in legs.into_iter().enumerate() {
        let grid = Arc::clone(&leg.grid);
        let goal = leg.query.goal;
        let run = format!("compute_path_through_poses leg {}", i + 1);
        let out = super::live::run_job(live, &run, leg, cancel, &mut |_| {});
        let plan = out
            .result
            .map_err(|e| through_code((code_of(&e), format!("leg {} of {n}: {e}", i + 1))))?;
        let path = plan
            .learning
            .path
            .clone()
            .ok_or((Res::NO_VALID_PATH, format!("leg {} of {n}: no path", i + 1)))?;
        learned.push(CachedGoal::of_plan(grid, goal, plan));
        paths.push(path);
    }
    Ok((paths, learned))
}
