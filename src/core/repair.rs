//! Repairing a kept Q-table after the map changed, so that a replan reuses what is still true and
//! stays optimal (`replan_repair`, on in the scaled profile).
//!
//! The scaled learner's values are optimistic (an upper bound of each cell's true return) and
//! consistent; its converged path's cells carry their exact returns. A map change affects them
//! as follows:
//!
//! - **Costs rose** (new obstacles, dearer cells): every kept value stays optimistic and
//!   consistent, so nothing needs lifting. The kept path's cells after its last changed move
//!   still have their exact returns (their way to the goal costs what it did, and nothing got
//!   cheaper), so they are marked exact: the replan's search stops where it reaches one of them
//!   (path reuse, as in Multipath Adaptive A*), its episode ends there, and the plan is the
//!   walked part spliced onto the kept tail.
//! - **Costs fell** (removed obstacles, cheaper cells): a kept value may now be too low. A path
//!   through a lowered cell (or past one, on a diagonal it no longer blocks) costs at least the
//!   octile distance to the lowered cells' bounding box grown by a cell, plus the box's octile
//!   distance to the goal; each kept value is lifted to that bound
//!   where it was below, and rows written from the old values are let go
//!   ([`QTable::forget_row`]), which restores optimism and consistency (the largest of two
//!   consistent value functions is consistent). Tail cells whose values or rows this touched are
//!   not marked exact.
//! - **Large changes**: when more than `replan_fallback_share` of the map's cells changed, the
//!   table is dropped and the replan is a fresh plan ([`Repair::fell_back`]).
//! - **Costs fell, by default**: lifting the values costs more than it saves (the lifted region
//!   is searched again, and the lift reads every kept value): measured 1.5 to 2 times a fresh
//!   learner's time with `bench --replan` (README "Replanning"), so unless
//!   `replan_repair_lowered` is on, a replan after costs fell is a fresh plan too.
//!
//! Formula 5 is applied before the repair, as without it: `r_b` on every move into a new obstacle.
//!
//! # Interpretations
//!
//! - **When it applies.** Undiscounted tables with the obstacle-free prior (the scaled profile);
//!   the bounds are returns of `gamma` 1. The path is reused only when the previous plan
//!   converged on the Bellman residual (its values are then exact along it) and ends at the goal.
//!   Otherwise the kept table is used as it is, with formula 5 (the paper's replan).

use crate::core::cell::{CellId, Coord};
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::params::LearningParams;
use crate::core::path::Path;
use crate::core::qtable::QTable;
use crate::core::relax;

/// Side of the tiles the lowered cells are grouped in, one bounding box per tile.
const LOWERED_TILE: i64 = 32;

/// Tail cells (from the change on) whose neighbours are marked near-exact: a replan's search
/// rejoins the tail just past the change, and marking the whole tail of a long path would cost
/// more than the search.
const NEAR_MARKED: usize = 128;

/// Tail cells (from the change on) marked exact: the search stops on the first it reaches, just
/// past the change as a rule; a detour that rejoins the path later runs on to the goal.
const EXACT_MARKED: usize = 1024;

/// Fewest cells of work bound at which fallbacks are predicted: below it a search costs too
/// little for a wasted one to matter, and the transfer is kept.
pub const PREDICT_MIN_BOUND: u64 = 256;

/// Share of the way left past which a stretch to search before the reused tail makes the
/// replan plan afresh on a costmap (`replan_work_bound` on).
const TAIL_SHARE: f64 = 0.5;

/// What a repair did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Repair {
    /// The change was too large, the table unusable, or the replan's work passed its bound:
    /// the replan starts afresh.
    pub fell_back: bool,
    /// Cells the repair and the replan's search worked on (the propagation's values and
    /// backups, then the cells tested), against `bound`.
    pub work: u64,
    /// The work bound (`replan_work_bound` times the fresh estimate; `u64::MAX` when unbounded).
    pub bound: u64,
    /// What a fresh plan from the robot's cell was estimated to test (0 when unknown).
    pub fresh_estimate: u64,
    /// The kept path from the robot's cell came back unchanged (`replan_keep_path`).
    pub kept_path: bool,
    /// Repairs left waiting in the table for a later replan ([`crate::core::deferred`]).
    pub deferred: usize,
    /// Kept values lifted because costs fell.
    pub values_raised: usize,
    /// Written rows let go.
    pub rows_forgotten: usize,
    /// The kept path's exact tail the replan may end on (its first cell on), empty when none.
    pub tail: Vec<CellId>,
    /// The goal's floor values answered (`replan_floor_values`): a search they guided, its
    /// work in processed cells of four expansions each.
    pub floor_values: bool,
}

