//! What the planner's actions share: how a running goal is to end, the tasks that receive goals
//! and cancel requests and hand results over, and the actions' QoS.
//!
//! ros2-client hands a result over only once the client asked for it; reading those requests
//! from one task per server keeps one goal's request from being taken by another goal's sender.
//! A client that never asks is given up on after a while.

use super::action::Failure;
use super::state::{ActionOutput, Event, Logger, NodeState};
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::params::NodeParams;
use ros2_client::action::{
    ActionServerQosPolicies, AsyncActionServer, CancelHandle, ExecutingGoalHandle, GoalEndStatus,
    NewGoalHandle,
};
use ros2_client::action_msgs::GoalId;
use ros2_client::QosProfile;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// How a running goal is to end when its learning stops early.
pub(super) const RUNNING: u8 = 0;
pub(super) const PREEMPTED: u8 = 1;
pub(super) const CANCELED: u8 = 2;
pub(super) const DEACTIVATED: u8 = 3;

/// A request's interface as log lines and statuses name it (`compute_path_to_pose`, or for a
/// fleet robot `robot1/compute_path_to_pose`), and the fleet robot it is for.
#[derive(Clone, Copy, Debug)]
pub(super) struct Asked<'a> {
    /// The interface's name.
    pub(super) what: &'a str,
    /// The robot's place in `robot_namespaces` (`None`: the node's own robot).
    pub(super) robot: Option<usize>,
}

/// The goal being planned.
pub(super) struct ActionGoal {
    pub(super) id: GoalId,
    pub(super) end: Arc<AtomicU8>,
    pub(super) cancel: Arc<AtomicBool>,
}

/// How long a finished goal waits for its client to ask for the result.
const RESULT_WAIT: Duration = Duration::from_secs(30);

/// An action server's result sender: a finished goal, how it ended, its result.
pub(super) type ResultSender<G, R> =
    mpsc::UnboundedSender<(ExecutingGoalHandle<G>, GoalEndStatus, R)>;

/// Tasks that end when their owner goes: each holds a server, so a server whose tasks still
/// ran would keep its DDS endpoints (lifecycle cleanup removes the servers).
#[derive(Default)]
pub(super) struct Tasks(Vec<tokio::task::AbortHandle>);

impl Tasks {
    /// Adds a task to end with the others.
    pub(super) fn push(&mut self, task: tokio::task::JoinHandle<()>) {
        self.0.push(task.abort_handle());
    }
}

impl Drop for Tasks {
    fn drop(&mut self) {
        for t in &self.0 {
            t.abort();
        }
    }
}

/// Starts an action server's receiving tasks (new goals and cancel requests, made into events
/// by `goal` and `cancel` and sent to `events`; they end with the returned [`Tasks`]) and its
/// result task, whose sender is returned. The result task ends once every sender has gone, so
/// a goal stopped at cleanup still gets its result out.
pub(super) fn serve<G, R, F, E>(
    server: &Arc<AsyncActionServer<G, R, F>>,
    events: &mpsc::UnboundedSender<E>,
    goal: fn(NewGoalHandle<G>) -> E,
    cancel: fn(CancelHandle) -> E,
) -> (ResultSender<G, R>, Tasks)
where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
    F: ros2_client::Message + Send + Sync + 'static,
    E: Send + 'static,
{
    let mut tasks = Tasks::default();
    let goals = Arc::clone(server);
    let goal_events = events.clone();
    tasks.push(tokio::spawn(async move {
        loop {
            match goals.receive_new_goal().await {
                Ok(h) => {
                    if goal_events.send(goal(h)).is_err() {
                        break;
                    }
                }
                Err(_) => tokio::time::sleep(Duration::from_millis(10)).await,
            }
        }
    }));
    let cancels = Arc::clone(server);
    let cancel_events = events.clone();
    tasks.push(tokio::spawn(async move {
        loop {
            match cancels.receive_cancel_request().await {
                Ok(h) => {
                    if cancel_events.send(cancel(h)).is_err() {
                        break;
                    }
                }
                Err(_) => tokio::time::sleep(Duration::from_millis(10)).await,
            }
        }
    }));
    let (results, mut finished) = mpsc::unbounded_channel();
    let sender = Arc::clone(server);
    tokio::spawn(async move {
        while let Some((handle, status, result)) = finished.recv().await {
            let send = sender.send_result_response(handle, status, result);
            let _ = tokio::time::timeout(RESULT_WAIT, send).await;
        }
    });
    (results, tasks)
}

/// The QoS of a planner action: reliable services and feedback, and the status reliable,
/// transient local, depth 1, as rclpy's action servers publish it.
pub(super) fn action_qos(
    service_qos: QosProfile,
    status_qos: QosProfile,
) -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: service_qos.clone(),
        result_service: service_qos.clone(),
        cancel_service: service_qos.clone(),
        feedback_publisher: service_qos,
        status_publisher: status_qos,
    }
}

