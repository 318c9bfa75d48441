//! The obstacle-free prior: RWKT's source knowledge laid over the whole task at once.
//!
//! The paper transfers the values of an obstacle-free 4x4 task onto a 4x4 window around the
//! robot, then adds `r_b` to the moves that are blocked in the real map (formula 5). The values
//! those source tasks converge to have a closed form: in an obstacle-free grid the goal is `d`
//! moves away (Manhattan distance when 4-connected, Chebyshev when 8-connected), so
//!
//! ```text
//! V0(0) = 0 (the goal is terminal), V0(1) = r_goal, V0(d + 1) = r_step + gamma * V0(d)
//! Q0(s, a) = r(s, a) + gamma * V0(s')        for s' the obstacle-free successor
//! ```
//!
//! The `obstacle_free` prior writes these values for every free cell of the map, the window grown
//! to the task, and applies formula 5 to every move the map blocks (obstacle or corner cutting).
//!
//! # Interpretations
//!
//! - **Map edges.** The obstacle-free task has the map's own edges, so a move off the map is
//!   already refused there (`reward_edge`, the robot stays); formula 5 adds `r_b` only to moves the
//!   obstacle-free task would allow and the map blocks.
//! - **Optimism.** Obstacles only lengthen paths, so `V0` is never below the true value when the
//!   goal's reward outweighs the steps (`r_goal >= r_step / (1 - gamma)`, always with the default
//!   rewards and gamma 1): the prior is an admissible, consistent heuristic in value form. This is
//!   what the `bellman_residual` convergence criterion relies on.
//! - **Blocked cells** keep zeros in the eager form: no episode starts in, enters or reads them.
//! - **Lazily.** [`ObstacleFreePrior`] gives the same values on demand; a table made with it
//!   ([`QTable::with_prior`]) reads them for rows it has not written, so a query touches only
//!   the cells its episodes reach instead of the whole map.

use crate::core::actions::Connectivity;
use crate::core::cell::{CellId, Coord};
use crate::core::env::Env;
use crate::core::moves::{MoveTable, REFUSED};
use crate::core::qtable::QTable;

/// The obstacle-free values `V0(d)` for `d = 0..=max_distance`.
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

/// Moves from `a` to `b` in a grid without obstacles.
#[inline]
fn distance(a: Coord, b: Coord, eight: bool) -> usize {
    let (dx, dy) = ((a.x - b.x).unsigned_abs(), (a.y - b.y).unsigned_abs());
    (if eight { dx.max(dy) } else { dx + dy }) as usize
}

/// The obstacle-free prior of one task, evaluated on demand: a [`QTable`] made with it reads
/// these values for every row it has not written yet, so the prior costs nothing for the cells
/// learning never reaches.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleFreePrior {
    moves: MoveTable,
    width: i64,
    height: i64,
    goal: Coord,
    eight: bool,
    /// `V0(d)` for every distance on the map.
    v0: Vec<f64>,
    reward_edge: f64,
    reward_goal: f64,
    reward_step: f64,
    gamma: f64,
    r_b: f64,
}

impl ObstacleFreePrior {
    /// The prior of `env`'s task under discount `gamma`, with formula 5's `r_b`.
    pub fn new(env: &Env<'_>, gamma: f64, r_b: f64) -> Self {
        let grid = env.grid;
        ObstacleFreePrior {
            moves: env.moves().clone(),
            width: grid.width() as i64,
            height: grid.height() as i64,
            goal: grid.coord(env.goal),
            eight: env.actions() == 8,
            v0: obstacle_free_values(env, gamma, (grid.width() + grid.height()) as usize),
            reward_edge: env.reward_edge,
            reward_goal: env.reward_goal,
            reward_step: env.reward_step,
            gamma,
            r_b,
        }
    }

    /// `Q0(cell, action)`, as stored (`f32`).
    #[inline]
    pub fn value(&self, cell: CellId, action: usize) -> f32 {
        let (x, y) = (cell.0 as i64 % self.width, cell.0 as i64 / self.width);
        let here = Coord::new(x, y);
        let offsets = if self.eight {
            Connectivity::Eight.offsets()
        } else {
            Connectivity::Four.offsets()
        };
        let (dx, dy) = offsets[action];
        let to = Coord::new(x + dx, y + dy);
        let value = if !(0..self.width).contains(&to.x) || !(0..self.height).contains(&to.y) {
            self.reward_edge + self.gamma * self.v0[distance(here, self.goal, self.eight)]
        } else {
            let free_value = if to == self.goal {
                self.reward_goal
            } else {
                self.reward_step + self.gamma * self.v0[distance(to, self.goal, self.eight)]
            };
            // Formula 5: the map refuses a move the obstacle-free task allows.
            if self.moves.get(cell, action) == REFUSED {
                free_value + self.r_b
            } else {
                free_value
            }
        };
        value as f32
    }

    /// Fills `out` with the prior row of `cell`.
    #[inline]
    pub fn row(&self, cell: CellId, out: &mut [f32]) {
        for (a, v) in out.iter_mut().enumerate() {
            *v = self.value(cell, a);
        }
    }
}

/// Writes the obstacle-free prior with formula 5 into `q` for every free cell of `env`'s grid
/// (the eager form of [`ObstacleFreePrior`]).
pub fn write_obstacle_free(env: &Env<'_>, q: &mut QTable, gamma: f64, r_b: f64) {
    let prior = ObstacleFreePrior::new(env, gamma, r_b);
    for c in 0..env.grid.len() as u32 {
        let cell = CellId(c);
        if env.grid.is_blocked(cell) {
            continue;
        }
        for a in 0..env.actions() {
            q.set(cell, a, prior.value(cell, a) as f64);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::grid::Grid;
    use crate::core::params::LearningParams;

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
            for c in (0..12).map(CellId).filter(|c| !g.is_blocked(*c)) {
                assert_eq!(&*lazy.row(c), &*eager.row(c));
                assert_eq!(lazy.max(c), eager.max(c));
                assert_eq!(lazy.argmax_first(c), eager.argmax_first(c));
            }
            // Writing one value keeps the rest of the row's prior values.
            lazy.set(CellId(0), 1, -7.0);
            eager.set(CellId(0), 1, -7.0);
            assert_eq!(&*lazy.row(CellId(0)), &*eager.row(CellId(0)));
        }
    }

    #[test]
    fn discounted_values_follow_the_recurrence() {
        let g = Grid::from_blocked(4, 1, vec![false; 4], Connectivity::Four).unwrap();
        let env = Env::new(&g, CellId(3), &LearningParams::default());
        let v = obstacle_free_values(&env, 0.8, 3);
        assert_eq!(v, vec![0.0, 100.0, -1.0 + 80.0, -1.0 + 0.8 * 79.0]);
    }
}
