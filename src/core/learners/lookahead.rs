//! Deep tentative tests: TQL's "test every move before taking one", carried over a rolling window
//! of up to `lookahead` cells around the robot instead of its four neighbours.
//!
//! TQL tests each move of the robot's cell with formula 2 and then takes the best. Here, whenever
//! the robot stands outside the current window, a new window is rolled out from its cell: cells
//! are tested best-first by `reward so far + discounted value of the cell` (the robot's belief of
//! where the goal is best reached through, so the window grows towards the goal), until `lookahead`
//! cells are tested or the goal is the best candidate. Then formula 2 is applied over the window
//! until nothing changes: with a deterministic model its fixed point does not depend on `alpha`
//! (`Q = (1 - alpha) Q + alpha (r + gamma V')` holds exactly when `Q = r + gamma V'`), and it is
//! reached in one pass by processing cells in Dijkstra order from the window's border. Every move
//! of every window cell is written (`Q(s, a) = r + gamma V(s')`), blocked moves included. The
//! robot then carries on with ordinary TQL steps (formulas 2-4), which inside the window follow the
//! backed-up values to its border, where the next window is rolled out.
//!
//! This is LSS-LRTA* (Koenig and Sun, 2009) in Q-value form: with `gamma` 1, `alpha` 1 and an
//! optimistic table (the `obstacle_free` prior) values only move towards the true ones, and repeated
//! episodes converge to an optimal path.
//!
//! # The adaptive update (`window_update: adaptive`, the default)
//!
//! The Dijkstra backup costs a second search over the window. Real-Time Adaptive A* (Koenig and
//! Likhachev, 2006) learns as much in one pass: when the best-first test stops at cell `t` with
//! key `f(t)`, every tested cell `s` gets the state value `f(t) - g(s)` (`g` the reward gathered
//! from the root, so in cost terms `h(s) = C(t) - g(s)`), which is admissible and consistent and
//! never below what the prior said. The values go into the table's state-value layer
//! ([`QTable::set_state_value`]): rows not written yet read `r(s, a) + V(s')` through them, so the
//! pass writes one number per tested cell instead of a row. When the window reaches the goal
//! (`f(t)` is then the optimal return), the cells on the found path get their exact values and
//! the TQL steps that follow walk it: one episode is an A* search whose closed cells became
//! values, and its path is optimal. Rows written on earlier visits of the tested cells are let
//! go ([`QTable::forget_row`]): they read through the new values, as the Dijkstra backup
//! rewrites the rows of its window. Needs `gamma` 1 and a table with a prior; otherwise the
//! Dijkstra backup runs.
//!
//! # Interpretations
//!
//! - **Discounting.** The best-first order and the backup use discounted returns, so any `gamma`
//!   works; the Dijkstra pass is exact when a backup never raises a value above its source's
//!   (always with `gamma` 1 and negative step rewards, the profile this is measured with).
//! - **Episodes start afresh.** The first step of each episode rolls out a new window.
//! - **Heuristic.** The best-first order reads each cell's value in one lookup
//!   ([`QTable::state_value`]: a written row's best, a kept state value, or the prior's `V0`),
//!   not the best of its row, which costs a row of lookups per cell.
//! - **Precision.** Rewards and values are `f64`: octile costs summed over thousands of moves.
//!   The best-first order compares keys to 2^-24 of a step (`KEY_QUANTUM`), so that cells
//!   of equal value tie and go deepest first; the values written are the `f64` ones.
//! - **Memory.** Two dense per-cell arrays reused by every window (a 16-byte state per cell, read
//!   in one cache line, and the Dijkstra backup's value, 24 bytes a cell): nothing is allocated
//!   per step or per window once the heap has grown.

use super::guide::{Guide, PriorGuide, TableGuide};
use super::keys::{exact_order, quantized, Entry, DEPTH_BITS};
use crate::core::actions::OPPOSITE;
use crate::core::cell::CellId;
use crate::core::env::Env;
use crate::core::params::WindowUpdate;
use crate::core::qtable::QTable;
use std::collections::BinaryHeap;

/// Where a cell stands in the current window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Mark {
    /// Reached by a tested move; on the window's border unless tested itself.
    Seen,
    /// Tested: inside the window.
    Tested,
    /// Inside the window, its backed-up value final.
    Final,
}