/// Accepts a new goal and starts executing it, or rejects it when `refusal` says why; failures
/// to answer are logged under `what` (the action's name).
pub(super) async fn accept<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    handle: NewGoalHandle<G>,
    refusal: Option<String>,
    log: &Logger,
    what: &str,
) -> Option<ExecutingGoalHandle<G>>
where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
    F: ros2_client::Message + Send + Sync + 'static,
{
    if let Some(why) = refusal {
        log.warn(&format!("{what}: goal rejected: {why}"));
        if let Err(e) = server.reject_goal(handle).await {
            log.warn(&format!("{what}: rejection not sent: {e:?}"));
        }
        return None;
    }
    match server.accept_goal(handle).await {
        Ok(accepted) => match server.start_executing_goal(accepted).await {
            Ok(e) => Some(e),
            Err(e) => {
                log.warn(&format!("{what}: goal not started: {e:?}"));
                None
            }
        },
        Err(e) => {
            log.warn(&format!("{what}: goal not accepted: {e:?}"));
            None
        }
    }
}

/// A goal taken by [`take_goal`]: executing, resolved, with the node's parameters at the time
/// and the header its result carries.
pub(super) struct Taken<G, T> {
    pub(super) executing: ExecutingGoalHandle<G>,
    pub(super) resolved: T,
    pub(super) params: NodeParams,
    pub(super) header: Header,
}

/// An accepted goal that waited for a first map (`costmap_update_timeout`), back in the
/// node's loop: [`resume_goal`] takes it on.
pub(super) struct Waited<G> {
    pub(super) executing: ExecutingGoalHandle<G>,
    pub(super) goal: G,
}

/// Nav2's message when the costmap did not become current in time.
const COSTMAP_TIMED_OUT: &str = "costmap timed out waiting for update";

/// Takes a new goal as Nav2's planner server does: read it; reject it when the node is not
/// serving; else accept it and resolve it with `resolve`, aborting it with the code when that
/// fails (`failed` makes the result). Both refusals are logged under `what` and published on
/// `planner_status` (REJECTED, or FAILED with the code), as a plan that finds no path is.
///
/// With no map yet, an accepted goal waits up to `costmap_update_timeout` for one, as
/// planner_server waits for a current costmap: a task waits and hands it to `resume` (which
/// sends it back to the node's loop, for [`resume_goal`]), and `None` is returned meanwhile.
#[allow(clippy::too_many_arguments)]
pub(super) async fn take_goal<G, R, F, T>(
    state: &NodeState,
    server: &AsyncActionServer<G, R, F>,
    results: &ResultSender<G, R>,
    handle: NewGoalHandle<G>,
    asked: Asked<'_>,
    resolve: impl FnOnce(&G) -> Result<T, Failure>,
    failed: impl FnOnce(u16, String, Header) -> R,
    resume: impl FnOnce(Waited<G>) + Send + 'static,
) -> Option<Taken<G, T>>
where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
    F: ros2_client::Message + Send + Sync + 'static,
{
    let what = asked.what;
    let goal = server.get_new_goal(handle.clone())?;
    let refusal = state.not_serving();
    if let Some(why) = &refusal {
        let message = format!("{what}: goal rejected: {why}");
        publish_refusal(state, PlannerStatus::REJECTED, message, asked.robot);
    }
    let executing = accept(server, handle, refusal, &state.log, what).await?;
    let wait = state.params().costmap_update_timeout;
    if state.map.is_none() && wait > 0.0 {
        state
            .log
            .info(&format!("{what}: waiting up to {wait:.2} s for a map"));
        let mut ready = state.map_ready.subscribe();
        tokio::spawn(async move {
            let limit = std::time::Duration::from_secs_f64(wait);
            let _ = tokio::time::timeout(limit, ready.wait_for(|&r| r)).await;
            resume(Waited { executing, goal });
        });
        return None;
    }
    resolved(state, results, executing, &goal, asked, resolve, failed)
}