/// Whether a replan after `change` plans afresh under `params` (with `replan_repair` on; without
/// it, as in the paper, the kept table is always used): the change is past the fallback size
/// for `grid`, or costs fell and `replan_repair_lowered` is off.
pub fn falls_back(grid: &Grid, change: &MapChange, params: &LearningParams) -> bool {
    let lowered = !params.replan_repair_lowered && !change.lowered().is_empty();
    let large = change.len() as f64 > params.replan_fallback_share * grid.len() as f64;
    params.replan_repair && (lowered || large)
}

/// Repairs `q` (already bound to `grid`'s prior, formula 5 applied) for a replan to `goal` after
/// `change`, for a robot at `start`; `previous` is the converged path of the last plan, if
/// any. The propagation after costs fell stops past `budget` cells of work and the repair
/// falls back.
#[allow(clippy::too_many_arguments)]
pub fn repair(
    grid: &Grid,
    start: CellId,
    goal: CellId,
    params: &LearningParams,
    q: &mut QTable,
    change: &MapChange,
    previous: Option<&Path>,
    budget: u64,
) -> Repair {
    let mut out = Repair {
        bound: budget,
        ..Repair::default()
    };
    q.clear_exact();
    let applies = params.replan_repair
        && q.has_prior()
        && params.gamma == 1.0
        && params.reward_step < 0.0
        && q.cells() == grid.len();
    if !applies {
        return out;
    }
    let eight = grid.connectivity().action_count() == 8;
    let goal_at = grid.coord(goal);
    let propagate =
        params.replan_propagate_lowered && (!change.lowered().is_empty() || q.has_deferred());
    // Grown by a cell: a lowered cell also opens the diagonals past it (corner cutting), whose
    // ends are its neighbours, so every path a lowered cell shortens passes a grown box.
    let boxes: Vec<(Coord, Coord)> = if propagate {
        Vec::new()
    } else {
        change
            .lowered_boxes(grid, LOWERED_TILE)
            .into_iter()
            .map(|(lo, hi)| {
                (
                    Coord::new(lo.x - 1, lo.y - 1),
                    Coord::new(hi.x + 1, hi.y + 1),
                )
            })
            .collect()
    };
    let (r, reward_goal) = (params.reward_step, params.reward_goal);
    // The value of the cheapest path through a lowered cell: a lower bound of its cost is the
    // distance to a box plus the box's distance to the goal.
    let bound = |at: Coord| -> f64 {
        if boxes.is_empty() {
            return f64::NEG_INFINITY;
        }
        let d = boxes
            .iter()
            .map(|&(lo, hi)| {
                distance_to_box(at, lo, hi, eight) + distance_to_box(goal_at, lo, hi, eight)
            })
            .fold(f64::INFINITY, f64::min);
        // Never above the obstacle-free value: the box's two nearest points may differ, so the
        // box bound alone can beat the straight line, and values above the prior's would not
        // be consistent with the cells that still read it.
        let direct = distance_to_box(at, goal_at, goal_at, eight);
        reward_goal - r + r * d.max(direct)
    };
    let mut disturbed: Vec<CellId> = Vec::new();
    if propagate {
        let env = crate::core::env::Env::new(grid, goal, params);
        let floor = previous.map_or(f64::NEG_INFINITY, |p| return_from(&env, p.cells(), start));
        let relaxed = relax::propagate_lowered(&env, q, change, start, floor, budget);
        out.work = relaxed.work;
        out.values_raised = relaxed.raised.len();
        out.deferred = relaxed.deferred;
        if relaxed.exhausted || relaxed.work > budget {
            out.fell_back = true;
            return out;
        }
        // A tail cell whose value did not rise is still exact: the consistent values never
        // undervalue it, and its unchanged tail still earns what it did.
        disturbed = relaxed.raised;
    } else if !boxes.is_empty() {
        let raised = q.raise_state_values(|c, v| if c == goal { v } else { bound(grid.coord(c)) });
        out.values_raised = raised.len();
        // Rows that read a lifted value, or an old move into a lowered cell, or whose entries
        // fall below the bound through some successor, read through the values again.
        let mut forget: Vec<CellId> = Vec::new();
        for &c in raised.iter().chain(change.lowered()) {
            forget.push(c);
            for a in 0..grid.connectivity().action_count() {
                if let Some(n) = grid.target(c, a) {
                    forget.push(n);
                }
            }
        }
        let env = crate::core::env::Env::new(grid, goal, params);
        for c in q.written_cells().collect::<Vec<_>>() {
            let low = (0..env.actions()).any(|a| {
                let t = env.step(c, a);
                if t.bumped {
                    return false;
                }
                let floor = if t.terminal {
                    t.reward
                } else {
                    t.reward + bound(grid.coord(t.next))
                };
                q.get(c, a) < floor
            });
            if low {
                forget.push(c);
            }
        }
        forget.sort_unstable();
        forget.dedup();
        for &c in &forget {
            q.forget_row(c);
        }
        out.rows_forgotten = forget.len();
        disturbed = raised;
        disturbed.extend(forget);
        disturbed.sort_unstable();
        disturbed.dedup();
    }
    let Some(previous) = previous else {
        return out;
    };
    let cells = previous.cells();
    if cells.last() != Some(&goal) {
        return out;
    }
    // The tail begins after the last move the change touched and the last disturbed cell.
    let first = tail_start(grid, change, cells, |c, at| {
        // A cell whose value came from a row rather than a kept value was not lifted above:
        // its value is exact only if no path through a lowered cell may beat it.
        let beaten = !boxes.is_empty() && c != goal && bound(at) > q.state_value(c);
        beaten || (!disturbed.is_empty() && disturbed.binary_search(&c).is_ok())
    });
    if budget >= PREDICT_MIN_BOUND && long_search_before_tail(grid, params, cells, start, first) {
        out.fell_back = true;
        return out;
    }
    if first + 1 >= cells.len() {
        return out; // nothing but the goal is left to reuse
    }
    // The robot stands on the exact tail: the rest of the way is known, and the episode ends
    // on its own cell, so nothing else needs a mark.
    if let Some(at) = cells[first..].iter().position(|&c| c == start) {
        q.mark_exact(start);
        out.tail = cells[first + at..].to_vec();
        return out;
    }
    let last = (cells.len() - 1).min(first + EXACT_MARKED);
    for (k, &c) in cells[first..last].iter().enumerate() {
        q.mark_exact(c);
        if k < NEAR_MARKED {
            for a in 0..grid.connectivity().action_count() {
                if let Some(n) = grid.can_move(c, a) {
                    q.mark_near_exact(n);
                }
            }
        }
    }
    out.tail = cells[first..].to_vec();
    out
}

