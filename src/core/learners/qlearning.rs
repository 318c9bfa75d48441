//! Q-learning (formula 1) with the paper's two selection strategies.
//!
//! `Q(s,a) <- (1-alpha) Q(s,a) + alpha [r + gamma max_a' Q(s',a')]`, with the bootstrap term 0 when
//! `s'` is the goal. A refused move (obstacle, map edge) earns its penalty and leaves the robot in place.

use super::{EpisodeTrace, LoopErasedPath, STOP_POLL_STEPS};
use crate::core::cell::CellId;
use crate::core::env::Env;
use crate::core::qtable::QTable;
use rand::Rng;

/// How the next action is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Selection {
    /// Softmax over Q-values at this temperature.
    Boltzmann {
        /// Temperature; lower is greedier.
        temperature: f64,
    },
    /// The paper's inverted epsilon-greedy: greedy with this probability, uniform otherwise.
    Egreedy {
        /// Probability of the greedy action.
        greedy_probability: f64,
    },
}

impl Selection {
    /// Picks an action in `cell`.
    pub fn choose(&self, q: &QTable, cell: CellId, rng: &mut impl Rng) -> usize {
        match *self {
            Selection::Boltzmann { temperature } => boltzmann(&q.row(cell), temperature, rng),
            Selection::Egreedy { greedy_probability } => {
                if rng.random::<f64>() < greedy_probability {
                    q.argmax_random(cell, rng)
                } else {
                    rng.random_range(0..q.actions())
                }
            }
        }
    }
}

fn boltzmann(row: &[f64], temperature: f64, rng: &mut impl Rng) -> usize {
    // Shift by the maximum so exp() cannot overflow at low temperature.
    let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut weights = [0.0f64; 8];
    let mut total = 0.0;
    for (w, v) in weights.iter_mut().zip(row) {
        *w = ((*v - best) / temperature).exp();
        total += *w;
    }
    let mut pick = rng.random::<f64>() * total;
    for (a, w) in weights.iter().enumerate().take(row.len()) {
        if pick < *w {
            return a;
        }
        pick -= w;
    }
    row.len() - 1
}

/// One Q-learning episode from `start`.
#[allow(clippy::too_many_arguments)]
pub fn run_episode(
    env: &Env<'_>,
    q: &mut QTable,
    alpha: f64,
    gamma: f64,
    selection: Selection,
    start: CellId,
    step_cap: u64,
    recorder: &mut LoopErasedPath,
    rng: &mut impl Rng,
    stop: &mut dyn FnMut() -> bool,
) -> EpisodeTrace {
    let mut s = start;
    recorder.restart(start);
    let mut steps = 0;
    while steps < step_cap {
        if steps % STOP_POLL_STEPS == STOP_POLL_STEPS - 1 && stop() {
            return EpisodeTrace {
                steps,
                reached: false,
                cancelled: true,
            };
        }
        let a = selection.choose(q, s, rng);
        let t = env.step(s, a);
        let bootstrap = if t.terminal { 0.0 } else { q.max(t.next) };
        let old = q.get(s, a);
        q.set(
            s,
            a,
            (1.0 - alpha) * old + alpha * (t.reward + gamma * bootstrap),
        );
        steps += 1;
        s = t.next;
        recorder.push(s);
        if t.terminal {
            return EpisodeTrace {
                steps,
                reached: true,
                cancelled: false,
            };
        }
    }
    EpisodeTrace {
        steps,
        reached: false,
        cancelled: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::actions::Connectivity;
    use crate::core::grid::Grid;
    use crate::core::params::LearningParams;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn formula_1_update_on_a_goal_move() {
        let grid = Grid::from_blocked(2, 1, vec![false; 2], Connectivity::Four).unwrap();
        let env = Env::new(&grid, CellId(1), &LearningParams::default());
        let mut q = QTable::new(2, 4);
        let mut rec = LoopErasedPath::new(2);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let sel = Selection::Egreedy {
            greedy_probability: 0.0,
        };
        let trace = run_episode(
            &env,
            &mut q,
            0.5,
            0.8,
            sel,
            CellId(0),
            10_000,
            &mut rec,
            &mut rng,
            &mut || false,
        );
        assert!(trace.reached);
        // The last move went right into the goal: 0.5 * 0 + 0.5 * 100.
        assert_eq!(q.get(CellId(0), 0), 50.0);
        assert_eq!(rec.path(), &[CellId(0), CellId(1)]);
    }

    #[test]
    fn boltzmann_prefers_higher_values_at_low_temperature() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let row = [0.0f64, 5.0, 0.0, 0.0];
        let picks = (0..1000)
            .filter(|_| boltzmann(&row, 0.5, &mut rng) == 1)
            .count();
        assert!(picks > 990, "{picks}");
        let even = (0..4000)
            .filter(|_| boltzmann(&row, 1e6, &mut rng) == 1)
            .count();
        assert!((800..1200).contains(&even), "{even}");
    }
}
