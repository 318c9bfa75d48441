//! A goal-rooted value layer kept beside the Q-table for replans on a live costmap
//! (`replan_goal_values`, on in the scaled profile): D* Lite (Koenig and Likhachev, 2002).
//!
//! The layer holds, per cell, `g` (its cost to the goal as last computed) and `rhs` (the
//! one-move lookahead `min over moves of c(s, s') + g(s')`). A cell is consistent when the two
//! agree. A map change touches only the moves into, out of and past the changed cells, so
//! only those cells' `rhs` are recomputed; the inconsistent ones wait in a priority queue keyed
//! by `min(g, rhs) + h(robot, s) + k_m`, and a replan processes them only while their key is
//! below the robot's cell's: costs that rose (a person stepping in) raise the values that
//! depended on them, costs that fell (a person leaving) lower the values the change can reach,
//! both in one pass, and a change far from the robot's way is left queued. The robot moving
//! along adds the distance it moved to `k_m`, so the queued keys stay lower bounds and need no
//! reordering. The path is read from the values by the cheapest move (`c + g`) from the robot.
//!
//! # Interpretations
//!
//! - **Beside the Q-table, not in it.** The paper's transfer (formula 5 on moves into new
//!   obstacles) is still applied to the kept Q-table, which the node publishes as markers; the
//!   layer is what answers the replan. Writing its exact values into the table would break the
//!   table's consistency where the table still holds bounds.
//! - **Built once per goal.** [`GoalValues::build`] searches backward from the goal to the
//!   robot (a backward A*): about what a fresh plan costs, paid once, when the first replan to a
//!   goal is asked (or after the fresh plan, [`crate::core::planner::prepare_replans`]).
//! - **Bounded.** A replan's processing stops past a work bound (cells processed); the state
//!   stays valid (the queue still holds every inconsistent cell), so the next replan carries on
//!   where this one stopped, and this one plans afresh.
//! - **Moves and costs** are the grid's: octile lengths without corner cutting, times the
//!   entered cell's factor ([`crate::core::grid`]), as the learners and the reference A*.
//! - **Memory.** Two `u64` per cell (16 bytes), a byte for the state the values assume, and
//!   the queue's entries (24 bytes each).
//! - **Floor values** (`replan_floor_values`): once completed, a layer may instead keep a lower
//!   bound that rising costs leave as it is, and answer by a forward search it guides (the
//!   `floor` module); `rhs` and the queue are then dropped.

use crate::core::actions::OPPOSITE;
use crate::core::cell::CellId;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use crate::core::path::Path;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use costs::FixedCosts;

mod completion;
mod costs;
mod floor;
mod intake;
mod known;
mod read;
mod verified;

/// A queue entry: the smallest key first (the heap pops the largest).
#[derive(Clone, Copy, Debug)]
struct Entry {
    k1: u64,
    k2: u64,
    cell: u32,
}

impl Entry {
    fn key(&self) -> (u64, u64) {
        (self.k1, self.k2)
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .k1
            .cmp(&self.k1)
            .then(other.k2.cmp(&self.k2))
            .then(other.cell.cmp(&self.cell))
    }
}

/// Costs are kept in fixed point, this many units a cell: sums of integers are exact, so a
/// cell on a cheapest path, whose `g + h` equals the robot's key in exact arithmetic (the octile
/// heuristic is exact on open ground), never rounds above it and is left unprocessed (with
/// `f64` sums it did, and whole regions kept values below the truth). A move's cost is rounded
/// to 2^-24 of a cell; a path's cost to within a path length of that.
const UNIT: f64 = (1u64 << 24) as f64;

/// No known way to the goal.
const NONE: u64 = u64::MAX;

/// A blocked cell's state in [`GoalValues`]'s `assumed` (cost values are 0..=100).
const BLOCKED: u8 = crate::core::grid::BLOCKED_STATE;

/// `a + b`, [`NONE`] when either is.
#[inline]
fn add(a: u64, b: u64) -> u64 {
    if a == NONE || b == NONE {
        NONE
    } else {
        a + b
    }
}

