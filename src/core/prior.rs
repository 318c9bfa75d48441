//! The obstacle-free prior: RWKT's source knowledge laid over the whole task at once.
//!
//! The paper transfers the values of an obstacle-free 4x4 task onto a 4x4 window around the
//! robot, then adds `r_b` to the moves that are blocked in the real map (formula 5). The values
//! those source tasks converge to have a closed form. 4-connected, the goal is `d` moves away
//! (Manhattan distance), so
//!
//! ```text
//! V0(0) = 0 (the goal is terminal), V0(1) = r_goal, V0(d + 1) = r_step + gamma * V0(d)
//! Q0(s, a) = r(s, a) + gamma * V0(s')        for s' the successor
//! ```
//!
//! 8-connected with octile lengths (module [`crate::core::env`] for the rewards), the cheapest
//! obstacle-free path makes `|dx - dy|` straight moves and `min(dx, dy)` diagonal ones; with
//! `gamma` 1 its return is `r_goal - r_step + r_step * (max + (sqrt(2) - 1) * min)`, the octile
//! distance in value form. With `gamma` below 1 the straight moves are taken first (discounting
//! makes the dearer diagonals cheaper the later they come), a closed form of geometric sums.
//! Cell costs are not part of the obstacle-free task (its cells are free and cost nothing extra);
//! a move's own reward in a row is the map's, cost included.
//!
//! The `obstacle_free` prior writes these values for every free cell of the map, the window grown
//! to the task, and applies formula 5 to every move the map blocks (obstacle or corner cutting).
//!
//! # Interpretations
//!
//! - **Map edges.** The obstacle-free task has the map's own edges, so a move off the map is
//!   already refused there (`reward_edge`, the robot stays); formula 5 adds `r_b` only to moves the
//!   obstacle-free task would allow and the map blocks.
//! - **Optimism.** Obstacles and costs only make paths dearer, so `V0` is never below the true
//!   value when the goal's reward outweighs the steps (`r_goal >= r_step / (1 - gamma)`, always
//!   with the default rewards and gamma 1): the prior is an admissible, consistent heuristic in
//!   value form. This is what the `bellman_residual` convergence criterion relies on.
//! - **State values over the prior.** A search may raise its knowledge of a cell's value
//!   ([`QTable::set_state_value`](crate::core::qtable::QTable::set_state_value), the deep tests' adaptive update): a row not written yet then
//!   reads `r(s, a) + gamma * V(s')` with that value in place of `V0(s')`. Without any, the rows
//!   are exactly the prior's.
//! - **Blocked cells** keep zeros in the eager form: no episode starts in, enters or reads them.
//! - **Lazily.** [`ObstacleFreePrior`] gives the same values on demand; a table made with it
//!   ([`QTable::with_prior`](crate::core::qtable::QTable::with_prior)) reads them for rows it has not written, so a query touches only
//!   the cells its episodes reach instead of the whole map.

use crate::core::cell::{CellId, Coord};
use crate::core::env::Env;
use crate::core::grid::MOVE_LENGTH;
use crate::core::moves::{MoveTable, OFF_MAP, REFUSED};
use std::sync::Arc;

/// The obstacle-free values `V0(d)` for `d = 0..=max_distance` moves, 4-connected.
pub fn obstacle_free_values(env: &Env<'_>, gamma: f64, max_distance: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(max_distance + 1);
    v.push(0.0);
    if max_distance >= 1 {
        v.push(env.reward_goal);
    }
    while v.len() <= max_distance {
        let last = v[v.len() - 1];
        v.push(env.reward_step + gamma * last);
    }
    v
}

/// The obstacle-free prior of one task, evaluated on demand: a [`QTable`](crate::core::qtable::QTable) made with it reads
/// these values for every row it has not written yet, so the prior costs nothing for the cells
/// learning never reaches.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleFreePrior {
    moves: MoveTable,
    /// Each cell's cost value and the factors, shared with the grid (empty: uniform).
    cost_value: Arc<[u8]>,
    cost_factor: [f64; 101],
    width: i64,
    height: i64,
    goal: Coord,
    goal_cell: CellId,
    eight: bool,
    /// `V0(d)` for every 4-connected distance on the map.
    v0: Vec<f64>,
    reward_edge: f64,
    reward_obstacle: f64,
    reward_goal: f64,
    reward_step: f64,
    gamma: f64,
    r_b: f64,
}