/// What a window knows of one cell (valid when `stamp` is the current window's).
#[derive(Clone, Copy, Debug)]
struct CellState {
    stamp: u32,
    mark: Mark,
    /// The action that reached the cell on its best route from the window's root.
    parent: u8,
    /// The reward gathered on that route.
    reward: f64,
}

impl Default for CellState {
    fn default() -> Self {
        CellState {
            stamp: 0,
            mark: Mark::Seen,
            parent: 0,
            reward: 0.0,
        }
    }
}

/// Reusable state of the rolling windows of one learning run.
#[derive(Clone, Debug)]
pub struct Lookahead {
    limit: usize,
    gamma: f64,
    update: WindowUpdate,
    window: u32,
    /// Each cell's window stamp, mark, route move and reward so far, side by side: a search
    /// reads them together, and one cache line per cell is what bounds it on a large map.
    cell: Vec<CellState>,
    value: Vec<f64>,
    heap: BinaryHeap<Entry>,
    /// The key of the cell the last best-first test stopped at (the goal, or the next cell it
    /// would have tested), when there was one.
    stop_key: Option<f64>,
    inside: Vec<CellId>,
    /// The route from the root to the best border cell (or the goal): cells and their moves.
    route: Vec<(CellId, u8)>,
    route_next: usize,
    /// `gamma^d` for the depths seen so far.
    powers: Vec<f64>,
    /// Windows rolled out so far.
    pub windows: u64,
    /// Cells tested in all windows so far.
    pub tested: u64,
    /// Whether the windows' cells are kept per episode (a watched run).
    record: bool,
    /// The cells of the episode's earlier windows, when recording.
    episode_cells: Vec<CellId>,
    /// Cells all windows of the run may test ([`Lookahead::set_budget`]).
    budget: u64,
    /// A window stopped at `budget`: the episode ends ([`END_EPISODE`]).
    exhausted: bool,
}

/// What [`Lookahead::before_step`] names once the work budget is spent: the episode ends there
/// ([`crate::core::learners::tql::run_episode`]).
pub const END_EPISODE: usize = usize::MAX;

impl Lookahead {
    /// Windows of up to `limit` cells (at least 1) on a grid of `cells` cells.
    pub fn new(limit: u32, gamma: f64, update: WindowUpdate, cells: usize) -> Self {
        Lookahead {
            limit: limit.max(1) as usize,
            gamma,
            update,
            window: 0,
            cell: vec![CellState::default(); cells],
            value: vec![0.0; cells],
            heap: BinaryHeap::new(),
            stop_key: None,
            inside: Vec::new(),
            route: Vec::new(),
            route_next: 0,
            powers: vec![1.0],
            windows: 0,
            tested: 0,
            record: false,
            episode_cells: Vec::new(),
            budget: u64::MAX,
            exhausted: false,
        }
    }

    /// Bounds the cells all windows of this run may test together; a window that reaches the
    /// bound stops, and the episode ends ([`END_EPISODE`]).
    pub fn set_budget(&mut self, cells: u64) {
        self.budget = cells;
        self.exhausted = false;
    }

    /// Whether a window stopped at the budget.
    pub fn exhausted(&self) -> bool {
        self.exhausted
    }

    /// Keeps (or stops keeping) the cells each episode's windows test, for
    /// [`Lookahead::episode_tested`].
    pub fn record_tested(&mut self, on: bool) {
        self.record = on;
        self.episode_cells.clear();
    }

