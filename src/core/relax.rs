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
use crate::core::change::MapChange;
use crate::core::env::Env;
use crate::core::qtable::QTable;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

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
    /// Raised cells left for a later replan (their raise cannot matter to this query).
    pub deferred: usize,
}

/// A queued cell, highest key first: its value plus the best the robot could earn reaching
/// it (D* Lite's key, focused on the robot's cell).
#[derive(Clone, Copy, Debug)]
struct Queued {
    key: f64,
    value: f64,
    cell: CellId,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key
            .total_cmp(&other.key)
            .then(other.cell.0.cmp(&self.cell.0))
    }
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

/// The queue of raised cells, keyed for a robot at `start`.
struct Queue<'e> {
    heap: BinaryHeap<Queued>,
    env: &'e Env<'e>,
    start: Coord,
    eight: bool,
}

impl Queue<'_> {
    /// Queues `cell` with value `v`: its key is `v` plus the return of the cheapest conceivable
    /// way from the robot to it (the free distance at the step reward), which bounds what any
    /// path carrying `cell`'s raise can earn.
    fn push(&mut self, cell: CellId, v: f64) {
        let at = self.env.grid.coord(cell);
        let (dx, dy) = (
            (at.x - self.start.x).abs() as f64,
            (at.y - self.start.y).abs() as f64,
        );
        let d = if self.eight {
            dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
        } else {
            dx + dy
        };
        self.heap.push(Queued {
            key: v + self.env.reward_step * d,
            value: v,
            cell,
        });
    }
}

/// Sets `cell`'s value to `v` and queues it.
fn raise(q: &mut QTable, queue: &mut Queue<'_>, out: &mut Relaxed, cell: CellId, v: f64) {
    q.set_state_value(cell, v);
    q.forget_row(cell);
    queue.push(cell, v);
    out.raised.push(cell);
    out.work += 1;
}

/// Restores consistency of `q` (bound to `env`'s grid, the changed map) after `change`, within
/// `budget` units of work, as far as it matters to a robot at `start` that knows a path
/// earning `floor` (`NEG_INFINITY` when it knows none): a raise whose key is below `floor`
/// cannot lift any path from `start` above the one known, so it waits in the table
/// ([`QTable::put_unrelaxed`]) for a later replan, with the raises earlier ones left.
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
    let mut queue = Queue {
        heap: BinaryHeap::new(),
        env,
        start: grid.coord(start),
        eight: env.actions() == 8,
    };
    for c in q.take_unrelaxed() {
        if c != env.goal && !grid.is_blocked(c) {
            queue.push(c, q.state_value(c));
        }
    }
    // A lowered cell first takes the backup of its own moves: that may raise it (its moves
    // got cheaper or new) or lower it (an obstacle's stale or prior value; lowering a value
    // never breaks consistency, as it only loosens the moves into the cell).
    for &l in change.lowered() {
        if l == env.goal || grid.is_blocked(l) {
            continue;
        }
        if out.work > budget {
            out.exhausted = true;
            return out;
        }
        release_row(q, l);
        let b = backup(env, q, l);
        out.work += 1;
        let v = q.state_value(l);
        if above(b, v) {
            raise(q, &mut queue, &mut out, l, b);
        } else if b > f64::NEG_INFINITY && above(v, b) {
            q.set_state_value(l, b);
        }
    }
    // Then the cells whose moves into a lowered cell (or past one) became cheaper or new.
    let mut seeds: Vec<CellId> = Vec::with_capacity(change.lowered().len() * 8);
    for &l in change.lowered() {
        for a in 0..env.actions() {
            if let Some(n) = grid.target(l, a) {
                seeds.push(n);
            }
        }
    }
    seeds.sort_unstable();
    seeds.dedup();
    for &s in &seeds {
        if s == env.goal || grid.is_blocked(s) || change.lowered().binary_search(&s).is_ok() {
            continue;
        }
        if out.work > budget {
            out.exhausted = true;
            return out;
        }
        release_row(q, s);
        let b = backup(env, q, s);
        out.work += 1;
        if above(b, q.state_value(s)) {
            raise(q, &mut queue, &mut out, s, b);
        }
    }
    while let Some(Queued {
        key,
        value: vm,
        cell: m,
    }) = queue.heap.pop()
    {
        if vm != q.state_value(m) {
            continue; // raised again since it was queued
        }
        if key < floor - SAME * floor.abs().max(1.0) {
            // Neither this raise nor any queued after it can matter to this query.
            let mut rest: Vec<CellId> = std::iter::once(m)
                .chain(queue.heap.drain().map(|e| e.cell))
                .collect();
            rest.sort_unstable();
            rest.dedup();
            out.deferred = rest.len();
            q.put_unrelaxed(rest);
            break;
        }
        if out.work > budget {
            out.exhausted = true;
            break;
        }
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
                raise(q, &mut queue, &mut out, n, cand);
            }
        }
    }
    out.raised.sort_unstable();
    out.raised.dedup();
    out
}