impl ObstacleFreePrior {
    /// The prior of `env`'s task under discount `gamma`, with formula 5's `r_b`.
    pub fn new(env: &Env<'_>, gamma: f64, r_b: f64) -> Self {
        let grid = env.grid;
        let eight = env.actions() == 8;
        let (cost_value, cost_factor) = grid.cost_tables();
        ObstacleFreePrior {
            moves: env.moves().clone(),
            cost_value,
            cost_factor,
            width: grid.width() as i64,
            height: grid.height() as i64,
            goal: grid.coord(env.goal),
            goal_cell: env.goal,
            eight,
            v0: if eight {
                Vec::new()
            } else {
                obstacle_free_values(env, gamma, (grid.width() + grid.height()) as usize)
            },
            reward_edge: env.reward_edge,
            reward_obstacle: env.reward_obstacle,
            reward_goal: env.reward_goal,
            reward_step: env.reward_step,
            gamma,
            r_b,
        }
    }

    /// The goal cell of the task.
    pub fn goal(&self) -> CellId {
        self.goal_cell
    }

    /// The discount the values are taken under.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// `V0` of the cell at `from`: the obstacle-free return from it to the goal.
    #[inline]
    pub fn v0(&self, from: Coord) -> f64 {
        let (dx, dy) = (
            (from.x - self.goal.x).unsigned_abs(),
            (from.y - self.goal.y).unsigned_abs(),
        );
        if !self.eight {
            return self.v0[(dx + dy) as usize];
        }
        let diagonal = dx.min(dy) as f64;
        let straight = (dx.max(dy) - dx.min(dy)) as f64;
        let moves = straight + diagonal;
        if moves == 0.0 {
            return 0.0;
        }
        let (r, g) = (self.reward_step, self.gamma);
        if g == 1.0 {
            return self.reward_goal - r + r * (straight + std::f64::consts::SQRT_2 * diagonal);
        }
        // sum_{k=a}^{b-1} g^k
        let sum = |a: f64, b: f64| (g.powf(a) - g.powf(b)) / (1.0 - g);
        r * (sum(0.0, straight) + std::f64::consts::SQRT_2 * sum(straight, moves))
            + g.powf(moves - 1.0) * (self.reward_goal - r)
    }

    /// `V0` of `cell`.
    #[inline]
    pub fn v0_cell(&self, cell: CellId) -> f64 {
        self.v0(self.coord(cell))
    }

    /// The coordinates of `cell` (one 32-bit division: this runs for every row read).
    #[inline]
    pub fn coord(&self, cell: CellId) -> Coord {
        let w = self.width as u32;
        let y = cell.0 / w;
        Coord::new((cell.0 - y * w) as i64, y as i64)
    }

    #[inline]
    fn factor(&self, cell: u32) -> f64 {
        match self.cost_value.get(cell as usize) {
            Some(&v) => self.cost_factor[v as usize],
            None => 1.0,
        }
    }

    /// `Q0(cell, action)` with the state values `value` in place of `V0` for the successors:
    /// the reward of the move (the map's, cost included) plus the discounted value of where it
    /// leads; formula 5's `r_b` on moves the map refuses. Once a search has learned `cell`'s own
    /// value (`own`), a refused move is valued as the deep tests' backup values it, by the real
    /// model: `reward_obstacle + gamma * V(cell)` (the robot stays). Formula 5 on the prior's
    /// `V0` of the blocked cell would overrate it wherever the prior overrates by more than
    /// `|r_b|`, as in a maze, and the robot would walk into walls.
    #[inline]
    pub fn value_with(
        &self,
        cell: CellId,
        at: Coord,
        action: usize,
        own: Option<f64>,
        value: impl Fn(CellId, Coord) -> f64,
    ) -> f64 {
        let (dx, dy) = crate::core::actions::Connectivity::Eight.offsets()[action];
        let to = Coord::new(at.x + dx, at.y + dy);
        match self.moves.get(cell, action) {
            OFF_MAP => self.reward_edge + self.gamma * own.unwrap_or_else(|| value(cell, at)),
            REFUSED if own.is_some() => self.reward_obstacle + self.gamma * own.unwrap_or_default(),
            REFUSED => {
                // Formula 5: the map refuses a move the obstacle-free task allows.
                let free_value = if to == self.goal {
                    self.reward_goal + self.reward_step * (MOVE_LENGTH[action] - 1.0)
                } else {
                    self.reward_step * MOVE_LENGTH[action] + self.gamma * self.v0(to)
                };
                free_value + self.r_b
            }
            n if n == self.goal_cell.0 => {
                self.reward_goal + self.reward_step * (MOVE_LENGTH[action] * self.factor(n) - 1.0)
            }
            n => {
                self.reward_step * MOVE_LENGTH[action] * self.factor(n)
                    + self.gamma * value(CellId(n), to)
            }
        }
    }

