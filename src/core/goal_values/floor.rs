//! Floor values: the layer as a lower bound that people walking past cost nothing to keep
//! (`replan_floor_values`), and the replan as a forward search it guides.
//!
//! D* Lite keeps every value exact. On a live costmap that is the expensive part: a person
//! stepping onto the way raises every value behind them (each raised cell processed twice,
//! with its predecessors), and stepping off lowers them all again, a second pass over the
//! same shadow, while a fresh A* on the short queries of a moving robot expands a few hundred
//! cells. A floor layer keeps instead, per cell, the lowest state (cost value, or blocked)
//! the cell has had since the layer was built, and the exact cost to the goal on that floor
//! map. Why that is enough:
//!
//! - **It stays a consistent heuristic for free.** A current move costs at least its floor
//!   cost and every move legal now is legal on the floor map (a cell blocked on the floor has
//!   been blocked all along), so `g(p) <= c_now(p, s) + g(s)` holds for every move the robot
//!   can take, and `g(goal) = 0`. A cost that rises (a person stepping in, a wall appearing)
//!   changes nothing: one comparison a changed cell. Only a state below the floor (a person
//!   leaving a cell they stood on when the layer was built, an obstacle removed) lowers the
//!   floor, and then the values it reaches are lowered, a decrease-only Dijkstra pass.
//! - **The replan is an A\* that the values guide** from the robot's cell, on the map as it is
//!   now. With a consistent heuristic at least the octile distance (the floor's costs are
//!   costs of real moves), it expands no cell a fresh A* with the octile heuristic would not
//!   (ties aside): never worse than fresh, by construction.
//! - **It stops where the floor is the truth.** Each cell's floor-cheapest move is kept
//!   (`next`). When the search takes a cell whose floor-cheapest way on to the goal has every
//!   cell at its floor state and every move still legal, that way costs exactly the cell's value
//!   now; the cell being the open list's cheapest `G + g`, no path can beat `G + g`, so the
//!   plan is the search's way to the cell and that chain (path reuse, as in Multipath Adaptive
//!   A*). With no one on the way, the search takes the robot's cell and stops.
//!
//! # Interpretations
//!
//! - The floor is per cell and never rises while the layer lives: a wall that stays is
//!   searched around by every replan (within the A* bound above), not learned. Building the
//!   layer again (a new goal, a change of cost factors) takes the map it is given: in the
//!   goal-value cache, the lowest state each cell has had since the map came
//!   (`value_cache_floor_map`, [`crate::core::value_cache::FloorMap`]), so that people standing
//!   where the layer is built leave no floor to lower when they walk on.
//! - The layer is built whole (a Dijkstra search from the goal over every cell that reaches
//!   it) when it is first completed; until then the layer's replans are D* Lite's.

use super::intake::state_of;
use super::{add, GoalValues, BLOCKED, NONE, NO_MOVE, UNIT};
use crate::core::actions::{Connectivity, OPPOSITE};
use crate::core::cell::CellId;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::moves::REFUSED;
use crate::core::path::{Path, KEEP_TOLERANCE};
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// No cell: a move [`GoalValues::floor_targets`] does not have.
const NO_CELL: usize = usize::MAX;

/// The forward search's per-cell memory, one per thread (a layer is held per goal; its search
/// memory need not be). The replan runs a second after the last, its memory cold, so what a
/// cell costs is cache lines: the search's entries of a cell side by side (one line, not one
/// an array), and the marks of the chain walks, which touch a path's length of cells the
/// search never reaches, a bit a cell.
#[derive(Default)]
struct Forward {
    cells: Vec<Seen>,
    generation: u32,
    open: BinaryHeap<(Reverse<u64>, u64, u32)>,
    /// The cells of the last floor chain walked, from the cell asked about on.
    walked: Vec<u32>,
    /// A bit a cell: its floor chain was found not to be the truth in this search.
    dirty: super::known::CellMarks,
    /// The cells `dirty` marks, to clear them for the next search.
    dirtied: Vec<u32>,
}

/// One cell of [`Forward`].
#[derive(Clone, Copy, Default)]
struct Seen {
    /// The cost from the robot, when `stamp` is the search's generation.
    cost: u64,
    stamp: u32,
    /// The move that reached the cell, [`CLOSED`] once expanded.
    reached: u8,
}

const CLOSED: u8 = 0x80;
const MOVE: u8 = 0x0f;

