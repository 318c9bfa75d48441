//! Tentative Q-learning (formulas 2-4).
//!
//! In each state `s_t` the robot first *tests* every action `a_ti` without moving: it looks at the
//! reward `r_ti` of the successor `s_ti` and updates `Q(s_t, a_ti)` (formula 2). It then picks
//! `k = argmax_i Q(s_t, a_ti)`, updates that value a second time with `V(s_t)` (formulas 3-4), and
//! moves to `s_tk`. Selection is greedy: the paper calls TQL "a deterministic search algorithm".
//!
//! # Interpretations of the printed formulas
//!
//! - **Formula 2's bracket.** As printed it reads `r_ti + gamma * Q_{t-1}(s_t, a_ti)`: the pair's own
//!   value, where ordinary Q-learning (formula 1) bootstraps from the successor, `max_a Q(s_ti, a)`.
//!   Both readings are implemented ([`Bootstrap::Printed`], [`Bootstrap::Successor`]). Under the printed
//!   one the update's fixed point is `r_ti / (1 - gamma)`: values never carry the goal's reward beyond
//!   its neighbours, so learning reduces to a visit-count-driven walk. Measured with
//!   `tql_planner bench --map config/maps/random-32-32-10.map --scen config/maps/random-32-32-10.map.scen
//!   --queries 20 --seed 1 --methods tql,tql_rwkt [--set tql_bootstrap=printed]`:
//!   `successor`: tql and tql_rwkt converged on 20/20 queries, median learn time 0.6 and 0.7 ms;
//!   `printed`: tql converged on 0/20 (it still found paths, median learn time 58 ms), tql_rwkt
//!   found a path on only 9/20 and converged on 1/20. `successor` is the default.
//! - **Formula 4's `V(s_t) = max{Q_{t-1}(s_ti, a_ti)}`.** The same index pair `(s_ti, a_ti)` names the
//!   tentative values, and `k` is their argmax, so under the printed reading `V(s_t)` is the best
//!   tentative value `Q(s_t, a_tk)` just computed by formula 2 (a second reinforcement of the choice,
//!   "which strengthen the choice for the second time"). Under the successor reading it is the
//!   chosen successor's value `max_a Q(s_tk, a)`, which makes formula 3 a second Q-learning update.
//! - **Values after the test.** `k` is chosen on the values formula 2 has just written (the "test
//!   results"), not on the values before it.
//! - **Ties.** Exact ties (above all the zeros of an untouched table) are broken uniformly at random
//!   with the caller's RNG; with a fixed seed the run is still reproducible.
//! - **Unwritten successors** (`bootstrap_state_values`, on in the scaled profile, off in the
//!   paper's, where every row is stored and holds its best beside it). A table with a prior
//!   computes a row it never wrote from the values of its cell's successors, so the bracket's
//!   `max_a Q(s_ti, a)` for such a successor would read eight more values, and eight tests a
//!   step made a short query's walk cost about eight A* expansions a path cell. With the setting
//!   the bracket reads the one value that row is built from: a search's state value, else the
//!   prior's `V0`. The table is optimistic, so this is never below the row's best, and it equals
//!   it on the cells of a path the deep tests found (their values are exact); a row with formula
//!   5 additions counted beside it is read in full. Measured (README, "Plans a robot can
//!   drive"): every plan still cost-optimal in one episode, short queries about a third faster.
//! - **Refused moves.** A test of a move into an obstacle or off the map earns `reward_obstacle` or
//!   `reward_edge` with the robot's own cell as successor. The goal is terminal: its bootstrap is 0.

use super::{EpisodeTrace, LoopErasedPath, STOP_POLL_STEPS};
use crate::core::cell::CellId;
use crate::core::env::{Env, Transition};
use crate::core::params::Bootstrap;
use crate::core::qtable::{self, QTable};
use rand::Rng;