    /// `Q0(cell, action)`.
    #[inline]
    pub fn value(&self, cell: CellId, action: usize) -> f64 {
        self.value_with(cell, self.coord(cell), action, None, |_, at| self.v0(at))
    }

    /// Fills `out` with the prior row of `cell`.
    #[inline]
    pub fn row(&self, cell: CellId, out: &mut [f64]) {
        for (a, v) in out.iter_mut().enumerate() {
            *v = self.value(cell, a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::grid::Grid;
    use crate::core::params::LearningParams;
    use crate::core::qtable::{write_obstacle_free, QTable};

    #[test]
    fn values_are_the_obstacle_free_returns_and_blocked_moves_get_r_b() {
        // 3x1 corridor, the goal at the right end, the middle free; then the middle blocked.
        let open = Grid::from_blocked(3, 1, vec![false; 3], Connectivity::Four).unwrap();
        let params = LearningParams::default();
        let env = Env::new(&open, CellId(2), &params);
        let mut q = QTable::new(3, 4);
        write_obstacle_free(&env, &mut q, 1.0, -300.0);
        // From cell 0, right leads to cell 1, one move from the goal: -1 + 100.
        assert_eq!(q.get(CellId(0), 0), 99.0);
        // Left is off the map: -300 + V0(2) = -300 + 99.
        assert_eq!(q.get(CellId(0), 2), -201.0);
        assert_eq!(q.get(CellId(1), 0), 100.0);

        let walled =
            Grid::from_blocked(3, 1, vec![false, true, false], Connectivity::Four).unwrap();
        let env = Env::new(&walled, CellId(2), &params);
        let mut q = QTable::new(3, 4);
        write_obstacle_free(&env, &mut q, 1.0, -300.0);
        assert_eq!(q.get(CellId(0), 0), 99.0 - 300.0);
        assert_eq!(&*q.row(CellId(1)), &[0.0; 4]);
    }

    #[test]
    fn the_lazy_prior_reads_as_the_eager_one_until_written() {
        #[rustfmt::skip]
        let blocked = vec![
            false, false, true, false,
            false, true, false, false,
            false, false, false, false,
        ];
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let g = Grid::from_blocked(4, 3, blocked.clone(), conn).unwrap();
            let env = Env::new(&g, CellId(3), &LearningParams::default());
            let mut eager = QTable::new(12, conn.action_count());
            write_obstacle_free(&env, &mut eager, 0.9, -300.0);
            let prior = ObstacleFreePrior::new(&env, 0.9, -300.0);
            let mut lazy = QTable::with_prior(12, conn.action_count(), prior);
            // The eager table is a zero table, stored in f32; the lazy one reads f64.
            let f32s = |row: &[f64]| row.iter().map(|v| *v as f32).collect::<Vec<_>>();
            for c in (0..12).map(CellId).filter(|c| !g.is_blocked(*c)) {
                assert_eq!(f32s(&lazy.row(c)), f32s(&eager.row(c)));
                assert_eq!(lazy.max(c) as f32, eager.max(c) as f32);
            }
            // Writing one value keeps the rest of the row's prior values.
            lazy.set(CellId(0), 1, -7.0);
            eager.set(CellId(0), 1, -7.0);
            assert_eq!(f32s(&lazy.row(CellId(0))), f32s(&eager.row(CellId(0))));
        }
    }

    #[test]
    fn formula_5_counted_on_unwritten_rows_reads_as_written_rows() {
        // Two copies of one lazy table: one gets formula 5 by writing rows (get, then set),
        // the other through `add`, which counts it beside unwritten rows.
        let g = Grid::from_blocked(6, 6, vec![false; 36], Connectivity::Eight).unwrap();
        let env = Env::new(&g, CellId(35), &LearningParams::default());
        let prior = ObstacleFreePrior::new(&env, 1.0, -300.0);
        let mut written = QTable::with_prior(36, 8, prior.clone());
        let mut counted = written.clone();
        written.set(CellId(7), 3, 12.5);
        counted.set(CellId(7), 3, 12.5);
        let moves = [(7, 2), (8, 2), (8, 2), (14, 5), (20, 0), (8, 6)];
        let check = |a: &QTable, b: &mut QTable| {
            for c in (0..36).map(CellId) {
                assert_eq!(&*a.row(c), &*b.row(c), "{c:?}");
                assert_eq!(a.get(c, 2), b.get(c, 2));
                assert_eq!(a.max(c), b.max_remembered(c));
            }
        };
        // A remembered best from before the addition is not read after it.
        counted.max_remembered(CellId(8));
        for &(c, a) in &moves {
            let v = written.get(CellId(c), a);
            written.set(CellId(c), a, v - 300.0);
            counted.add(CellId(c), a, -300.0);
        }
        check(&written, &mut counted);
        // Writing a counted row keeps its additions; a forgotten row reads the prior again.
        written.set(CellId(8), 1, 3.0);
        counted.set(CellId(8), 1, 3.0);
        written.forget_row(CellId(14));
        counted.forget_row(CellId(14));
        check(&written, &mut counted);
        // A new prior: rows written before keep the old prior's values and their additions.
        let moved = Env::new(&g, CellId(0), &LearningParams::default());
        written.rebind_prior(ObstacleFreePrior::new(&moved, 1.0, -300.0));
        counted.rebind_prior(ObstacleFreePrior::new(&moved, 1.0, -300.0));
        check(&written, &mut counted);
    }

    #[test]
    fn eight_connected_values_are_octile_distances_and_kept_state_values_replace_them() {
        let g = Grid::from_blocked(5, 5, vec![false; 25], Connectivity::Eight).unwrap();
        let goal = g.cell(Coord::new(4, 4)).unwrap();
        let params = LearningParams::default();
        let env = Env::new(&g, goal, &params);
        let prior = ObstacleFreePrior::new(&env, 1.0, -300.0);
        // (0, 1) to (4, 4): 3 diagonal moves and 1 straight one.
        let cost = 1.0 + 3.0 * std::f64::consts::SQRT_2;
        assert!((prior.v0(Coord::new(0, 1)) - (101.0 - cost)).abs() < 1e-12);
        // The same in discounted form, gamma 0.9: one straight step first, then diagonals.
        let d = ObstacleFreePrior::new(&env, 0.9, -300.0);
        let s2 = std::f64::consts::SQRT_2;
        let by_hand = -1.0 + 0.9 * (-s2) + 0.81 * (-s2) + 0.729 * (100.0 - s2 + 1.0);
        assert!((d.v0(Coord::new(0, 1)) - by_hand).abs() < 1e-9);
        // A kept state value takes V0's place in a predecessor's unwritten row.
        let mut q = QTable::with_prior(25, 8, prior.clone());
        let next = g.cell(Coord::new(1, 2)).unwrap();
        let from = g.cell(Coord::new(0, 1)).unwrap();
        let diag = Connectivity::Eight.action_of((1, 1)).unwrap();
        assert!((q.get(from, diag) - (-s2 + prior.v0_cell(next))).abs() < 1e-12);
        q.set_state_value(next, 50.0);
        assert_eq!(q.get(from, diag), -s2 + 50.0);
        assert_eq!(q.state_value(next), 50.0);
    }

    #[test]
    fn discounted_values_follow_the_recurrence() {
        let g = Grid::from_blocked(4, 1, vec![false; 4], Connectivity::Four).unwrap();
        let env = Env::new(&g, CellId(3), &LearningParams::default());
        let v = obstacle_free_values(&env, 0.8, 3);
        assert_eq!(v, vec![0.0, 100.0, -1.0 + 80.0, -1.0 + 0.8 * 79.0]);
    }
}