impl Forward {
    fn begin(&mut self, cells: usize) {
        if self.cells.len() != cells {
            self.cells = touched(cells);
            self.dirty = super::known::CellMarks::new(cells);
            self.dirtied.clear();
            self.generation = 0;
        }
        for &c in &self.dirtied {
            self.dirty.set(c as usize, false);
        }
        self.dirtied.clear();
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.cells.fill(Seen::default());
            self.generation = 1;
        }
        self.open.clear();
    }

    /// `cell`, marked seen by this search (unreached: no cost yet) if it was not.
    #[inline]
    fn see(&mut self, cell: usize) -> &mut Seen {
        let generation = self.generation;
        let seen = &mut self.cells[cell];
        if seen.stamp != generation {
            *seen = Seen {
                cost: u64::MAX,
                stamp: generation,
                reached: 0,
            };
        }
        seen
    }
}

/// `cells` zeros with every page written once: a zeroed allocation is mapped page by page on
/// first touch, and a replan's search would pay those faults in whatever part of the map it
/// reaches first (tens of microseconds on a short replan), not the allocation.
fn touched<T: Copy + Default>(cells: usize) -> Vec<T> {
    let mut v = vec![T::default(); cells];
    let per_page = (4096 / std::mem::size_of::<T>().max(1)).max(1);
    for i in (0..cells).step_by(per_page) {
        // An opaque value, so that the store is not elided as one of a zero already there.
        v[i] = std::hint::black_box(T::default());
    }
    v
}

thread_local! {
    static FORWARD: RefCell<Forward> = RefCell::new(Forward::default());
}

impl GoalValues {
    /// Whether the layer holds floor values ([`crate::core::goal_values`]'s `floor` module):
    /// a lower bound kept for free under rises, answering by a guided forward search.
    pub fn is_floor(&self) -> bool {
        self.floor
    }

    /// Whether the layer becomes a floor layer when it is completed.
    pub fn floor_requested(&self) -> bool {
        self.floor_requested
    }

    /// The layer, made a floor layer when it is completed (`on`), or kept D* Lite's.
    pub fn with_floor(mut self, on: bool) -> Self {
        self.floor_requested = on;
        self
    }

    /// The cells the moves from `p` lead to on the floor map, by action ([`NO_CELL`] for none):
    /// in the map, floor-free, and for a diagonal with both cells beside it floor-free (moves
    /// never cut a corner). The cell's column and row are taken once for all eight.
    #[inline]
    fn floor_targets(&self, p: usize) -> [usize; 8] {
        let mut out = [NO_CELL; 8];
        let w = self.width;
        let h = self.g.len() as i64 / w;
        let (x, y) = (p as i64 % w, p as i64 / w);
        let free = |i: i64| self.assumed[i as usize] != BLOCKED;
        for (a, &(dx, dy)) in Connectivity::Eight.offsets()[..self.actions]
            .iter()
            .enumerate()
        {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= h {
                continue;
            }
            let n = ny * w + nx;
            if free(n) && (dx == 0 || dy == 0 || (free(y * w + nx) && free(ny * w + x))) {
                out[a] = n as usize;
            }
        }
        out
    }

    /// Makes a layer just built whole a floor layer: the states it was built on (every cell's,
    /// taken then) are the floor, its values exact on them.
    pub(super) fn become_floor(&mut self) {
        self.queue.clear();
        self.rhs = Vec::new();
        self.floor = true;
        self.above = super::known::CellMarks::new(self.g.len());
        self.above_count = 0;
        self.verified = None;
    }

    /// A floor layer whose floor is the map: no cell's state is above its floor.
    pub(super) fn floor_exact(&self) -> bool {
        self.floor && self.above_count == 0
    }

    /// Marks `cell` above its floor or not (`on`), keeping the count.
    #[inline]
    fn mark_above(&mut self, cell: usize, on: bool) {
        if self.above.get(cell) != on {
            self.above.set(cell, on);
            if on {
                self.above_count += 1;
            } else {
                self.above_count -= 1;
            }
        }
    }

    /// Takes `change` (now `grid`) into a floor layer: a state below a cell's floor lowers it
    /// and the values it reaches; anything else only says the floor is no longer the map.
    /// Returns the cells whose value was lowered.
    pub(super) fn absorb_floor(&mut self, grid: &Grid, start: CellId, change: &MapChange) -> u64 {
        if !self.costs.fits(grid) {
            // `fits` allowed it: a map gaining its first costs or losing its last, whose cells
            // that changed value are in the change.
            self.costs = std::sync::Arc::new(super::FixedCosts::of(grid));
            if let Some(record) = self.verified.as_mut() {
                record.touch();
            }
        }
        self.last = start;
        if !change.is_empty() {
            self.mark_record();
        }
        let mut lowered: Vec<(u32, u8)> = Vec::new();
        for &c in change
            .raised()
            .iter()
            .chain(change.lowered())
            .chain(change.new_obstacles())
            .chain(change.freed())
        {
            let (now, floor) = (state_of(grid, c), self.assumed[c.index()]);
            if let Some(record) = self.verified.as_mut() {
                record.note_changed(c);
            }
            if now < floor {
                self.assumed[c.index()] = now;
                lowered.push((c.0, floor));
            }
            self.mark_above(c.index(), now > floor);
        }
        if !lowered.is_empty() {
            if let Some(record) = self.verified.as_mut() {
                record.touch();
            }
        }
        self.lower(&lowered)
    }

