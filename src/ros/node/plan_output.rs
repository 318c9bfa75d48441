//! A finished plan as `compute_path_to_pose` and a fleet robot's `goal_pose` publish it: the
//! path, its log line and `planner_status`, the Q-value markers, and what it learned for the
//! goal-value cache. One place, so that both say the same of the same plan.

use super::state::Logger;
use crate::core::cell::Coord;
use crate::core::grid::Grid;
use crate::core::smooth::Smoother;
use crate::core::value_cache::CachedGoal;
use crate::ros::convert::{self, MapFrame, MarkerCaps};
use crate::ros::jobs::JobOutput;
use crate::ros::msgs::nav_msgs::Path;
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use std::sync::Arc;

/// What a plan's outputs are made with.
pub(super) struct OutputSpec {
    /// The interface in the log line (`compute_path_to_pose`, `robot1/goal_pose`).
    pub(super) what: String,
    /// The map's frame and geometry.
    pub(super) frame: MapFrame,
    /// How the path is smoothed.
    pub(super) smoother: Smoother,
    /// The path's header.
    pub(super) header: Header,
    /// The goal's yaw, for the last pose.
    pub(super) yaw: f64,
    /// `use_final_approach_orientation`.
    pub(super) final_approach: bool,
    /// Whether the plan learned from the goal-value cache.
    pub(super) cached: bool,
    /// The markers' caps.
    pub(super) caps: MarkerCaps,
    /// The goal cell, the cache's key.
    pub(super) goal_cell: Coord,
}

/// A plan's outputs.
pub(super) struct Published {
    /// The path, smoothed.
    pub(super) path: Path,
    /// The learned table's markers.
    pub(super) markers: MarkerArray,
    /// What it learned, for the cache.
    pub(super) learned: Box<CachedGoal>,
}

/// `out`'s outputs, its line logged and its figures filled into `status`; `None` when it has
/// no path.
pub(super) fn published(
    out: JobOutput,
    grid: &Arc<Grid>,
    spec: &OutputSpec,
    status: &mut PlannerStatus,
    log: &Logger,
) -> Option<Published> {
    let reference = super::report::Reference::of(&out);
    let learn_ms = out.learn_ms;
    let plan = out.result.ok()?;
    let p = plan.learning.path.clone()?;
    let frame = &spec.frame;
    let path = convert::path_msg(
        frame,
        grid,
        &[p.cells()],
        spec.smoother,
        spec.header.clone(),
        spec.yaw,
        spec.final_approach,
    );
    let lengths = super::report::lengths(
        convert::length_m(&path),
        p.length(grid) * frame.resolution,
        spec.smoother,
    );
    let mut message = super::report::plan_line(&spec.what, &plan, &p, &reference);
    message.push_str(&lengths);
    if spec.cached {
        message.push_str(&super::report::cache_line(&plan, &reference));
    }
    message.push_str(&format!(", {learn_ms:.3} ms"));
    log.info(&message);
    status.message = message;
    super::report::fill(status, &plan, &p, &reference);
    status.goal_cached = spec.cached;
    let markers = convert::q_markers(frame, grid, &plan.q_table, spec.caps, spec.header.clone());
    let learned = Box::new(CachedGoal::of_plan(Arc::clone(grid), spec.goal_cell, plan));
    Some(Published {
        path,
        markers,
        learned,
    })
}