/// What the part of `path` from `start` on earns on `env`'s map: `NEG_INFINITY` when `start`
/// is not on it, it does not end at the goal, or a move of it is no longer legal.
fn return_from(env: &crate::core::env::Env<'_>, path: &[CellId], start: CellId) -> f64 {
    let Some(at) = path.iter().position(|&c| c == start) else {
        return f64::NEG_INFINITY;
    };
    if path.last() != Some(&env.goal) {
        return f64::NEG_INFINITY;
    }
    let mut total = 0.0;
    for pair in path[at..].windows(2) {
        let Some(t) = (0..env.actions())
            .map(|a| env.step(pair[0], a))
            .find(|t| !t.bumped && t.next == pair[1])
        else {
            return f64::NEG_INFINITY;
        };
        total += t.reward;
    }
    total
}

/// On a costmap, a search from the robot re-expands the old search's closed cells up to where
/// it rejoins the tail (their values are the old search's `f - g`, one plateau), about what a
/// fresh plan expands over that stretch: when the stretch before the tail (starting at index
/// `first` of `cells`) is most of the way left from `start`, a fresh plan is cheaper than the
/// attempt and the fallback after it.
fn long_search_before_tail(
    grid: &Grid,
    params: &LearningParams,
    cells: &[CellId],
    start: CellId,
    first: usize,
) -> bool {
    if !(grid.has_costs() && params.replan_work_bound > 0.0 && params.replan_predict_fallback) {
        return false;
    }
    let Some(at) = cells.iter().position(|&c| c == start) else {
        return false;
    };
    let remaining = (cells.len() - 1 - at) as f64;
    first.saturating_sub(at) as f64 > TAIL_SHARE * remaining
}