/// The TQL update constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TqlRule {
    /// Learning rate.
    pub alpha: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Reading of formulas 2 and 4.
    pub bootstrap: Bootstrap,
    /// Whether exact ties among the tested values are broken at random (the paper's reading) or
    /// by the lowest action index, the order the greedy path is read in.
    pub random_ties: bool,
    /// Whether formula 2 bootstraps from an unwritten row's state value (one read) instead of
    /// the best of the row computed from its successors (`bootstrap_state_values`).
    pub state_values: bool,
}

impl TqlRule {
    /// The rule `params` describe.
    pub fn from_params(params: &crate::core::params::LearningParams) -> Self {
        TqlRule {
            alpha: params.alpha,
            gamma: params.gamma,
            bootstrap: params.tql_bootstrap,
            random_ties: params.random_ties,
            state_values: params.bootstrap_state_values,
        }
    }

    /// One TQL step from `s`: test every action (formula 2), reinforce the best (formulas 3-4),
    /// and return the chosen move's transition.
    #[inline]
    pub fn step(&self, env: &Env<'_>, q: &mut QTable, s: CellId, rng: &mut impl Rng) -> Transition {
        self.step_preferring(env, q, s, rng, None)
    }

    /// [`TqlRule::step`], taking `prefer` when it is among the best tested actions (the deep
    /// tests' route through a tie, see [`crate::core::learners::lookahead`]).
    #[inline]
    pub fn step_preferring(
        &self,
        env: &Env<'_>,
        q: &mut QTable,
        s: CellId,
        rng: &mut impl Rng,
        prefer: Option<usize>,
    ) -> Transition {
        let actions = env.actions();
        match (q.dense_mut(), actions) {
            (Some((values, best)), 4) => {
                return self.step_dense::<4>(env, values, best, s, rng, prefer)
            }
            (Some((values, best)), 8) => {
                return self.step_dense::<8>(env, values, best, s, rng, prefer)
            }
            _ => {}
        }
        self.step_lazy(env, q, s, rng, prefer)
    }

    /// [`TqlRule::step_preferring`] on a table with a prior: the row of `s` is read once
    /// (computed from the prior when unwritten), tested and reinforced in place, and written
    /// once, which leaves the values [`TqlRule::test_all`] and a write per action would, in the
    /// same order (a refused move's successor is `s`, read off the row as it is being tested).
    #[inline]
    fn step_lazy(
        &self,
        env: &Env<'_>,
        q: &mut QTable,
        s: CellId,
        rng: &mut impl Rng,
        prefer: Option<usize>,
    ) -> Transition {
        let (mut row, known) = if self.state_values {
            q.row_with_successor_values(s)
        } else {
            (q.row(s), [None; 8])
        };
        let mut tests = [None; 8];
        for (a, slot) in tests.iter_mut().enumerate().take(env.actions()) {
            let t = env.step(s, a);
            let old = row[a];
            let bootstrap = match self.bootstrap {
                Bootstrap::Printed => old,
                Bootstrap::Successor if t.terminal => 0.0,
                Bootstrap::Successor if t.next == s => qtable::row_max(&row),
                Bootstrap::Successor => match known[a] {
                    Some(v) => v,
                    None => self.successor_value(q, t.next),
                },
            };
            row[a] = self.blend(old, t.reward, bootstrap);
            *slot = Some(t);
        }
        // Tables with a prior (the only ones here) hold f64 sums taken in different orders:
        // the route's move counts as best within the residual tolerance of the best.
        let best = qtable::row_max(&row);
        let tolerance = crate::core::settled::RESIDUAL_TOLERANCE * best.abs().max(1.0);
        let k = match prefer {
            Some(a) if row[a] >= best - tolerance => a,
            _ if self.random_ties => qtable::argmax_random(&row, rng),
            _ => qtable::argmax_first(&row),
        };
        let Some(chosen) = tests[k] else {
            q.set_row(s, &row);
            return env.step(s, k);
        };
        let v = match self.bootstrap {
            Bootstrap::Printed => row[k],
            Bootstrap::Successor if chosen.terminal => 0.0,
            Bootstrap::Successor if chosen.next == s => qtable::row_max(&row),
            Bootstrap::Successor => match known[k] {
                Some(v) => v,
                None => self.successor_value(q, chosen.next),
            },
        };
        let old = row[k];
        row[k] = self.blend(old, chosen.reward, v);
        q.set_row(s, &row);
        chosen
    }

