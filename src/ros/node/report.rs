//! What a finished plan says on `planner_status` and in the log, the same for a `goal_pose`
//! plan, a replan after a map change and a `compute_path_to_pose` goal.

use crate::core::path::Path;
use crate::core::planner::Plan;
use crate::core::smooth::Smoother;
use crate::ros::jobs::JobOutput;
use crate::ros::msgs::tql_planner::PlannerStatus;

/// A job's reference figures, taken before its plan is moved out.
#[derive(Clone, Copy, Debug)]
pub(super) struct Reference {
    optimal_length: Option<usize>,
    optimal_cost: Option<f64>,
    path_cost: Option<f64>,
    astar_expanded: Option<u64>,
}

impl Reference {
    pub(super) fn of(out: &JobOutput) -> Self {
        Reference {
            optimal_length: out.optimal_length,
            optimal_cost: out.optimal_cost,
            path_cost: out.path_cost,
            astar_expanded: out.astar_expanded,
        }
    }
}

/// The log line of a finished plan: `{what}: N moves (A*: M), cost C (A*: C*), converged after
/// E episodes`, and for a replan what it reused or that it fell back.
pub(super) fn plan_line(what: &str, plan: &Plan, path: &Path, out: &Reference) -> String {
    let l = &plan.learning;
    let mut line = format!(
        "{what}: {} moves (A*: {}), cost {} (A*: {}), {} after {} episodes",
        path.moves(),
        out.optimal_length.map_or("?".into(), |o| o.to_string()),
        out.path_cost.map_or("?".into(), |c| format!("{c:.3}")),
        out.optimal_cost.map_or("?".into(), |c| format!("{c:.3}")),
        if l.converged() {
            "converged"
        } else {
            "not converged"
        },
        l.episodes,
    );
    let e = &plan.escapes;
    if let Some(s) = &e.start {
        line.push_str(&format!(
            ", out of the inscribed band in {} moves (cost {:.3})",
            s.moves(),
            s.cost
        ));
    }
    if let Some(g) = &e.goal {
        line.push_str(&format!(
            ", into the goal in the inscribed band in {} moves (cost {:.3})",
            g.moves(),
            g.cost
        ));
    }
    if let Some(r) = &plan.repair {
        let estimate = if r.fresh_estimate > 0 {
            format!("{}", r.fresh_estimate)
        } else {
            "unknown".into()
        };
        if r.fell_back {
            line.push_str(&format!(
                ", planned afresh (a large change, or the repair's work {} passed its bound {}; a fresh plan's estimate {})",
                r.work,
                bound_text(r.bound),
                estimate
            ));
        } else {
            line.push_str(&format!(
                ", {} cells tested (a fresh A*: {}), {} kept cells reused, work {} against a fresh plan's estimate {} (bound {}){}",
                l.lookahead_tested,
                out.astar_expanded.map_or("?".into(), |e| e.to_string()),
                r.tail.len(),
                r.work,
                estimate,
                bound_text(r.bound),
                if r.kept_path { ", the kept path kept" } else { "" }
            ));
            if r.floor_values {
                line.push_str(", guided by the goal's floor values");
            }
        }
    }
    line
}

/// For a plan to a cached goal: `, the goal's values cached: W cells processed against a fresh
/// A*'s E (S saved)`.
pub(super) fn cache_line(plan: &Plan, out: &Reference) -> String {
    let work = plan.repair.as_ref().map_or(0, |r| r.work);
    match out.astar_expanded {
        Some(e) => format!(
            ", the goal's values cached: {work} cells processed against a fresh A*'s {e} ({} saved)",
            e.saturating_sub(work)
        ),
        None => format!(", the goal's values cached: {work} cells processed"),
    }
}

/// The published path's length beside the grid path's, for the log line and the status
/// message: `, P m as published (S; the grid path G m)`.
pub(super) fn lengths(published_m: f64, grid_m: f64, smoother: Smoother) -> String {
    format!(
        ", {published_m:.3} m as published ({} smoother; the grid path {grid_m:.3} m)",
        smoother.name()
    )
}

/// A work bound for the log: `none` when unbounded.
fn bound_text(bound: u64) -> String {
    if bound == u64::MAX {
        "none".into()
    } else {
        bound.to_string()
    }
}

/// Fills `st` with a finished plan's figures.
pub(super) fn fill(st: &mut PlannerStatus, plan: &Plan, path: &Path, out: &Reference) {
    let l = &plan.learning;
    st.episode = l.episodes;
    st.episode_steps = l.episode_lengths.last().copied().unwrap_or(0);
    st.path_length = path.moves() as i32;
    st.optimal_length = out.optimal_length.map_or(-1, |o| o as i32);
    st.path_cost = out.path_cost.unwrap_or(-1.0);
    st.optimal_cost = out.optimal_cost.unwrap_or(-1.0);
    st.converged = l.converged();
    st.cells_tested = l.lookahead_tested;
    st.is_replan = plan.repair.is_some();
    st.fell_back = plan.repair.as_ref().is_some_and(|r| r.fell_back);
    st.astar_expanded = out.astar_expanded.unwrap_or(0);
}