/// A move's cost in fixed point.
#[inline]
fn fixed(cost: f64) -> u64 {
    (cost * UNIT).round() as u64
}

/// What one call to [`GoalValues::replan`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Work {
    /// Cells taken off the queue and processed.
    pub processed: u64,
    /// Cells whose lookahead value was recomputed for the change.
    pub touched: u64,
}

/// The layer of one goal on grids of one shape.
#[derive(Clone)]
pub struct GoalValues {
    goal: CellId,
    width: i64,
    actions: usize,
    g: Vec<u64>,
    rhs: Vec<u64>,
    queue: BinaryHeap<Entry>,
    k_m: u64,
    /// The octile heuristic's diagonal step in fixed point (rounded down: admissible).
    diagonal: u64,
    /// The robot's cell the keys were last computed from.
    last: CellId,
    /// Every cell's value was computed once ([`GoalValues::complete`]); changes since wait in
    /// the queue.
    complete: bool,
    /// How the queue breaks ties of its first key.
    ties: ValueTies,
    /// Move costs in fixed point by move length (straight, diagonal) and cost value, for the
    /// grid's factors: reading a cost is a lookup, not a multiply and a rounding.
    costs: std::sync::Arc<FixedCosts>,
    /// After a completion, each cell's cheapest move (the one [`GoalValues::path`] would read
    /// from the values, [`NO_MOVE`] for none), so that a path is read a byte a cell instead
    /// of from eight neighbours' values; empty once anything changed since.
    next: Vec<u8>,
    /// Each cell's state (cost value or [`BLOCKED`]) as the values were computed for: a rise
    /// then recomputes only the lookaheads that went through the cell at its old cost. Kept
    /// for the cells with a value (`g` finite), set when the value is.
    assumed: Vec<u8>,
    /// The blocks that may hold values: changes elsewhere are not looked at.
    known: known::KnownRuns,
    /// The cells a change's intake recomputes anyway (set and cleared within it).
    marks: known::CellMarks,
    /// Become a floor layer when completed (`replan_floor_values`, the `floor` module).
    floor_requested: bool,
    /// The values are floor values: `assumed` is each cell's floor, `g` the exact cost to the
    /// goal on the floor map, `next` its cheapest moves; `rhs` and the queue are unused.
    floor: bool,
    /// A floor layer's cells whose state is above their floor now (`assumed`), a bit a cell,
    /// set and cleared as changes are taken in: a floor chain is the truth where none of its
    /// cells is marked, one bit read a cell instead of the cell's state and floor.
    above: known::CellMarks,
    /// How many cells `above` marks: none, and a floor layer's floor is the map
    /// ([`GoalValues::floor_exact`]).
    above_count: usize,
    /// The last floor answer that cost the robot's value, while nothing near it changed
    /// (the `verified` module): the next replan along it answers without reading it.
    verified: Option<verified::Verified>,
}

/// How the queue orders cells whose first key ties.
///
/// D* Lite takes the smallest value first. On open ground every cell between the robot and the
/// goal ties on the first key (the octile heuristic is exact there), and that order processed the
/// whole plateau before the robot's cell could end the search; a build on the Nav2 depot
/// expanded 11x what the tuned A* did (405,118 cells over 40 queries against 36,535).
/// [`ValueTies::Deepest`] takes the cells whose value must rise (`g < rhs`) first, then the
/// largest value (nearest the robot), as the tuned A* breaks its ties toward the larger `g`:
/// the same build 171,984 cells. Why the result is still exact: a cell that is not rising and
/// ties with the robot's key cannot lower the robot's value (any way through it costs at least
/// its key), nor can one lower another it ties with (it would have to key strictly below it);
/// only a rising cell can leave a tied neighbour's lookahead too low, and those still go first,
/// as D* Lite's smaller value puts them (`tests/goal_values.rs` checks every replan against
/// A* over mixed updates, maps without costs among them, where ties abound).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ValueTies {
    /// Rising cells first, then the largest value (the default).
    #[default]
    Deepest,
    /// D* Lite's order: the smallest value first.
    Smallest,
}

/// No cheapest move recorded for the cell.
const NO_MOVE: u8 = u8::MAX;