    /// The cells this episode's windows tested so far (only while recording).
    pub fn episode_tested(&self) -> impl Iterator<Item = CellId> + '_ {
        let current = if self.record { &self.inside[..] } else { &[] };
        self.episode_cells.iter().chain(current).copied()
    }

    /// Takes up a new learning run with `limit` and `gamma`, keeping the arrays (their stamps stay
    /// valid: windows keep counting) and clearing the counts.
    pub fn restart(&mut self, limit: u32, gamma: f64, update: WindowUpdate) {
        self.limit = limit.max(1) as usize;
        self.gamma = gamma;
        self.update = update;
        self.powers.truncate(1);
        self.windows = 0;
        self.tested = 0;
        self.budget = u64::MAX;
        self.exhausted = false;
        self.next_window();
    }

    /// Cells the arrays are sized for.
    pub fn cells(&self) -> usize {
        self.cell.len()
    }

    /// Bytes held per cell by the dense arrays.
    pub const BYTES_PER_CELL: usize = std::mem::size_of::<CellState>() + 8;

    /// Forgets the current window, so the next [`Lookahead::before_step`] rolls out a new one.
    pub fn new_episode(&mut self) {
        self.inside.clear();
        self.episode_cells.clear();
        self.next_window();
    }

    fn next_window(&mut self) {
        if self.record {
            self.episode_cells.extend_from_slice(&self.inside);
        }
        self.window = self.window.wrapping_add(1);
        if self.window == 0 {
            self.cell.iter_mut().for_each(|c| c.stamp = 0);
            self.window = 1;
        }
        self.heap.clear();
        self.inside.clear();
        self.route.clear();
        self.route_next = 0;
    }

    #[inline]
    fn here(&self, c: CellId) -> Option<Mark> {
        let s = &self.cell[c.index()];
        (s.stamp == self.window).then_some(s.mark)
    }

    /// Whether `cell` lies inside the current window.
    #[inline]
    pub fn contains(&self, cell: CellId) -> bool {
        matches!(self.here(cell), Some(Mark::Tested | Mark::Final))
    }

    /// Rolls out a new window from `cell` unless the robot is still inside the current one, and
    /// names the window route's move from `cell`, if the robot is on it.
    ///
    /// The route is the best-first search's own path to its best border cell (LSS-LRTA* moves
    /// along it). Its moves are among the best after the backup, but so are others wherever
    /// several paths are equally short; preferring the route keeps the robot inside the window
    /// instead of stepping through a tie onto the border and rolling out a window at every step.
    #[inline]
    pub fn before_step(&mut self, env: &Env<'_>, q: &mut QTable, cell: CellId) -> Option<usize> {
        if self.exhausted {
            return Some(END_EPISODE);
        }
        if !self.contains(cell) {
            self.roll_out(env, q, cell);
            if self.exhausted {
                return Some(END_EPISODE);
            }
        }
        let &(at, action) = self.route.get(self.route_next)?;
        (at == cell).then(|| {
            self.route_next += 1;
            action as usize
        })
    }

    /// The value a predecessor bootstraps from: 0 at the terminal goal, else the best action value.
    #[inline]
    fn bootstrap(env: &Env<'_>, q: &QTable, c: CellId) -> f64 {
        if c == env.goal {
            0.0
        } else {
            q.max(c)
        }
    }

    /// Tests cells best-first from `root`, then backs formula 2 up over them to its fixed point.
    pub fn roll_out(&mut self, env: &Env<'_>, q: &mut QTable, root: CellId) {
        self.next_window();
        self.windows += 1;
        self.expand(env, q, root);
        self.trace_route(env, root);
        q.reserve_rows_along(self.route.iter().map(|&(c, _)| c));
        if !(self.update == WindowUpdate::Adaptive && self.gamma == 1.0 && self.adapt(q)) {
            self.back_up(env, q);
        }
    }

    /// The adaptive update (module docs): each tested cell's state value becomes the stopping
    /// key less the reward gathered to it. Returns false when the table keeps no state values.
    fn adapt(&mut self, q: &mut QTable) -> bool {
        if !q.has_prior() {
            return false;
        }
        let Some(f) = self.stop_key else {
            return true;
        };
        let cell = &self.cell;
        q.set_window_values(self.inside.iter().map(|&c| (c, f - cell[c.index()].reward)));
        true
    }

    /// The route from `root` to the cell the search would test next (the goal when it was found).
    fn trace_route(&mut self, env: &Env<'_>, root: CellId) {
        let Some(target) = self.heap.peek().map(|e| CellId(e.cell)) else {
            return;
        };
        let mut c = target;
        while c != root {
            let a = self.cell[c.index()].parent as usize;
            let back = env.step(c, OPPOSITE[a]);
            if back.bumped {
                self.route.clear();
                return;
            }
            self.route.push((back.next, a as u8));
            c = back.next;
        }
        self.route.reverse();
    }

    /// `gamma^depth` and `gamma^(depth + 1)`, from a table grown on demand (no `powi` per move).
    #[inline]
    fn discounts(&mut self, depth: usize) -> (f64, f64) {
        while self.powers.len() <= depth + 1 {
            // `powers` starts as [1.0] and only grows, so it is never empty.
            let last = self.powers[self.powers.len() - 1];
            self.powers.push(last * self.gamma);
        }
        (self.powers[depth], self.powers[depth + 1])
    }

    fn expand(&mut self, env: &Env<'_>, q: &QTable, root: CellId) {
        match q.pristine_prior() {
            Some(prior) => self.expand_guided(
                env,
                &PriorGuide {
                    prior,
                    goal: env.goal,
                },
                root,
            ),
            None => self.expand_guided(env, &TableGuide { q, goal: env.goal }, root),
        }
    }

    fn expand_guided(&mut self, env: &Env<'_>, guide: &impl Guide, root: CellId) {
        let undiscounted = self.gamma == 1.0;
        let w = self.window;
        self.stop_key = None;
        let r = root.index();
        self.cell[r] = CellState {
            stamp: w,
            mark: Mark::Seen,
            parent: 0,
            reward: 0.0,
        };
        self.heap.push(Entry {
            order: quantized(guide.estimate(root)),
            reward: 0.0,
            depth: 0,
            cell: root.0,
        });
        while let Some(&top) = self.heap.peek() {
            let c = CellId(top.cell);
            let i = c.index();
            if self.cell[i].mark != Mark::Seen || top.reward != self.cell[i].reward {
                self.heap.pop();
                continue;
            }
            // A cell marked exact (a kept path's tail after a map change) ends the search as
            // the goal does: its key is the optimal return through it (path reuse).
            let stops = c == env.goal || self.inside.len() >= self.limit || guide.is_exact(c);
            let exhausted = !stops && self.tested + self.inside.len() as u64 >= self.budget;
            if stops || exhausted {
                self.exhausted |= exhausted;
                // The key this entry was pushed with, exactly: `reward + gamma^depth V`.
                let d = (top.depth & ((1 << DEPTH_BITS) - 1)) as usize;
                let ahead = if undiscounted { 1.0 } else { self.powers[d] };
                self.stop_key = Some(top.reward + ahead * guide.estimate(c));
                break;
            }
            self.heap.pop();
            self.cell[i].mark = Mark::Tested;
            self.inside.push(c);
            let depth = (top.depth & ((1 << DEPTH_BITS) - 1)) + 1;
            let (discount, ahead) = if undiscounted {
                (1.0, 1.0)
            } else {
                self.discounts(depth as usize - 1)
            };
            for a in 0..env.actions() {
                let t = env.step(c, a);
                if t.bumped {
                    continue;
                }
                let n = t.next.index();
                let reward = top.reward + discount * t.reward;
                let state = &mut self.cell[n];
                let fresh = state.stamp != w;
                if !fresh && (state.mark != Mark::Seen || reward <= state.reward) {
                    continue;
                }
                *state = CellState {
                    stamp: w,
                    mark: Mark::Seen,
                    parent: a as u8,
                    reward,
                };
                // The kept tail and the cells next to it win ties: where equally cheap ways
                // lead on (open ground), the search steps onto the tail and stops there rather
                // than carrying on to the goal along another of them.
                let rank = guide.rank(t.next);
                self.heap.push(Entry {
                    order: quantized(reward + ahead * guide.estimate(t.next)),
                    reward,
                    depth: depth.min((1 << DEPTH_BITS) - 1) | rank,
                    cell: t.next.0,
                });
            }
        }
        self.tested += self.inside.len() as u64;
    }

    /// The backed-up value of a window cell, or the table's for a cell outside.
    #[inline]
    fn successor_value(&self, env: &Env<'_>, q: &QTable, n: CellId) -> f64 {
        match self.here(n) {
            Some(Mark::Final | Mark::Tested) => self.value[n.index()],
            _ => Self::bootstrap(env, q, n),
        }
    }

    fn back_up(&mut self, env: &Env<'_>, q: &mut QTable) {
        let gamma = self.gamma;
        self.heap.clear();
        // Border: each window cell's best move out of the window.
        for k in 0..self.inside.len() {
            let p = self.inside[k];
            let mut best = f64::NEG_INFINITY;
            for a in 0..env.actions() {
                let t = env.step(p, a);
                if t.bumped || self.contains(t.next) {
                    continue;
                }
                let boot = if t.terminal { 0.0 } else { q.max(t.next) };
                best = best.max(t.reward + gamma * boot);
            }
            let v = best;
            self.value[p.index()] = v;
            if best > f64::NEG_INFINITY {
                self.heap.push(Entry {
                    order: exact_order(v),
                    reward: v,
                    depth: 0,
                    cell: p.0,
                });
            }
        }
        // Dijkstra order: the best value is final; it bounds its predecessors' values.
        while let Some(e) = self.heap.pop() {
            let p = CellId(e.cell);
            let i = p.index();
            if self.cell[i].mark == Mark::Final || e.reward != self.value[i] {
                continue;
            }
            self.cell[i].mark = Mark::Final;
            for (a, &opposite) in OPPOSITE.iter().enumerate().take(env.actions()) {
                let t = env.step(p, a);
                if t.bumped || self.here(t.next) != Some(Mark::Tested) {
                    continue;
                }
                let back = env.step(t.next, opposite);
                if back.next != p {
                    continue;
                }
                let v = back.reward + gamma * e.reward;
                let j = t.next.index();
                if v > self.value[j] {
                    self.value[j] = v;
                    self.heap.push(Entry {
                        order: exact_order(v),
                        reward: v,
                        depth: 0,
                        cell: t.next.0,
                    });
                }
            }
        }
        // Formula 2 at its fixed point, for every move of every window cell.
        for k in 0..self.inside.len() {
            let p = self.inside[k];
            let vp = self.value[p.index()];
            if vp == f64::NEG_INFINITY {
                continue;
            }
            for a in 0..env.actions() {
                let t = env.step(p, a);
                let value = if t.bumped {
                    t.reward + gamma * vp
                } else if t.terminal {
                    t.reward
                } else {
                    t.reward + gamma * self.successor_value(env, q, t.next)
                };
                q.set(p, a, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::grid::Grid;
    use crate::core::params::LearningParams;
    use crate::core::qtable::write_obstacle_free;

    #[test]
    fn a_window_that_reaches_the_goal_backs_up_exact_values() {
        // 5x3 with a wall in the middle column except at the top row: the prior points through
        // the wall, the backup must route over it.
        #[rustfmt::skip]
        let blocked = vec![
            false, false, true, false, false,
            false, false, true, false, false,
            false, false, false, false, false,
        ];
        let g = Grid::from_blocked(5, 3, blocked, Connectivity::Four).unwrap();
        let goal = g.cell(crate::core::cell::Coord::new(4, 0)).unwrap();
        let env = Env::new(&g, goal, &LearningParams::default());
        let mut q = QTable::new(15, 4);
        write_obstacle_free(&env, &mut q, 1.0, -300.0);
        let mut la = Lookahead::new(1000, 1.0, WindowUpdate::Dijkstra, 15);
        la.roll_out(&env, &mut q, CellId(0));
        // From (0,0): 2 down, 4 right, 2 up = 8 moves; entering the goal earns 100, 7 steps -1.
        assert_eq!(q.max(CellId(0)), 93.0);
        // The move right from (1,0) runs into the wall: -300 plus the cell's own value.
        assert_eq!(q.get(CellId(1), 0), -300.0 + q.max(CellId(1)));
        assert!(la.contains(CellId(0)) && !la.contains(goal));
    }

    #[test]
    fn a_small_window_stops_at_its_limit() {
        let g = Grid::from_blocked(10, 1, vec![false; 10], Connectivity::Four).unwrap();
        let env = Env::new(&g, CellId(9), &LearningParams::default());
        let mut q = QTable::new(10, 4);
        write_obstacle_free(&env, &mut q, 1.0, -300.0);
        let mut la = Lookahead::new(3, 1.0, WindowUpdate::Dijkstra, 10);
        la.roll_out(&env, &mut q, CellId(0));
        assert_eq!(la.tested, 3);
        assert!(la.contains(CellId(2)) && !la.contains(CellId(3)));
        // Consistent with the untouched prior beyond the window: 91 = 100 - 9 + ... exact here.
        assert_eq!(q.max(CellId(0)), 92.0);
    }
}