/// A goal back from waiting for a map: aborted with `codes.0` (the action's TIMEOUT) when none
/// came, or `codes.1` (its UNKNOWN) when the node stopped serving meanwhile; else resolved as
/// [`take_goal`] does.
#[allow(clippy::too_many_arguments)]
pub(super) fn resume_goal<G, R, T>(
    state: &NodeState,
    results: &ResultSender<G, R>,
    waited: Waited<G>,
    asked: Asked<'_>,
    codes: (u16, u16),
    resolve: impl FnOnce(&G) -> Result<T, Failure>,
    failed: impl FnOnce(u16, String, Header) -> R,
) -> Option<Taken<G, T>>
where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
{
    let Waited { executing, goal } = waited;
    let cause = match (state.not_serving(), &state.map) {
        (Some(why), _) => Some((codes.1, why)),
        (None, None) => Some((codes.0, COSTMAP_TIMED_OUT.to_string())),
        (None, Some(_)) => None,
    };
    let resolve_now = |g: &G| match cause {
        Some(failure) => Err(failure),
        None => resolve(g),
    };
    resolved(state, results, executing, &goal, asked, resolve_now, failed)
}

/// `goal` resolved by `resolve` into what its plan needs, or aborted with the code.
fn resolved<G, R, T>(
    state: &NodeState,
    results: &ResultSender<G, R>,
    executing: ExecutingGoalHandle<G>,
    goal: &G,
    asked: Asked<'_>,
    resolve: impl FnOnce(&G) -> Result<T, Failure>,
    failed: impl FnOnce(u16, String, Header) -> R,
) -> Option<Taken<G, T>>
where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
{
    let params = state.params();
    let header = state.header(&params.global_frame);
    match resolve(goal) {
        Ok(resolved) => Some(Taken {
            executing,
            resolved,
            params,
            header,
        }),
        Err((code, message)) => {
            let line = format!("{} aborted ({code}): {message}", asked.what);
            state.log.warn(&line);
            publish_refusal(state, PlannerStatus::FAILED, line, asked.robot);
            let result = failed(code, message, header);
            let _ = results.send((executing, GoalEndStatus::Aborted, result));
            None
        }
    }
}

/// Publishes a refused goal's `planner_status` (no path, no markers) through the node's loop.
pub(super) fn publish_refusal(
    state: &NodeState,
    status: u8,
    message: String,
    robot: Option<usize>,
) {
    let out = ActionOutput {
        path: None,
        markers: None,
        status: state.status(status, &message),
        replan: false,
        robot,
    };
    let _ = state.events.send(Event::Publish(Box::new(out)));
}

/// Makes goal `id` the running one, preempting the one before: its end flag and cancel flag.
pub(super) fn start_running(
    running: &mut Option<ActionGoal>,
    id: GoalId,
) -> (Arc<AtomicU8>, Arc<AtomicBool>) {
    if let Some(old) = running.take() {
        old.end.store(PREEMPTED, Ordering::Relaxed);
        old.cancel.store(true, Ordering::Relaxed);
    }
    let end = Arc::new(AtomicU8::new(RUNNING));
    let cancel = Arc::new(AtomicBool::new(false));
    *running = Some(ActionGoal {
        id,
        end: Arc::clone(&end),
        cancel: Arc::clone(&cancel),
    });
    (end, cancel)
}

/// How a goal stopped early ends: its status, whether its code is the action's UNKNOWN (else
/// NONE), and the message; `None` when it ran to its end.
pub(super) fn early_end(ended: u8) -> Option<(GoalEndStatus, bool, &'static str)> {
    match ended {
        PREEMPTED => Some((GoalEndStatus::Aborted, true, "preempted by a newer goal")),
        CANCELED => Some((GoalEndStatus::Canceled, false, "canceled")),
        DEACTIVATED => Some((GoalEndStatus::Aborted, true, "the planner was deactivated")),
        _ => None,
    }
}

/// Nav2's warning when a plan took longer than `1 / expected_hz` seconds.
pub(super) fn warn_if_slow(log: &Logger, expected_hz: f64, elapsed_s: f64) {
    if expected_hz > 0.0 && elapsed_s > 1.0 / expected_hz {
        log.warn(&format!(
            "planner loop missed its desired rate of {expected_hz:.4} Hz: this plan took {:.1} ms",
            elapsed_s * 1e3
        ));
    }
}

/// A cancel request: the running goal, if it names it, stops and ends canceled.
pub(super) async fn cancel<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    running: &mut Option<ActionGoal>,
    handle: CancelHandle,
    log: &Logger,
    what: &str,
) where
    G: ros2_client::Message + Clone + Send + Sync + 'static,
    R: ros2_client::Message + Clone + Send + Sync + 'static,
    F: ros2_client::Message + Send + Sync + 'static,
{
    let named = running
        .as_ref()
        .filter(|g| handle.contains_goal(&g.id))
        .map(|g| g.id);
    if let Some(g) = named.and_then(|_| running.take()) {
        g.end.store(CANCELED, Ordering::Relaxed);
        g.cancel.store(true, Ordering::Relaxed);
        log.info(&format!("{what}: goal canceled"));
    }
    let _ = server
        .respond_to_cancel_requests(&handle, named.into_iter())
        .await;
}
