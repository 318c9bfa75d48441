//! Raising exactly the kept values a fall in costs makes too low (`replan_propagate_lowered`),
//! the way LPA* and D* Lite treat their over-consistent states, in the Q-table's value form.
//!
//! The scaled learner's state values are optimistic and consistent: with `V` a cell's value (a
//! return, so higher is cheaper), every legal move satisfies `V(n) >= r(n, m) + V(m)`, and a
//! consistent table whose goal is worth 0 never undervalues a cell (sum the inequalities along
//! the cheapest path). A map change breaks this only where a move got cheaper or new: moves into
//! a lowered cell (its cost fell, or it was an obstacle), and the diagonals past one that it no
//! longer blocks. Every such move starts at the lowered cell or one of its neighbours, so those
//! cells are backed up (`V(n) = max over moves of r + V(m)`) where that raises them, and each
//! raise is carried to the raised cell's predecessors in order of value, highest first, as
//! Dijkstra's algorithm does from the goal: a cell is final when it is taken off the queue.
//! Where the raise stops, the old values already were consistent with it, so the work is the
//! set of cells whose value the change actually raised, not the map and not a box around the
//! change. Rises in cost need nothing: a dearer move only loosens its inequality.
//!
//! The raises are taken in D* Lite's order, focused on the robot: a raised cell's key is its
//! value plus the return of the cheapest conceivable way to it from the robot's cell, which
//! bounds what any path using the raise can earn. Once the best key is below what a path the
//! robot already knows earns (the kept path, when still open), no raise left can change the
//! plan, and the rest wait in the table for the next replan, whose start differs; values
//! those raises would lift are then too low, but only on paths worse than the known one, so
//! a search still finds the optimum (and the tail cells it may stop on still bound it).
//!
//! Rows written from old values (by TQL's steps or formula 5) would cap a raised cell through
//! [`QTable::state_value`]; a predecessor's row is let go once its value is kept as a state value,
//! so it reads through the new values and stays consistent with them.
//!
//! # Interpretations
//!
//! - **What a value is.** [`QTable::state_value`]: a written row's best (capped by a kept value),
//!   a kept state value, or the prior. The prior is the obstacle-free value, an upper bound of
//!   any backup, so the raise never runs into cells the table holds nothing for.
//! - **Work.** One unit per cell backed up and per value raised, as a search counts a cell
//!   tested once for all its moves; past `budget` units the repair gives up
//!   ([`Relaxed::exhausted`]) and the replan plans afresh.

use crate::core::actions::OPPOSITE;
use crate::core::cell::{CellId, Coord};
use crate::core::deferred::{Deferred, Task};
use crate::core::env::Env;
use crate::core::grid::change::MapChange;
use crate::core::qtable::QTable;

/// Values within this relative margin count as equal: backups add costs in another order than
/// the search that set the values did, which differ in the last bits.
const SAME: f64 = 1e-12;

/// What the propagation did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Relaxed {
    /// Cells whose value rose, sorted.
    pub raised: Vec<CellId>,
    /// Units of work done (cells backed up and values raised).
    pub work: u64,
    /// The budget ran out before the values were consistent again: the table is unusable.
    pub exhausted: bool,
    /// Repairs left for a later replan (they cannot matter to this query).
    pub deferred: usize,
}

/// The value a move into `c` bootstraps from: 0 at the goal, else its state value.
#[inline]
fn value(env: &Env<'_>, q: &QTable, c: CellId) -> f64 {
    if c == env.goal {
        0.0
    } else {
        q.state_value(c)
    }
}

/// The best of `cell`'s legal moves under the current values (`NEG_INFINITY` without any).
pub fn backup(env: &Env<'_>, q: &QTable, cell: CellId) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for a in 0..env.actions() {
        let t = env.step(cell, a);
        if t.bumped {
            continue;
        }
        let v = if t.terminal {
            t.reward
        } else {
            t.reward + value(env, q, t.next)
        };
        best = best.max(v);
    }
    best
}

/// Whether `new` is above `old` by more than rounding.
#[inline]
fn above(new: f64, old: f64) -> bool {
    new > old + SAME * old.abs().max(1.0)
}

/// Keeps `cell`'s current value as a state value and lets its row go, so the row reads through
/// its successors' values from now on without the cell's own value moving.
fn release_row(q: &mut QTable, cell: CellId) {
    if q.is_written(cell) {
        let v = q.state_value(cell);
        q.set_state_value(cell, v);
        q.forget_row(cell);
    }
}

/// Keys entries for a robot at `start`: a cell's value plus the return of the cheapest
/// conceivable way from the robot to it (the free distance at the step reward), which bounds
/// what any path using the cell's repair can earn.
struct Keys<'e> {
    env: &'e Env<'e>,
    start: Coord,
    eight: bool,
}