impl std::fmt::Debug for GoalValues {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GoalValues")
            .field("goal", &self.goal)
            .field("cells", &self.g.len())
            .field("queued", &self.queue.len())
            .field("k_m", &self.k_m)
            .finish()
    }
}

impl GoalValues {
    /// Bytes per cell of the dense arrays (the queue comes on top, 24 bytes an entry).
    pub const BYTES_PER_CELL: usize = 17;

    /// A fresh layer for `goal` on `grid`, nothing computed yet (the robot at `start`), its
    /// ties broken toward the deepest cell ([`ValueTies::Deepest`]).
    pub fn new(grid: &Grid, goal: CellId, start: CellId) -> Self {
        Self::with_ties(grid, goal, start, ValueTies::Deepest)
    }

    /// [`GoalValues::new`] with the queue's ties broken by `ties`.
    pub fn with_ties(grid: &Grid, goal: CellId, start: CellId, ties: ValueTies) -> Self {
        let n = grid.len();
        let mut layer = GoalValues {
            goal,
            width: grid.width() as i64,
            actions: grid.connectivity().action_count(),
            g: vec![NONE; n],
            rhs: vec![NONE; n],
            queue: BinaryHeap::new(),
            k_m: 0,
            diagonal: (std::f64::consts::SQRT_2 * UNIT).floor() as u64,
            last: start,
            complete: false,
            ties,
            costs: std::sync::Arc::new(FixedCosts::of(grid)),
            next: Vec::new(),
            // Each cell's state is taken when it gets a value, as it is then.
            assumed: vec![0; n],
            known: known::KnownRuns::new(grid.width() as usize, n),
            marks: known::CellMarks::new(n),
            floor_requested: false,
            floor: false,
            above: known::CellMarks::new(0),
            above_count: 0,
            verified: None,
        };
        layer.rhs[goal.index()] = 0;
        let (k1, k2) = layer.key(goal, start);
        layer.queue.push(Entry {
            k1,
            k2,
            cell: goal.0,
        });
        layer
    }

    /// The values are for `grid` as it is: every cell's state assumed.
    fn assume(&mut self, grid: &Grid) {
        self.assumed = (0..grid.len() as u32)
            .map(|c| intake::state_of(grid, CellId(c)))
            .collect();
    }

    /// A layer for `goal` on `grid` with the values from `start` computed: a backward search.
    /// `None` when `start` cannot reach the goal.
    pub fn build(grid: &Grid, goal: CellId, start: CellId) -> Option<(Self, Work)> {
        Self::build_with_ties(grid, goal, start, ValueTies::Deepest)
    }

    /// [`GoalValues::build`] with the queue's ties broken by `ties`.
    pub fn build_with_ties(
        grid: &Grid,
        goal: CellId,
        start: CellId,
        ties: ValueTies,
    ) -> Option<(Self, Work)> {
        let mut layer = Self::with_ties(grid, goal, start, ties);
        let mut work = Work::default();
        layer.compute(grid, start, u64::MAX, &mut work).ok()?;
        (layer.g[start.index()] != NONE).then_some((layer, work))
    }

    /// How the layer's queue breaks ties.
    pub fn ties(&self) -> ValueTies {
        self.ties
    }

    /// The goal.
    pub fn goal(&self) -> CellId {
        self.goal
    }

    /// Whether the layer fits `grid` (same shape and moves, costs that a change can carry it
    /// to: [`GoalValues::absorb`] takes the grid's cost table up).
    pub fn fits(&self, grid: &Grid) -> bool {
        self.g.len() == grid.len()
            && self.width == grid.width() as i64
            && self.actions == grid.connectivity().action_count()
            && self.costs.compatible(grid)
    }

    /// Entries waiting in the queue (stale ones included).
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// The robot's cell the keys were last computed from (where the last replan started).
    pub fn robot(&self) -> CellId {
        self.last
    }

    /// Bytes held: the dense arrays and the queue's allocation.
    pub fn bytes(&self) -> usize {
        (self.g.capacity() + self.rhs.capacity()) * std::mem::size_of::<u64>()
            + self.queue.capacity() * std::mem::size_of::<Entry>()
            + self.next.capacity()
            + self.assumed.capacity()
            + self.known.bytes()
            + self.marks.bytes()
            + self.above.bytes()
            + self.verified.as_ref().map_or(0, verified::Verified::bytes)
    }

