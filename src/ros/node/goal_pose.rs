//! The life of a planning job the node runs for itself: a `goal_pose` goal, or a replan after a
//! map change. It starts on the blocking pool, reports progress as status, and its finished plan
//! is published and held for the next map change. The actions start their own jobs
//! (`action_server.rs`) and publish through `Event::Publish`.

use super::state::{
    ActionOutput, ActiveJob, Event, FramedPose, JobKind, NodeState, PlanState, Publishers,
};
use crate::core::episodes::EpisodeReport;
use crate::core::planner::{Kept, Query};
use crate::core::value_cache::CachedGoal;
use crate::ros::convert::{self, MarkerCaps};
use crate::ros::jobs::{JobInput, JobOutput};
use crate::ros::msgs::geometry_msgs::PoseStamped;
use crate::ros::msgs::tql_planner::PlannerStatus;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

impl NodeState {
    /// Starts learning `query` on the blocking pool, cancelling the job in progress (the latest
    /// goal wins). Progress and the result come back as events.
    pub(super) fn start_job(
        &mut self,
        query: Query,
        goal_yaw: f64,
        kind: JobKind,
        warm: Option<Kept>,
    ) -> Option<Publishers> {
        let map = self.map.as_ref()?;
        if let Some(old) = self.active.take() {
            old.cancel.store(true, Ordering::Relaxed);
        }
        self.next_job += 1;
        let id = self.next_job;
        let cancel = Arc::new(AtomicBool::new(false));
        let params = self.params();
        let job_grid = Arc::clone(&map.grid);
        let input = JobInput {
            grid: Arc::clone(&job_grid),
            query,
            settings: params.settings.clone(),
            warm,
        };
        let events = self.events.clone();
        let flag = Arc::clone(&cancel);
        let every = params.status_every_episodes.max(1) as u32;
        let live = self.live.clone();
        let run = match kind {
            JobKind::Goal => format!("goal cell {}", query.goal),
            JobKind::Replan { .. } => format!("replan to cell {}", query.goal),
        };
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
            let out = super::live::run_job(live.as_deref(), &run, input, &flag, &mut progress);
            let _ = events.send(Event::Done(id, Box::new(out)));
        });
        self.active = Some(ActiveJob {
            id,
            cancel,
            kind,
            query,
            goal_yaw,
            grid: job_grid,
        });
        None
    }

    /// A `goal_pose` message: checked, turned into a query from the robot, and learned.
    pub(super) async fn on_goal(&mut self, pubs: &Publishers, msg: PoseStamped) {
        if let Some(why) = self.not_serving() {
            return self.reject(pubs, &format!("goal rejected: {why}")).await;
        }
        let goal = FramedPose::of(&msg);
        if let Some(problem) = goal.problem() {
            return self
                .reject(pubs, &format!("goal rejected: {problem}"))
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
        pubs.status(st).await;
    }

    /// A job's progress, its end, or an action's outputs to publish.
    pub(super) async fn on_event(&mut self, pubs: &Publishers, event: Event) {
        match event {
            Event::Progress(id, r) => {
                if self.active.as_ref().is_some_and(|a| a.id == id) {
                    let mut st = self.status(PlannerStatus::LEARNING, "learning");
                    st.episode = r.episode;
                    st.episode_steps = r.steps;
                    st.path_length = r.greedy_length.map_or(-1, |l| l as i32);
                    pubs.status(st).await;
                }
            }
            Event::Done(id, out) => {
                let Some(active) = self.active.take_if(|a| a.id == id) else {
                    return; // preempted by a newer goal
                };
                self.finish(pubs, active, *out).await;
            }
            Event::Completed(entry, processed, ms) => self.on_completed(*entry, processed, ms),
            Event::Learned(entry) => self.keep_learned(vec![*entry]),
            Event::Publish(out) => {
                let ActionOutput {
                    path,
                    markers,
                    mut status,
                    replan,
                    robot,
                } = *out;
                if replan {
                    self.last_replan_episodes = status.episode;
                }
                status.replan_episodes = self.last_replan_episodes;
                if let Some(path) = path {
                    pubs.plan_for(robot, path).await;
                }
                if let Some(markers) = markers {
                    pubs.markers(markers).await;
                }
                pubs.status_for(robot, status).await;
            }
        }
    }

    /// Publishes a finished job's plan, markers and status, and holds the plan.
    pub(super) async fn finish(&mut self, pubs: &Publishers, job: ActiveJob, out: JobOutput) {
        let reference = super::report::Reference::of(&out);
        let plan = match out.result {
            Ok(p) => p,
            Err(e) => {
                let m = format!("planning failed: {e}");
                self.fail(pubs, &m).await;
                return;
            }
        };
        let Some(map) = &self.map else { return };
        let Some(path) = plan.learning.path.clone() else {
            return;
        };
        let params = self.params();
        let header = self.header(&params.global_frame);
        let smoother = params.settings.smoother;
        let msg = convert::path_msg(
            &map.frame,
            &map.grid,
            &[path.cells()],
            smoother,
            header.clone(),
            job.goal_yaw,
            params.use_final_approach_orientation,
        );
        let lengths = super::report::lengths(
            convert::length_m(&msg),
            path.length(&map.grid) * map.frame.resolution,
            smoother,
        );
        pubs.plan(msg).await;
        let caps = MarkerCaps {
            cells: params.max_marker_cells as usize,
            arrows: params.max_marker_arrows as usize,
        };
        let markers = convert::q_markers(&map.frame, &map.grid, &plan.q_table, caps, header);
        pubs.markers(markers).await;
        if let JobKind::Replan { .. } = job.kind {
            self.last_replan_episodes = plan.learning.episodes;
        }
        let what = match job.kind {
            JobKind::Goal => "plan".to_string(),
            JobKind::Replan {
                new_obstacles,
                changed,
            } => {
                if new_obstacles > 0 {
                    format!("replan after {new_obstacles} new obstacle cells")
                } else {
                    format!("replan after {changed} changed cells")
                }
            }
        };
        let mut message = super::report::plan_line(&what, &plan, &path, &reference);
        message.push_str(&lengths);
        if self.report_times {
            message.push_str(&format!(", {:.1} ms", out.learn_ms));
        }
        self.log.info(&message);
        let mut st = self.status(PlannerStatus::SUCCEEDED, &message);
        super::report::fill(&mut st, &plan, &path, &reference);
        // With floor values, the held goal's values go to the cache too, to be completed off
        // the executor into a floor layer that the next replan on a changed map answers from
        // (`floor_kept`). A layer that is one already needs nothing.
        let learning = &params.settings.learning;
        let floor_pending = !plan.goal_values.as_ref().is_some_and(|l| l.is_floor());
        if learning.replan_goal_values
            && learning.replan_floor_values
            && params.settings.value_cache_complete
            && floor_pending
        {
            let entry = CachedGoal::of_plan(Arc::clone(&job.grid), job.query.goal, plan.clone());
            self.keep_learned(vec![entry]);
        }
        self.plan = Some(PlanState {
            grid: Arc::clone(&job.grid),
            query: job.query,
            goal_yaw: job.goal_yaw,
            converged: plan.learning.converged(),
            fresh_work: plan.fresh_work,
            goal_values: plan.goal_values,
            q_table: plan.q_table,
            path: path.cells().to_vec(),
        });
        pubs.status(st).await;
    }
}