    /// Lowers the values the lowered floor cells reach (`(cell, floor before)`): a freed cell
    /// computes its own lookahead and its neighbours' (the diagonals past it), a cheaper one
    /// offers itself to its predecessors; then a decrease-only Dijkstra pass. `next` follows.
    fn lower(&mut self, lowered: &[(u32, u8)]) -> u64 {
        let mut open: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        let goal = self.goal.index();
        for &(c, before) in lowered {
            let c = c as usize;
            if before == BLOCKED {
                let targets = self.floor_targets(c);
                for x in std::iter::once(c).chain(targets.into_iter().filter(|&n| n != NO_CELL)) {
                    if x == goal || self.assumed[x] == BLOCKED {
                        continue;
                    }
                    for (a, n) in self.floor_targets(x).into_iter().enumerate() {
                        if n == NO_CELL {
                            continue;
                        }
                        let via = add(self.costs.by_value(a, self.assumed[n]), self.g[n]);
                        if via < self.g[x] {
                            self.g[x] = via;
                            self.next[x] = a as u8;
                            open.push(Reverse((via, x as u32)));
                        }
                    }
                }
            } else if self.g[c] != NONE {
                open.push(Reverse((self.g[c], c as u32)));
            }
        }
        let mut processed = 0;
        while let Some(Reverse((gu, u))) = open.pop() {
            let u = u as usize;
            if gu > self.g[u] {
                continue;
            }
            processed += 1;
            // Every move into `u` enters at `u`'s floor: two costs serve them.
            let value = self.assumed[u];
            let cost = [self.costs.by_value(0, value), self.costs.by_value(4, value)];
            for (a, p) in self.floor_targets(u).into_iter().enumerate() {
                if p == NO_CELL || p == goal {
                    continue;
                }
                // The move from `p` into `u`.
                let b = OPPOSITE[a];
                let via = gu + cost[usize::from(b >= 4)];
                if via < self.g[p] {
                    self.g[p] = via;
                    self.next[p] = b as u8;
                    open.push(Reverse((via, p as u32)));
                }
            }
        }
        processed
    }

    /// The replan of a floor layer from `start` on `grid` (the change taken in): the cheapest
    /// path (`None`: no path), the cells the search expanded, and whether the path costs the
    /// robot's floor value. A floor still the map reads its recorded moves; a kept path
    /// (`prefer`, from `start`) costing the robot's floor value (a suffix of the last such
    /// answer, nothing near it changed since, or read along) costs the least any path can and
    /// comes back as it is; otherwise an A* guided by the values, stopping at the goal or at a
    /// cell whose floor chain is the truth now, and the kept path when it costs as little (to
    /// [`KEEP_TOLERANCE`] relative, as the planner keeps a kept path). Not bounded: it expands
    /// no cell a fresh A* would not, and the fresh plan a bound would fall back to is a search
    /// that knows less.
    pub(super) fn answer_floor(
        &self,
        grid: &Grid,
        start: CellId,
        prefer: Option<&[CellId]>,
    ) -> (Option<Path>, u64, bool) {
        if self.floor_exact() && prefer.is_none() {
            return (self.recorded_path(grid, start), 0, true);
        }
        let prefer = prefer.filter(|k| k.first() == Some(&start));
        // The kept path's cost, read once for both of its uses.
        let mut kept_cost = None;
        if let Some(kept) = prefer {
            if self.verified.as_ref().is_some_and(|r| r.answers(kept)) {
                return (Some(Path::new(kept.to_vec())), 0, true);
            }
            let cost = self.fixed_cost(grid, kept);
            let value = self.g[start.index()];
            if value != NONE && cost == Some(value) {
                return (Some(Path::new(kept.to_vec())), 0, true);
            }
            kept_cost = Some(cost);
        }
        if self.g[start.index()] == NONE || grid.is_blocked(self.goal) {
            // No way on the floor map, whose moves include every move legal now.
            return (None, 0, false);
        }
        let (found, expanded) =
            FORWARD.with(|scratch| self.search(grid, start, &mut scratch.borrow_mut()));
        let tight = found
            .as_ref()
            .is_some_and(|(_, cost)| *cost == self.g[start.index()]);
        let path = found.map(|(found, cost)| match prefer {
            Some(kept) => {
                let kept_cost = kept_cost.unwrap_or_else(|| self.fixed_cost(grid, kept));
                let slack = (KEEP_TOLERANCE * cost.max(UNIT as u64) as f64) as u64;
                match kept_cost {
                    Some(k) if k <= cost.saturating_add(slack) => Path::new(kept.to_vec()),
                    _ => found,
                }
            }
            None => found,
        });
        (path, expanded, tight)
    }

