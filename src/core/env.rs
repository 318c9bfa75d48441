//! The grid world the learners act in: moves, rewards and the goal.

use super::cell::CellId;
use super::grid::Grid;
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

/// The grid, the goal and the rewards of one task, with every move precomputed: the hot loop reads
/// one dense table entry per move instead of redoing coordinate arithmetic and neighbour checks.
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
    /// `cell * actions + action` -> the target cell, or [`OFF_MAP`] / [`REFUSED`].
    moves: Vec<u32>,
}

/// Move-table entry of a move off the map.
const OFF_MAP: u32 = u32::MAX;
/// Move-table entry of a move into an obstacle (or cutting past one).
const REFUSED: u32 = u32::MAX - 1;

impl<'g> Env<'g> {
    /// The task of reaching `goal` on `grid` with the rewards of `params`.
    pub fn new(grid: &'g Grid, goal: CellId, params: &LearningParams) -> Self {
        let actions = grid.connectivity().action_count();
        let mut moves = Vec::with_capacity(grid.len() * actions);
        for c in 0..grid.len() as u32 {
            for a in 0..actions {
                moves.push(match grid.target(CellId(c), a) {
                    None => OFF_MAP,
                    Some(_) => grid.can_move(CellId(c), a).map_or(REFUSED, |n| n.0),
                });
            }
        }
        Env {
            moves,
            grid,
            goal,
            reward_obstacle: params.reward_obstacle,
            reward_edge: params.reward_edge,
            reward_goal: params.reward_goal,
            reward_step: params.reward_step,
        }
    }

    /// Number of actions per state.
    pub fn actions(&self) -> usize {
        self.grid.connectivity().action_count()
    }

    /// The outcome of `action` from `cell`. Refused moves leave the robot in place.
    #[inline]
    pub fn step(&self, cell: CellId, action: usize) -> Transition {
        let bump = |reward| Transition {
            next: cell,
            reward,
            terminal: false,
            bumped: true,
        };
        match self.moves[cell.index() * self.actions() + action] {
            OFF_MAP => bump(self.reward_edge),
            REFUSED => bump(self.reward_obstacle),
            n if n == self.goal.0 => Transition {
                next: self.goal,
                reward: self.reward_goal,
                terminal: true,
                bumped: false,
            },
            n => Transition {
                next: CellId(n),
                reward: self.reward_step,
                terminal: false,
                bumped: false,
            },
        }
    }
}