    /// [`TqlRule::step_preferring`] on a dense table: the same arithmetic in the same order (bit
    /// for bit), on one slice, with no per-read dispatch.
    #[inline]
    fn step_dense<const N: usize>(
        &self,
        env: &Env<'_>,
        v: &mut [f32],
        best: &mut [f32],
        s: CellId,
        rng: &mut impl Rng,
        prefer: Option<usize>,
    ) -> Transition {
        let base = s.index() * N;
        // Values are never NaN (finite, validated parameters) nor -0.0 (no reward is -0.0), so
        // a comparison max equals `f32::max` bit for bit, without its NaN handling.
        let row_max = |v: &[f32]| {
            v[base..base + N]
                .iter()
                .fold(f32::NEG_INFINITY, |m, &x| if x > m { x } else { m })
        };
        let mut tests = [None; N];
        for (a, slot) in tests.iter_mut().enumerate() {
            let t = env.step(s, a);
            let old = v[base + a] as f64;
            // A refused move's successor is `s` itself, whose row is changing under this loop:
            // its best is read off the row; any other successor's kept best is current.
            let bootstrap = match self.bootstrap {
                Bootstrap::Printed => old,
                Bootstrap::Successor if t.terminal => 0.0,
                Bootstrap::Successor if t.next == s => row_max(v) as f64,
                Bootstrap::Successor => best[t.next.index()] as f64,
            };
            v[base + a] = self.blend(old, t.reward, bootstrap) as f32;
            *slot = Some(t);
        }
        best[s.index()] = row_max(v);
        let row = &v[base..base + N];
        let k = match prefer {
            Some(a) if row[a] == best[s.index()] => a,
            _ if self.random_ties => qtable::argmax_random(row, rng),
            _ => qtable::argmax_first(row),
        };
        let Some(chosen) = tests[k] else {
            return env.step(s, k);
        };
        let bootstrap = match self.bootstrap {
            Bootstrap::Printed => v[base + k] as f64,
            Bootstrap::Successor if chosen.terminal => 0.0,
            Bootstrap::Successor => best[chosen.next.index()] as f64,
        };
        let old = v[base + k] as f64;
        v[base + k] = self.blend(old, chosen.reward, bootstrap) as f32;
        best[s.index()] = row_max(v);
        chosen
    }

    /// The successor value formula 2 bootstraps from on a table with a prior: `max_a Q(n, a)`,
    /// or with `state_values` an unwritten row's state value ([`QTable::unwritten_value`]).
    #[inline]
    fn successor_value(&self, q: &mut QTable, n: CellId) -> f64 {
        if self.state_values {
            if let Some(v) = q.unwritten_value(n) {
                return v;
            }
        }
        q.max_remembered(n)
    }

    /// Formula 2: tests every action of `s` and returns the tests' transitions.
    #[inline]
    pub fn test_all(&self, env: &Env<'_>, q: &mut QTable, s: CellId) -> [Option<Transition>; 8] {
        let mut tests = [None; 8];
        for (a, slot) in tests.iter_mut().enumerate().take(env.actions()) {
            let t = env.step(s, a);
            let old = q.get(s, a);
            let bootstrap = match self.bootstrap {
                Bootstrap::Printed => old,
                Bootstrap::Successor if t.terminal => 0.0,
                Bootstrap::Successor => q.max_remembered(t.next),
            };
            q.set(s, a, self.blend(old, t.reward, bootstrap));
            *slot = Some(t);
        }
        tests
    }

    #[inline]
    fn blend(&self, old: f64, reward: f64, bootstrap: f64) -> f64 {
        (1.0 - self.alpha) * old + self.alpha * (reward + self.gamma * bootstrap)
    }
}