    /// The cost to the goal from `cell` as last computed (exact for the robot's cell after a
    /// replan).
    pub fn cost_to_goal(&self, cell: CellId) -> f64 {
        match self.g.get(cell.index()) {
            None | Some(&NONE) => f64::INFINITY,
            Some(&g) => g as f64 / UNIT,
        }
    }

    /// Replans from `start` on `grid` after `change` (costs raised, lowered or both, cells
    /// flipped either way): takes the change in ([`GoalValues::absorb`]), then processes the queue until the robot's value is exact. Past `bound` cells
    /// processed it stops, leaving the layer valid for the next call, and returns `Err` with
    /// the work done. `Ok` carries the cheapest path (`None`: no path).
    pub fn replan(
        &mut self,
        grid: &Grid,
        start: CellId,
        change: &MapChange,
        bound: u64,
        prefer: Option<&[CellId]>,
    ) -> Result<(Option<Path>, Work), Work> {
        let mut work = Work {
            touched: self.absorb(grid, start, change),
            ..Work::default()
        };
        if self.floor {
            let (path, expanded, tight) = self.answer_floor(grid, start, prefer);
            // Kept for a robot driving its path, which asks with the path's rest (`prefer`); a
            // request from elsewhere (a day's requests to a cached goal) would only pay the copy.
            if let Some(p) = path.as_ref().filter(|_| tight && prefer.is_some()) {
                self.remember_answer(p.cells());
            }
            work.processed = expanded.div_ceil(4);
            return Ok((path, work));
        }
        self.compute(grid, start, bound, &mut work)?;
        Ok((self.path(grid, start, prefer), work))
    }

    fn xy(&self, c: u32) -> (i64, i64) {
        (c as i64 % self.width, c as i64 / self.width)
    }

    /// Octile (4-connected: Manhattan) distance, admissible since every factor is at least 1.
    fn heuristic(&self, a: CellId, b: CellId) -> u64 {
        let (ax, ay) = self.xy(a.0);
        let (bx, by) = self.xy(b.0);
        let (dx, dy) = ((ax - bx).unsigned_abs(), (ay - by).unsigned_abs());
        let one = UNIT as u64;
        if self.actions == 8 {
            (dx.max(dy) - dx.min(dy)) * one + dx.min(dy) * self.diagonal
        } else {
            (dx + dy) * one
        }
    }

    /// D* Lite's key: `min(g, rhs) + h + k_m`, then the tie-break ([`ValueTies`]).
    fn key(&self, c: CellId, start: CellId) -> (u64, u64) {
        let (g, rhs) = (self.g[c.index()], self.rhs[c.index()]);
        let m = g.min(rhs);
        let k1 = add(add(m, self.heuristic(start, c)), self.k_m);
        // Values stay far below 2^62, so a rising cell's `m` is below every other's `NONE - m`.
        let k2 = match self.ties {
            ValueTies::Deepest if g >= rhs => NONE - m,
            _ => m,
        };
        (k1, k2)
    }

    fn push(&mut self, c: CellId, start: CellId) {
        let (k1, k2) = self.key(c, start);
        self.queue.push(Entry { k1, k2, cell: c.0 });
    }

    /// The lookahead of `c` from its moves on `grid`.
    fn lookahead(&self, grid: &Grid, c: CellId) -> u64 {
        if c == self.goal {
            return 0;
        }
        if grid.is_blocked(c) {
            return NONE;
        }
        let moves = grid.moves();
        let mut best = NONE;
        for a in 0..self.actions {
            let n = moves.get(c, a);
            if n < REFUSED {
                best = best.min(add(self.costs.get(grid, a, CellId(n)), self.g[n as usize]));
            }
        }
        best
    }

    /// Recomputes `c`'s lookahead and queues it when inconsistent.
    fn update(&mut self, grid: &Grid, c: CellId, start: CellId) {
        self.rhs[c.index()] = self.lookahead(grid, c);
        if self.g[c.index()] != self.rhs[c.index()] {
            self.push(c, start);
        }
    }