impl Keys<'_> {
    /// The free (octile or Manhattan) distance between two cells' coordinates, in moves.
    fn free(&self, a: Coord, b: Coord) -> f64 {
        let (dx, dy) = ((a.x - b.x).abs() as f64, (a.y - b.y).abs() as f64);
        if self.eight {
            dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
        } else {
            dx + dy
        }
    }

    /// The key of a raise of `cell` to `v`.
    fn raised(&self, cell: CellId, v: f64) -> f64 {
        v + self.env.reward_step * self.free(self.start, self.env.grid.coord(cell))
    }

    /// The key of a lowered cell: its value (the prior's for a freed cell, with a move's slack
    /// either side for the diagonals past it that it opens) plus the way to it.
    fn lowered(&self, q: &QTable, cell: CellId, freed: bool) -> f64 {
        let d = self.free(self.start, self.env.grid.coord(cell));
        if freed {
            let v0 = q.prior_value(cell).unwrap_or(f64::INFINITY);
            v0 + self.env.reward_step * (d - 2.0 * std::f64::consts::SQRT_2)
        } else {
            value(self.env, q, cell) + self.env.reward_step * d
        }
    }
}

/// Sets `cell`'s value to `v` and queues its raise.
fn raise(
    q: &mut QTable,
    queue: &mut Deferred,
    keys: &Keys<'_>,
    out: &mut Relaxed,
    cell: CellId,
    v: f64,
) {
    q.set_state_value(cell, v);
    q.forget_row(cell);
    queue.push(keys.raised(cell, v), cell, Task::Raised);
    out.raised.push(cell);
    out.work += 1;
}

/// Backs `cell` up, raising it (and queueing the raise) where its moves promise more; for a
/// lowered cell also lowers a value its moves no longer support (an obstacle's stale or prior
/// value: lowering never breaks consistency, as it only loosens the moves into the cell).
fn back_up(
    q: &mut QTable,
    queue: &mut Deferred,
    keys: &Keys<'_>,
    out: &mut Relaxed,
    cell: CellId,
    tighten: bool,
) {
    let env = keys.env;
    if cell == env.goal || env.grid.is_blocked(cell) {
        return;
    }
    release_row(q, cell);
    let b = backup(env, q, cell);
    out.work += 1;
    let v = q.state_value(cell);
    if above(b, v) {
        raise(q, queue, keys, out, cell, b);
    } else if tighten && b > f64::NEG_INFINITY && above(v, b) {
        q.set_state_value(cell, b);
    }
}

/// Restores consistency of `q` (bound to `env`'s grid, the changed map) after `change`, within
/// `budget` units of work, as far as it matters to a robot at `start` that knows a path
/// earning `floor` (`NEG_INFINITY` when it knows none). Every lowered cell and raise is queued
/// with its key; they are taken best first until the best key is at most `floor`, when none
/// left can lift a path from `start` above the one known; those wait in the table
/// ([`QTable::put_deferred`]) with what earlier replans left.
pub fn propagate_lowered(
    env: &Env<'_>,
    q: &mut QTable,
    change: &MapChange,
    start: CellId,
    floor: f64,
    budget: u64,
) -> Relaxed {
    let grid = env.grid;
    let mut out = Relaxed::default();
    let keys = Keys {
        env,
        start: grid.coord(start),
        eight: env.actions() == 8,
    };
    let mut queue = q.take_deferred();
    let scale = -env.reward_step;
    queue.move_start(start, |last| {
        scale * keys.free(grid.coord(last), keys.start)
    });
    let freed = change.freed();
    for &l in change.lowered() {
        let was_freed = freed.binary_search(&l).is_ok();
        queue.push(keys.lowered(q, l, was_freed), l, Task::Lowered(was_freed));
    }
    let waits = |key: f64| key <= floor + SAME * floor.abs().max(1.0);
    while let Some(bound) = queue.top_bound() {
        if waits(bound) {
            break; // nothing queued can lift a path from `start` above the known one
        }
        if out.work > budget {
            out.exhausted = true;
            break;
        }
        let Some(e) = queue.pop() else {
            break;
        };
        let m = e.cell;
        if m == env.goal || grid.is_blocked(m) {
            continue;
        }
        // A raise is carried with the cell's value now: a later raise only adds to it, and a
        // search may have lowered it since, while the predecessors may still lag behind.
        let vm = q.state_value(m);
        let key = match e.task {
            Task::Raised => keys.raised(m, vm),
            Task::Lowered(was_freed) => keys.lowered(q, m, was_freed),
        };
        if waits(key) {
            // The bound was loose (the robot moved since): queue it with its true key.
            queue.push(key, m, e.task);
            continue;
        }
        match e.task {
            Task::Lowered(_) => {
                back_up(q, &mut queue, &keys, &mut out, m, true);
                for a in 0..env.actions() {
                    if let Some(n) = grid.target(m, a) {
                        back_up(q, &mut queue, &keys, &mut out, n, false);
                    }
                }
            }
            Task::Raised => {
                for (a, &back) in OPPOSITE.iter().enumerate().take(env.actions()) {
                    // Moves are symmetric on these grids: `n` reaches `m` by the opposite move.
                    let Some(n) = grid.can_move(m, a) else {
                        continue;
                    };
                    if n == env.goal {
                        continue;
                    }
                    let t = env.step(n, back);
                    if t.bumped || t.next != m {
                        continue;
                    }
                    release_row(q, n);
                    let cand = t.reward + vm;
                    if above(cand, q.state_value(n)) {
                        raise(q, &mut queue, &keys, &mut out, n, cand);
                    }
                }
            }
        }
    }
    out.deferred = queue.len();
    q.put_deferred(queue);
    out.raised.sort_unstable();
    out.raised.dedup();
    out
}