    /// The guided A*: the path found and its fixed-point cost, and the cells expanded.
    fn search(&self, grid: &Grid, start: CellId, s: &mut Forward) -> (Option<(Path, u64)>, u64) {
        s.begin(self.g.len());
        let moves = grid.moves();
        let si = start.index();
        s.see(si).cost = 0;
        s.open.push((Reverse(self.g[si]), 0, start.0));
        let mut expanded = 0u64;
        while let Some((_, cost, u)) = s.open.pop() {
            let ui = u as usize;
            let at = &mut s.cells[ui];
            if at.reached & CLOSED != 0 || cost > at.cost {
                continue;
            }
            at.reached |= CLOSED;
            expanded += 1;
            let done = if ui == self.goal.index() {
                s.walked.clear();
                true
            } else {
                self.chain_clean(grid, ui, s)
            };
            if done {
                let found = self.splice(grid, start, ui, s);
                return (Some((found, cost + self.g[ui])), expanded);
            }
            for a in 0..self.actions {
                let n = moves.get(CellId(u), a);
                if n >= REFUSED {
                    continue;
                }
                let ni = n as usize;
                let h = self.g[ni];
                if h == NONE {
                    continue;
                }
                let via = cost + self.costs.get(grid, a, CellId(n));
                let next = s.see(ni);
                if next.reached & CLOSED != 0 || via >= next.cost {
                    continue;
                }
                next.cost = via;
                next.reached = a as u8;
                s.open.push((Reverse(via + h), via, n));
            }
        }
        (None, expanded)
    }

    /// Whether the floor chain from `cell` (its floor-cheapest moves to the goal) is the
    /// truth now: no cell it enters above its floor, nor a cell a diagonal of it passes
    /// blocked, so that every move on it is legal and costs its floor cost, and the chain
    /// exactly the cell's value. The chain walked is left in the scratch's `walked` (for
    /// [`GoalValues::splice`]); a chain found dirty is marked along its cells for the search.
    ///
    /// A floor chain's moves were legal on the floor map (floors only fall, so they stay so),
    /// and a cell at its floor is as free as it was there: the walk reads a cell's move and
    /// bits of the marks, not the move table and the map (a cell beside a diagonal above its
    /// floor, rare, is asked of the move table).
    fn chain_clean(&self, grid: &Grid, cell: usize, s: &mut Forward) -> bool {
        let goal = self.goal.index();
        let moves = grid.moves();
        let offsets = grid.connectivity().offsets();
        s.walked.clear();
        let mut at = cell;
        let clean = loop {
            if at == goal {
                break true;
            }
            // Nothing is dirty until a walk failed: the first walk (from the robot) reads no mark.
            if !s.dirtied.is_empty() && s.dirty.get(at) {
                break false;
            }
            s.walked.push(at as u32);
            let a = self.next[at];
            if a == NO_MOVE {
                break false;
            }
            let a = usize::from(a);
            let n = (at as i64 + moves.offset(a)) as usize;
            let above = self.above.get(n);
            debug_assert_eq!(
                above,
                state_of(grid, CellId(n as u32)) != self.assumed[n],
                "a floor layer's marks are its cells' states against their floors"
            );
            if above {
                break false;
            }
            let (dx, dy) = offsets[a];
            if dx != 0
                && dy != 0
                && (self.above.get((at as i64 + dx) as usize)
                    || self.above.get((at as i64 + dy * self.width) as usize))
                && moves.get(CellId(at as u32), a) >= REFUSED
            {
                break false;
            }
            at = n;
        };
        // A clean chain ends the search: only a dirty one is asked about again.
        if !clean {
            // The walk stopped at the first dirty cell: none of its cells is marked yet.
            for &w in &s.walked {
                s.dirty.set(w as usize, true);
            }
            s.dirtied.extend_from_slice(&s.walked);
        }
        clean
    }

    /// The search's way from `start` to `cell`, then `cell`'s floor chain to the goal, as the
    /// last [`GoalValues::chain_clean`] walked it (none when `cell` is the goal).
    fn splice(&self, grid: &Grid, start: CellId, cell: usize, s: &Forward) -> Path {
        let moves = grid.moves();
        let mut cells = Vec::with_capacity(s.walked.len() + 64);
        let mut at = CellId(cell as u32);
        while at != start {
            let a = usize::from(s.cells[at.index()].reached & MOVE);
            at = CellId(moves.get(at, OPPOSITE[a]));
            cells.push(at);
        }
        cells.reverse();
        cells.extend(s.walked.iter().map(|&c| CellId(c)));
        cells.push(self.goal);
        Path::new(cells)
    }
}
