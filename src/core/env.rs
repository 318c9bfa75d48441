//! The grid world the learners act in: moves, rewards and the goal.
//!
//! # Rewards of moves with a cost
//!
//! The paper's moves all earn `reward_step` (-1), and the move into the goal `reward_goal`. With
//! octile lengths and cell costs ([`crate::core::grid`]) a move of cost `c` earns
//! `reward_step * c`, and the move into the goal `reward_goal + reward_step * (c - 1)`: both are
//! the paper's rewards when `c` is 1 (4-connected unit moves, bit for bit), and a path's return is
//! then `reward_goal - reward_step - reward_step * cost`, so the learner's best path is the
//! cheapest one, the path the reference A* finds. (Giving the goal move `reward_goal` whatever its
//! cost would leave the last move's cost out, and the learner's optimum would differ from A*'s.)

use super::cell::CellId;
use super::grid::Grid;
use super::moves::{MoveTable, OFF_MAP, REFUSED};
use super::params::LearningParams;

/// What one move does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Where the robot is afterwards (the same cell when the move was refused).
    pub next: CellId,
    /// The immediate reward.
    pub reward: f64,
    /// Whether `next` is the goal, which ends the episode.
    pub terminal: bool,
    /// Whether the move was refused (obstacle or map edge).
    pub bumped: bool,
}

/// The grid, the goal and the rewards of one task, with every move precomputed (the grid's
/// [`MoveTable`]): the hot loop reads one dense table entry per move instead of redoing coordinate
/// arithmetic and neighbour checks.
#[derive(Clone, Debug)]
pub struct Env<'g> {
    /// The map.
    pub grid: &'g Grid,
    /// The target cell.
    pub goal: CellId,
    /// Reward for a move into an obstacle.
    pub reward_obstacle: f64,
    /// Reward for a move off the map.
    pub reward_edge: f64,
    /// Reward for reaching the goal.
    pub reward_goal: f64,
    /// Reward for any other move.
    pub reward_step: f64,
    /// The grid's move table, shared with every other query on it.
    moves: &'g MoveTable,
}

impl<'g> Env<'g> {
    /// The task of reaching `goal` on `grid` with the rewards of `params`.
    pub fn new(grid: &'g Grid, goal: CellId, params: &LearningParams) -> Self {
        Env {
            moves: grid.moves(),
            grid,
            goal,
            reward_obstacle: params.reward_obstacle,
            reward_edge: params.reward_edge,
            reward_goal: params.reward_goal,
            reward_step: params.reward_step,
        }
    }

    /// The move table behind [`Env::step`].
    pub fn moves(&self) -> &'g MoveTable {
        self.moves
    }

    /// Number of actions per state.
    pub fn actions(&self) -> usize {
        self.grid.connectivity().action_count()
    }

    /// The outcome of `action` from `cell`. Refused moves leave the robot in place. Inlined
    /// always: it runs for every move a search or a TQL step tries, and as a call it was 3%
    /// of a short query's plan.
    #[inline(always)]
    pub fn step(&self, cell: CellId, action: usize) -> Transition {
        let bump = |reward| Transition {
            next: cell,
            reward,
            terminal: false,
            bumped: true,
        };
        match self.moves.get(cell, action) {
            OFF_MAP => bump(self.reward_edge),
            REFUSED => bump(self.reward_obstacle),
            n if n == self.goal.0 => Transition {
                next: self.goal,
                reward: self.reward_goal
                    + self.reward_step * (self.grid.move_cost(action, self.goal) - 1.0),
                terminal: true,
                bumped: false,
            },
            n => Transition {
                next: CellId(n),
                reward: self.reward_step * self.grid.move_cost(action, CellId(n)),
                terminal: false,
                bumped: false,
            },
        }
    }
}