    /// The cells with a legal move into `c`, and the move's cost.
    fn predecessors<'a>(
        &'a self,
        grid: &'a Grid,
        c: CellId,
    ) -> impl Iterator<Item = (CellId, u64)> + 'a {
        self.predecessor_moves(grid, c)
            .map(move |(p, a)| (p, self.costs.get(grid, a, c)))
    }

    /// The cells with a legal move into `c`, and the move's action.
    fn predecessor_moves<'a>(
        &'a self,
        grid: &'a Grid,
        c: CellId,
    ) -> impl Iterator<Item = (CellId, usize)> + 'a {
        // Between free cells a move is legal both ways (a diagonal has the same two cells
        // beside it either way), so a free cell's predecessors are where its legal moves lead,
        // each moving back by the opposite action; nothing moves into a blocked cell. One byte
        // read, not eight neighbours' table entries.
        let free = !grid.is_blocked(c);
        grid.moves()
            .legal_targets(c.index())
            .filter(move |_| free)
            .map(|(b, p)| (CellId(p as u32), OPPOSITE[b]))
    }

    /// D* Lite's ComputeShortestPath (the optimised form: a lowered value lowers its
    /// predecessors' lookahead in one comparison; a raised one recomputes only those that
    /// read it).
    fn compute(
        &mut self,
        grid: &Grid,
        start: CellId,
        bound: u64,
        work: &mut Work,
    ) -> Result<(), Work> {
        self.compute_until(grid, start, Some(start), bound, work)
    }

    /// [`GoalValues::compute`] with keys from `start`, stopping once `until`'s value is exact
    /// (`None`: once the queue is empty, every cell consistent).
    fn compute_until(
        &mut self,
        grid: &Grid,
        start: CellId,
        until: Option<CellId>,
        bound: u64,
        work: &mut Work,
    ) -> Result<(), Work> {
        let mut preds: Vec<(CellId, u64)> = Vec::with_capacity(8);
        loop {
            let top = loop {
                match self.queue.peek() {
                    Some(e) if self.g[e.cell as usize] == self.rhs[e.cell as usize] => {
                        self.queue.pop();
                    }
                    other => break other.copied(),
                }
            };
            let Some(top) = top else {
                return Ok(());
            };
            if let Some(s) = until {
                let start_settled = self.g[s.index()] == self.rhs[s.index()];
                if start_settled && top.key() >= self.key(s, start) {
                    return Ok(());
                }
            }
            // Checked before the pop: the cell stays queued for the next call.
            if work.processed >= bound {
                return Err(*work);
            }
            self.queue.pop();
            let u = CellId(top.cell);
            let fresh = self.key(u, start);
            if top.key() < fresh {
                self.queue.push(Entry {
                    k1: fresh.0,
                    k2: fresh.1,
                    cell: u.0,
                });
                continue;
            }
            work.processed += 1;
            if !self.next.is_empty() {
                self.next = Vec::new();
            }
            preds.clear();
            preds.extend(self.predecessors(grid, u));
            let ui = u.index();
            if self.g[ui] > self.rhs[ui] {
                self.g[ui] = self.rhs[ui];
                // The lookaheads below read its cost as it is now.
                self.assumed[ui] = intake::state_of(grid, u);
                self.known.mark(ui);
                let gu = self.g[ui];
                for &(p, c) in &preds {
                    if p != self.goal && add(c, gu) < self.rhs[p.index()] {
                        self.rhs[p.index()] = add(c, gu);
                        self.push(p, start);
                    }
                }
            } else {
                let old = self.g[ui];
                self.g[ui] = NONE;
                for &(p, c) in preds.iter().chain(std::iter::once(&(u, NONE))) {
                    let pi = p.index();
                    // `c` is NONE for `u` itself: always recomputed.
                    if p != self.goal && self.rhs[pi] >= add(c, old) || p == u {
                        self.rhs[pi] = self.lookahead(grid, p);
                    }
                    if self.g[pi] != self.rhs[pi] {
                        self.push(p, start);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