/// Whether a replan from `start` after `change` would search most of the way left before the
/// kept path's unchanged tail (`long_search_before_tail`), told from the change alone, before
/// formula 5 or any repair is spent on it.
pub fn predicts_long_search(
    grid: &Grid,
    params: &LearningParams,
    change: &MapChange,
    previous: Option<&Path>,
    start: CellId,
) -> bool {
    let Some(cells) = previous.map(Path::cells) else {
        return false;
    };
    let first = tail_start(grid, change, cells, |_, _| false);
    long_search_before_tail(grid, params, cells, start, first)
}

/// Where the unchanged tail of `cells` begins: after the last move the change touched, the last
/// cell it blocked, and the last cell `also` names (by cell and coordinates). Only cells within
/// a cell of a changed one can be touched: the others are told by their coordinates alone,
/// without reading the map (a long path's cells are far apart in memory).
fn tail_start(
    grid: &Grid,
    change: &MapChange,
    cells: &[CellId],
    mut also: impl FnMut(CellId, Coord) -> bool,
) -> usize {
    let reach = change_box(grid, change);
    for i in (0..cells.len()).rev() {
        let c = cells[i];
        let at = grid.coord(c);
        let near = reach.is_some_and(|(lo, hi)| {
            at.x >= lo.x - 1 && at.x <= hi.x + 1 && at.y >= lo.y - 1 && at.y <= hi.y + 1
        });
        let moved = near && i + 1 < cells.len() && change.touches_move(grid, c, cells[i + 1]);
        if moved || (near && grid.is_blocked(c)) || also(c, at) {
            return i + 1;
        }
    }
    0
}

/// The bounding box of every changed cell, if any.
fn change_box(grid: &Grid, change: &MapChange) -> Option<(Coord, Coord)> {
    change
        .raised()
        .iter()
        .chain(change.lowered())
        .map(|&c| grid.coord(c))
        .fold(None, |b: Option<(Coord, Coord)>, p| {
            Some(match b {
                None => (p, p),
                Some((lo, hi)) => (
                    Coord::new(lo.x.min(p.x), lo.y.min(p.y)),
                    Coord::new(hi.x.max(p.x), hi.y.max(p.y)),
                ),
            })
        })
}

/// Octile (8-connected) or Manhattan distance from `at` to the nearest cell of the box.
fn distance_to_box(at: Coord, lo: Coord, hi: Coord, eight: bool) -> f64 {
    let dx = (lo.x - at.x).max(at.x - hi.x).max(0) as f64;
    let dy = (lo.y - at.y).max(at.y - hi.y).max(0) as f64;
    if eight {
        dx.max(dy) - dx.min(dy) + std::f64::consts::SQRT_2 * dx.min(dy)
    } else {
        dx + dy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_a_box_is_zero_inside_and_octile_outside() {
        let (lo, hi) = (Coord::new(2, 2), Coord::new(4, 3));
        assert_eq!(distance_to_box(Coord::new(3, 3), lo, hi, true), 0.0);
        assert_eq!(distance_to_box(Coord::new(0, 3), lo, hi, true), 2.0);
        let d = distance_to_box(Coord::new(0, 0), lo, hi, true);
        assert!((d - 2.0 * std::f64::consts::SQRT_2).abs() < 1e-12);
        assert_eq!(distance_to_box(Coord::new(0, 0), lo, hi, false), 4.0);
    }
}
