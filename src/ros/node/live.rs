//! The node's live view (`foxglove_port`): the map as it is taken, each goal's learning episode
//! by episode, every plan and status the node publishes, and the robot's pose from TF.

use crate::core::episodes::{EpisodeReport, EpisodeView};
use crate::core::grid::Grid;
use crate::live::{Live, LiveConfig, LiveError, LiveFrame, LiveWatch, Topic};
use crate::ros::convert::MapFrame;
use crate::ros::jobs::{self, JobInput, JobOutput};
use crate::ros::msgs::nav_msgs::Path;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::params::NodeParams;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Most `/tf` messages a second.
const TF_HZ: f64 = 10.0;
/// Most poses kept in `/driven`.
const MAX_DRIVEN: usize = 10_000;

/// What the view remembers between messages.
#[derive(Default)]
struct Seen {
    frame: Option<LiveFrame>,
    driven: Vec<(f64, f64, f64)>,
    last_tf: Option<Instant>,
    last_driven: Option<Instant>,
    /// How many driven poses the last `/driven` message held.
    driven_sent: usize,
}

/// The node's live view.
pub(super) struct NodeLive {
    live: Live,
    frame_id: String,
    seen: Mutex<Seen>,
}

impl NodeLive {
    /// Starts the view when `foxglove_port` is set; `None` when it is 0.
    pub(super) async fn start(
        p: &NodeParams,
        node_name: &str,
    ) -> Result<Option<Arc<Self>>, LiveError> {
        if p.foxglove_port == 0 {
            return Ok(None);
        }
        let config = LiveConfig {
            host: p.foxglove_host.clone(),
            port: p.foxglove_port as u16,
            grid_hz: p.foxglove_rate,
            max_cells: p.foxglove_max_cells as usize,
        };
        let live = Live::start_async(config, node_name).await?;
        Ok(Some(Arc::new(NodeLive {
            live,
            frame_id: p.global_frame.clone(),
            seen: Mutex::new(Seen::default()),
        })))
    }

    /// The port it listens on.
    pub(super) fn port(&self) -> u16 {
        self.live.port()
    }

    fn seen(&self) -> std::sync::MutexGuard<'_, Seen> {
        self.seen.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The frame of the map last taken.
    pub(super) fn frame(&self) -> Option<LiveFrame> {
        self.seen().frame.clone()
    }

    /// A map (or costmap) was taken: it is sent at once.
    pub(super) fn on_map(&self, frame: &MapFrame, grid: &Grid) {
        let f = LiveFrame {
            frame_id: self.frame_id.clone(),
            resolution: frame.resolution,
            origin: (frame.origin_x, frame.origin_y),
        };
        LiveWatch::new(&self.live, f.clone(), "map").map(grid);
        self.seen().frame = Some(f);
    }

    /// A watch of one job, for its learning thread; `None` before any map.
    pub(super) fn watch<'a>(&'a self, run: &str) -> Option<LiveWatch<'a>> {
        let frame = self.frame()?;
        Some(LiveWatch::new(&self.live, frame, run))
    }

    /// A plan the node published on `plan`.
    pub(super) fn on_plan(&self, path: &Path) {
        let Some(frame) = self.frame() else { return };
        let poses: Vec<(f64, f64, f64)> = path
            .poses
            .iter()
            .map(|p| {
                let o = &p.pose.orientation;
                let yaw =
                    (2.0 * (o.w * o.z + o.x * o.y)).atan2(1.0 - 2.0 * (o.y * o.y + o.z * o.z));
                (p.pose.position.x, p.pose.position.y, yaw)
            })
            .collect();
        self.live.send_poses(Topic::Plan, &frame, &poses);
    }

    /// A status the node published on `planner_status`.
    pub(super) fn on_status(&self, status: &PlannerStatus) {
        self.live.send_json(Topic::Status, status);
    }

    /// The robot's pose, as TF gives it: sent at most [`TF_HZ`] times a second, and kept in the
    /// driven poses when it moved.
    pub(super) fn on_robot(&self, child: &str, pose: (f64, f64, f64)) {
        let now = Instant::now();
        let mut seen = self.seen();
        let Some(frame) = seen.frame.clone() else {
            return;
        };
        if seen
            .last_tf
            .is_some_and(|t| now - t < Duration::from_secs_f64(1.0 / TF_HZ))
        {
            return;
        }
        seen.last_tf = Some(now);
        self.live.send_robot(&frame, child, pose);
        let moved = seen
            .driven
            .last()
            .is_none_or(|l| (l.0 - pose.0).hypot(l.1 - pose.1) >= frame.resolution / 2.0);
        if moved && seen.driven.len() < MAX_DRIVEN {
            seen.driven.push(pose);
        }
        // New poses go out at the grid rate: a move between two sends is sent with the next.
        let every = Duration::from_secs_f64(1.0 / self.live.config().grid_hz);
        if seen.driven.len() > seen.driven_sent && seen.last_driven.is_none_or(|t| now - t >= every)
        {
            seen.last_driven = Some(now);
            seen.driven_sent = seen.driven.len();
            self.live.send_poses(Topic::Driven, &frame, &seen.driven);
        }
    }
}

/// [`run_job`] on the blocking pool once one of `slots` (`max_parallel_plans`) is free: how the
/// actions' and services' plans run, each on its own, up to that many at once.
pub(super) async fn run_job_in_slot(
    slots: Arc<tokio::sync::Semaphore>,
    live: Option<Arc<NodeLive>>,
    run: String,
    input: JobInput,
    cancel: Arc<AtomicBool>,
) -> Result<JobOutput, tokio::task::JoinError> {
    let slot = slots.acquire_owned().await;
    tokio::task::spawn_blocking(move || {
        let _slot = slot;
        run_job(live.as_deref(), &run, input, &cancel, &mut |_| {})
    })
    .await
}

/// Runs a planning job, watched by the live view when there is one (its final values and plan
/// are sent at the end): the one way every job of the node runs.
pub(super) fn run_job(
    live: Option<&NodeLive>,
    run: &str,
    input: JobInput,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&EpisodeReport),
) -> JobOutput {
    let Some(mut watch) = live.and_then(|l| l.watch(run)) else {
        return jobs::run(input, cancel, progress);
    };
    let grid = Arc::clone(&input.grid);
    let out = {
        let mut see = |v: &EpisodeView<'_>| watch.seen(v);
        jobs::run_watched(input, cancel, progress, Some(&mut see))
    };
    if let Ok(plan) = &out.result {
        let path = plan.learning.path.as_ref().map(|p| p.cells());
        watch.finish(&grid, &plan.q_table, path);
    }
    out
}