/// One TQL episode from `start`. `before_step` runs before each step with the robot's cell
/// (the rolling-window transfer and the deep tentative tests hook in there; generic, so an empty
/// hook costs nothing in the hot loop). The hook may name a preferred action, taken when it ties
/// with the best tested one.
#[allow(clippy::too_many_arguments)]
pub fn run_episode(
    env: &Env<'_>,
    q: &mut QTable,
    rule: TqlRule,
    start: CellId,
    step_cap: u64,
    recorder: &mut LoopErasedPath,
    rng: &mut impl Rng,
    stop: &mut dyn FnMut() -> bool,
    before_step: &mut impl FnMut(&mut QTable, CellId) -> Option<usize>,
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
        if q.is_exact(s) {
            // A kept path's exact tail (crate::core::repair): the rest of the way is known.
            return EpisodeTrace {
                steps,
                reached: true,
                cancelled: false,
            };
        }
        let prefer = before_step(q, s);
        if prefer == Some(super::lookahead::END_EPISODE) {
            return EpisodeTrace {
                steps,
                reached: false,
                cancelled: true,
            };
        }
        let t = rule.step_preferring(env, q, s, rng, prefer);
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

    fn corridor() -> Grid {
        // 3x1: start 0, goal 2.
        Grid::from_blocked(3, 1, vec![false; 3], Connectivity::Four).unwrap()
    }

    #[test]
    fn printed_reading_tests_every_action_with_its_own_value() {
        let grid = corridor();
        let env = Env::new(&grid, CellId(2), &LearningParams::default());
        let mut q = QTable::new(3, 4);
        let rule = TqlRule {
            alpha: 0.5,
            gamma: 0.8,
            bootstrap: Bootstrap::Printed,
            random_ties: true,
            state_values: false,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let t = rule.step(&env, &mut q, CellId(1), &mut rng);
        // Right is the goal: test 0.5*100 = 50, then reinforced: 0.5*50 + 0.5*(100 + 0.8*50) = 95.
        assert_eq!(q.get(CellId(1), 0), 95.0);
        // Left is a free step: 0.5*(-1 + 0.8*0) = -0.5. Up and down leave the map: -150.
        assert_eq!(q.get(CellId(1), 2), -0.5);
        assert_eq!(q.get(CellId(1), 1), -150.0);
        assert_eq!(q.get(CellId(1), 3), -150.0);
        assert!(t.terminal);
        assert_eq!(t.next, CellId(2));
    }

    #[test]
    fn successor_reading_bootstraps_from_the_next_state() {
        let grid = corridor();
        let env = Env::new(&grid, CellId(2), &LearningParams::default());
        let mut q = QTable::new(3, 4);
        q.set(CellId(1), 0, 40.0);
        let rule = TqlRule {
            alpha: 0.5,
            gamma: 0.8,
            bootstrap: Bootstrap::Successor,
            random_ties: true,
            state_values: false,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let t = rule.step(&env, &mut q, CellId(0), &mut rng);
        // Right: test 0.5*(-1 + 0.8*40) = 15.5, then reinforced: 0.5*15.5 + 0.5*(-1 + 0.8*40) = 23.25.
        assert_eq!(q.get(CellId(0), 0), 23.25);
        assert_eq!(t.next, CellId(1));
        assert!(!t.terminal);
    }

    #[test]
    fn an_episode_reaches_the_goal_in_a_corridor() {
        let grid = corridor();
        let params = LearningParams::default();
        let env = Env::new(&grid, CellId(2), &params);
        let mut q = QTable::new(3, 4);
        let rule = TqlRule {
            alpha: 0.5,
            gamma: 0.8,
            bootstrap: Bootstrap::Successor,
            random_ties: true,
            state_values: false,
        };
        let mut rec = LoopErasedPath::new(3);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let trace = run_episode(
            &env,
            &mut q,
            rule,
            CellId(0),
            100,
            &mut rec,
            &mut rng,
            &mut || false,
            &mut |_, _| None,
        );
        assert!(trace.reached);
        assert_eq!(rec.path(), &[CellId(0), CellId(1), CellId(2)]);
    }
}
