//! The learning loop: episodes from start to goal until the greedy path settles.
//!
//! After every episode the greedy path (argmax from the start, lowest action on exact ties) is read
//! off the Q-table. Under `convergence: stable_path` (the paper's reading) learning has converged
//! when that path is valid and the same after `convergence_episodes` consecutive episodes;
//! `converged_at_episode` is the first of them. Under `convergence: bellman_residual` it has
//! converged as soon as an episode's loop-erased path is greedy (each move's value the best of its
//! cell, ties allowed) with zero Bellman residual along it, `Q(s, a) = r + gamma * max Q(s', .)`
//! exactly as stored after the episode; `converged_at_episode` is that episode and the path is the
//! result. (The walked path rather than the lowest-index read-out: where equally short paths tie,
//! the read-out may wander through cells no episode visits, so it could never be checked.)
//! Then the path's return telescopes to `max Q(start, .)`, and when the table is optimistic (never
//! below the true values, as under the `obstacle_free` prior and gamma-1 backups) no path does
//! better: the path is optimal. Without an optimistic table the criterion still stops learning but
//! proves nothing. The result is the converged greedy path, or when learning stops unconverged the
//! shortest valid path seen (greedy paths and loop-erased episode trajectories), flagged as not
//! converged.

use crate::core::cell::CellId;
use crate::core::env::Env;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::learners::lookahead::Lookahead;
use crate::core::learners::qlearning::{self, Selection};
use crate::core::learners::tql::{self, TqlRule};
use crate::core::learners::{EpisodeTrace, LoopErasedPath};
use crate::core::params::{Convergence, LearningParams, Method, ValuePrior};
use crate::core::path::Path;
use crate::core::prior;
use crate::core::qtable::QTable;
use crate::core::repair::{self, Repair};
pub use crate::core::settled::RESIDUAL_TOLERANCE;
use crate::core::settled::{is_settled, GreedyScratch};
use crate::core::transfer::{penalize_moves_into, RollingWindows, SourceTasks};
use rand::Rng;

/// Progress of learning, after one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeReport {
    /// The episode just finished (1-based).
    pub episode: u32,
    /// Moves it took.
    pub steps: u64,
    /// Whether it reached the goal.
    pub reached: bool,
    /// Moves of the greedy path after it, if that path is valid.
    pub greedy_length: Option<usize>,
    /// For how many consecutive episodes the greedy path has been this one.
    pub stable_for: u32,
}

/// What the caller can see and steer while learning runs: cancellation and progress.
pub trait Monitor {
    /// Asked between episodes and every so many moves; `true` ends learning.
    fn should_stop(&mut self) -> bool {
        false
    }
    /// Told after each episode.
    fn episode_done(&mut self, _report: &EpisodeReport) {}
    /// Whether to be shown the learning state after each episode ([`Monitor::episode_seen`]).
    /// Asked once a run: a watched run also records the cells its deep tests expand.
    fn watches(&self) -> bool {
        false
    }
    /// The learning state after an episode, for a monitor that [`Monitor::watches`]; called
    /// after [`Monitor::episode_done`]. A viewer keeps what it shows at its own rate.
    fn episode_seen(&mut self, _view: &EpisodeView<'_>) {}
}

/// What a watching [`Monitor`] is shown after an episode: the table as it stands, the episode's
/// walk and its tests, and the greedy path.
#[derive(Clone, Copy, Debug)]
pub struct EpisodeView<'a> {
    /// The episode's report, as given to [`Monitor::episode_done`].
    pub report: &'a EpisodeReport,
    /// The grid learned on.
    pub grid: &'a Grid,
    /// The Q-table after the episode.
    pub q: &'a QTable,
    /// The episode's walk, loop-erased (empty when it did not reach the goal).
    pub walked: &'a [CellId],
    /// The cells the episode's deep tentative tests expanded (empty without `lookahead`).
    pub tested: &'a [CellId],
    /// The greedy path after the episode, if valid.
    pub greedy: Option<&'a Path>,
}

/// A monitor that never stops learning and ignores progress.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unmonitored;

impl Monitor for Unmonitored {}

impl<F: FnMut() -> bool> Monitor for F {
    fn should_stop(&mut self) -> bool {
        self()
    }
}

/// Why learning ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The greedy path settled.
    Converged,
    /// `max_episodes` were run.
    MaxEpisodes,
    /// The monitor asked to stop (time budget, preemption, shutdown).
    Cancelled,
    /// A replan's deep tests reached the work bound set with [`Learner::limit_work`]: the
    /// replan plans afresh instead ([`crate::core::planner::replan`]).
    WorkBound,
}

/// The outcome of a learning run.
#[derive(Clone, Debug)]
pub struct Learning {
    /// Episodes run.
    pub episodes: u32,
    /// Moves of each episode.
    pub episode_lengths: Vec<u64>,
    /// First episode of the settled greedy path, when converged.
    pub converged_at_episode: Option<u32>,
    /// Why learning ended.
    pub stop: StopReason,
    /// The result: the converged greedy path, else the shortest valid path seen, if any.
    pub path: Option<Path>,
    /// The shortest valid path seen in any episode (loop-erased trajectories and greedy paths).
    pub best_path: Option<Path>,
    /// Rolling windows set by the transfer (0 unless `tql_rwkt` ran its first episode).
    pub windows_set: u32,
    /// Look-ahead windows rolled out by the deep tentative tests (0 without `lookahead`).
    pub lookahead_windows: u64,
    /// Cells tested in those windows.
    pub lookahead_tested: u64,
}

impl Learning {
    /// Whether the greedy path settled (at `converged_at_episode`).
    pub fn converged(&self) -> bool {
        self.converged_at_episode.is_some()
    }
}

/// Learns one query on one grid; keeps its Q-table so that a changed map can be re-learned warm.
#[derive(Clone, Debug)]
pub struct Learner<'g> {
    grid: &'g Grid,
    start: CellId,
    goal: CellId,
    params: LearningParams,
    q: QTable,
    warm: bool,
    /// A kept path's exact tail ([`crate::core::repair`]): an episode that ends on one of its
    /// cells is spliced onto the rest of it.
    tail: Vec<CellId>,
    /// Cells the deep tests may test in all, when bounded ([`Learner::limit_work`]).
    work_limit: Option<u64>,
}

impl<'g> Learner<'g> {
    /// A learner with a fresh Q-table: zeros, or the obstacle-free prior when `params` ask for
    /// it. `params` must be validated.
    pub fn new(grid: &'g Grid, start: CellId, goal: CellId, params: LearningParams) -> Self {
        let actions = grid.connectivity().action_count();
        let q = match params.value_prior {
            ValuePrior::Zero => QTable::new(grid.len(), actions),
            ValuePrior::ObstacleFree => {
                let env = Env::new(grid, goal, &params);
                let prior = prior::ObstacleFreePrior::new(&env, params.gamma, params.r_b);
                QTable::with_prior(grid.len(), actions, prior)
            }
        };
        Learner {
            grid,
            start,
            goal,
            params,
            q,
            warm: false,
            tail: Vec::new(),
            work_limit: None,
        }
    }

    /// A learner that continues from `q` (same grid shape): no transfer episode is run, since the
    /// table already holds knowledge of this map. Returns `None` when `q` does not fit the grid.
    pub fn warm(
        grid: &'g Grid,
        start: CellId,
        goal: CellId,
        params: LearningParams,
        mut q: QTable,
    ) -> Option<Self> {
        if q.cells() != grid.len() || q.actions() != grid.connectivity().action_count() {
            return None;
        }
        if q.has_prior() {
            let env = Env::new(grid, goal, &params);
            q.rebind_prior(prior::ObstacleFreePrior::new(
                &env,
                params.gamma,
                params.r_b,
            ));
        }
        Some(Learner {
            grid,
            start,
            goal,
            params,
            q,
            warm: true,
            tail: Vec::new(),
            work_limit: None,
        })
    }

    /// [`Learner::warm`] after `change`, with the table repaired for it
    /// ([`crate::core::repair`]); `previous` is the converged path of the last plan, if any.
    /// Formula 5 is applied to the moves into the change's new obstacles first. Returns `None`
    /// when `q` does not fit the grid; the repair falls back when its work passes `budget`.
    #[allow(clippy::too_many_arguments)]
    pub fn repaired(
        grid: &'g Grid,
        start: CellId,
        goal: CellId,
        params: LearningParams,
        mut q: QTable,
        change: &MapChange,
        previous: Option<&Path>,
        budget: u64,
    ) -> Option<(Self, Repair)> {
        if q.cells() != grid.len() || q.actions() != grid.connectivity().action_count() {
            return None;
        }
        penalize_moves_into(grid, &mut q, change.new_obstacles(), params.r_b);
        let mut learner = Learner::warm(grid, start, goal, params, q)?;
        let repair = repair::repair(
            grid,
            start,
            goal,
            &learner.params,
            &mut learner.q,
            change,
            previous,
            budget,
        );
        learner.tail = repair.tail.clone();
        Some((learner, repair))
    }

    /// `path` continued along the reused tail when it ends on one of its cells before the goal.
    fn splice(&self, path: Path) -> Path {
        let cells = path.cells();
        match cells.last() {
            Some(&last) if last != self.goal => match self.tail.iter().position(|&c| c == last) {
                Some(k) => {
                    let mut all = cells.to_vec();
                    all.extend_from_slice(&self.tail[k + 1..]);
                    Path::new(all)
                }
                None => path,
            },
            _ => path,
        }
    }

    /// Bounds the cells the deep tests may test over the whole run: past it the run stops with
    /// [`StopReason::WorkBound`] (a replan that would cost more than a fresh plan).
    pub fn limit_work(&mut self, cells: u64) {
        self.work_limit = Some(cells);
    }

    /// The Q-table as learned so far.
    pub fn q_table(&self) -> &QTable {
        &self.q
    }

    /// Gives up the Q-table.
    pub fn into_q_table(self) -> QTable {
        self.q
    }

    /// Runs episodes until convergence, `max_episodes`, or the monitor stops it.
    pub fn run(&mut self, rng: &mut impl Rng, monitor: &mut dyn Monitor) -> Learning {
        let p = self.params.clone();
        let cells = self.grid.len();
        let cap = if p.max_steps_per_episode == 0 {
            20 * cells as u64
        } else {
            p.max_steps_per_episode
        };
        let env = Env::new(self.grid, self.goal, &p);
        let prior = p.value_prior == ValuePrior::ObstacleFree;
        // With the prior the obstacle-free knowledge is already laid over the whole task, so the
        // first episode's 4x4 windows (which write only untested cells) would add nothing.
        let sources = (p.method == Method::TqlRwkt && !self.warm && !prior)
            .then(|| SourceTasks::learn(&p, self.grid.connectivity(), rng).ok())
            .flatten();
        let tql = matches!(p.method, Method::Tql | Method::TqlRwkt);
        let scratch = Scratch::take(self.grid);
        let mut greedy_scratch = scratch.greedy;
        let watched = monitor.watches();
        let mut runner = EpisodeRunner {
            lookahead: match scratch.lookahead {
                _ if !(tql && p.lookahead > 0) => None,
                Some(mut la) => {
                    la.restart(p.lookahead, p.gamma, p.window_update);
                    Some(la)
                }
                None => Some(Lookahead::new(p.lookahead, p.gamma, p.window_update, cells)),
            }
            .map(|mut la| {
                la.record_tested(watched);
                la.set_budget(self.work_limit.unwrap_or(u64::MAX));
                la
            }),
            env,
            rule: TqlRule::from_params(&p),
            cap,
            sources,
            recorder: scratch.recorder,
        };
        let mut out = Learning {
            episodes: 0,
            episode_lengths: Vec::new(),
            converged_at_episode: None,
            stop: StopReason::MaxEpisodes,
            path: None,
            best_path: None,
            windows_set: 0,
            lookahead_windows: 0,
            lookahead_tested: 0,
        };
        if self.start == self.goal {
            out.stop = StopReason::Converged;
            out.converged_at_episode = Some(0);
            out.path = Some(Path::new(vec![self.start]));
            out.best_path = out.path.clone();
            return out;
        }
        let mut best: Option<Path> = None;
        let mut last_greedy: Option<Path> = None;
        let mut stable_for = 0u32;
        let mut converged_path: Option<Path> = None;
        for episode in 1..=p.max_episodes {
            if monitor.should_stop() {
                out.stop = StopReason::Cancelled;
                break;
            }
            let mut stop = || monitor.should_stop();
            let (trace, windows) =
                runner.episode(&mut self.q, &p, episode, self.start, rng, &mut stop);
            if let Some(w) = windows {
                out.windows_set = w;
            }
            out.episodes = episode;
            out.episode_lengths.push(trace.steps);
            if trace.reached {
                keep_shorter(&mut best, runner.recorder.path());
            }
            if trace.cancelled {
                let bounded = runner.lookahead.as_ref().is_some_and(|la| la.exhausted());
                out.stop = if bounded {
                    StopReason::WorkBound
                } else {
                    StopReason::Cancelled
                };
                break;
            }
            let (greedy, consistent) = match p.convergence {
                Convergence::StablePath => (
                    greedy_scratch.path(self.grid, &self.q, self.start, self.goal),
                    false,
                ),
                Convergence::BellmanResidual => {
                    let walked = trace.reached.then(|| runner.recorder.path());
                    match walked.filter(|w| is_settled(&runner.env, &self.q, w, p.gamma)) {
                        Some(w) => (Some(Path::new(w.to_vec())), true),
                        None => (
                            greedy_scratch.path(self.grid, &self.q, self.start, self.goal),
                            false,
                        ),
                    }
                }
            };
            match (&greedy, &last_greedy) {
                (Some(g), Some(l)) if g == l => stable_for += 1,
                (Some(g), _) => {
                    stable_for = 1;
                    keep_shorter(&mut best, g.cells());
                }
                (None, _) => stable_for = 0,
            }
            let report = EpisodeReport {
                episode,
                steps: trace.steps,
                reached: trace.reached,
                greedy_length: greedy.as_ref().map(Path::moves),
                stable_for,
            };
            monitor.episode_done(&report);
            if watched {
                let tested: Vec<CellId> = runner
                    .lookahead
                    .as_ref()
                    .map(|la| la.episode_tested().collect())
                    .unwrap_or_default();
                let walked = if trace.reached {
                    runner.recorder.path()
                } else {
                    &[]
                };
                monitor.episode_seen(&EpisodeView {
                    report: &report,
                    grid: self.grid,
                    q: &self.q,
                    walked,
                    tested: &tested,
                    greedy: greedy.as_ref(),
                });
            }
            last_greedy = greedy;
            let settled_at = match p.convergence {
                Convergence::StablePath => {
                    (stable_for >= p.convergence_episodes).then(|| episode + 1 - stable_for)
                }
                Convergence::BellmanResidual => consistent.then_some(episode),
            };
            if settled_at.is_some() && out.converged_at_episode.is_none() {
                out.converged_at_episode = settled_at;
                converged_path = last_greedy.clone();
                if p.stop_on_convergence {
                    break;
                }
            }
        }
        if out.converged_at_episode.is_some()
            && !matches!(out.stop, StopReason::Cancelled | StopReason::WorkBound)
        {
            out.stop = StopReason::Converged;
        }
        out.path = match (out.converged_at_episode, last_greedy) {
            // Learning that went on past convergence reports where it ended, if still valid.
            (Some(_), Some(g)) => Some(g),
            (Some(_), None) => converged_path,
            (None, _) => best.clone(),
        };
        out.best_path = best;
        if !self.tail.is_empty() {
            out.path = out.path.take().map(|p| self.splice(p));
            out.best_path = out.best_path.take().map(|p| self.splice(p));
            // The marks hold for this map only; the next replan marks its own tail.
            self.q.clear_exact();
        }
        if let Some(la) = &runner.lookahead {
            out.lookahead_windows = la.windows;
            out.lookahead_tested = la.tested;
        }
        Scratch {
            recorder: runner.recorder,
            greedy: greedy_scratch,
            lookahead: runner.lookahead,
        }
        .give_back(self.grid);
        out
    }
}

/// The per-cell scratch memory of a learning run, handed on between runs on one grid
/// ([`Grid::take_scratch`]): the arrays are stamped, so a run needs no clearing pass either.
struct Scratch {
    recorder: LoopErasedPath,
    greedy: GreedyScratch,
    lookahead: Option<Lookahead>,
}

impl Scratch {
    /// What the last run on `grid` left, or fresh memory.
    fn take(grid: &Grid) -> Self {
        // A grid's cells never change in number, and changing one drops its scratch.
        grid.take_scratch::<Scratch>().unwrap_or_else(|| Scratch {
            recorder: LoopErasedPath::new(grid.len()),
            greedy: GreedyScratch::new(grid.len()),
            lookahead: None,
        })
    }

    fn give_back(self, grid: &Grid) {
        grid.put_scratch(self);
    }
}

/// What one learning run needs for each of its episodes.
struct EpisodeRunner<'g> {
    env: Env<'g>,
    rule: TqlRule,
    cap: u64,
    /// The source tasks, when the first episode is to be a rolling-window transfer one.
    sources: Option<SourceTasks>,
    /// The deep tentative tests' windows, when `lookahead` is set.
    lookahead: Option<Lookahead>,
    recorder: LoopErasedPath,
}

impl EpisodeRunner<'_> {
    /// Runs episode `episode` (1-based) of `p.method`; also returns the windows set, for the
    /// transfer episode.
    fn episode(
        &mut self,
        q: &mut QTable,
        p: &LearningParams,
        episode: u32,
        start: CellId,
        rng: &mut impl Rng,
        stop: &mut dyn FnMut() -> bool,
    ) -> (EpisodeTrace, Option<u32>) {
        let (env, cap, rec) = (&self.env, self.cap, &mut self.recorder);
        match p.method {
            Method::QBoltzmann | Method::QEgreedy => {
                let selection = if p.method == Method::QBoltzmann {
                    Selection::Boltzmann {
                        temperature: p.temperature(episode),
                    }
                } else {
                    Selection::Egreedy {
                        greedy_probability: p.greedy_probability(episode),
                    }
                };
                let trace = qlearning::run_episode(
                    env, q, p.alpha, p.gamma, selection, start, cap, rec, rng, stop,
                );
                (trace, None)
            }
            Method::Tql | Method::TqlRwkt => {
                let rule = self.rule;
                let grid = env.grid;
                let mut windows = match (&self.sources, episode) {
                    (Some(src), 1) => Some(RollingWindows::new(
                        src,
                        grid.coord(env.goal),
                        grid.len(),
                        p.r_b,
                    )),
                    _ => None,
                };
                let trace = match (&mut windows, &mut self.lookahead) {
                    (None, None) => tql::run_episode(
                        env,
                        q,
                        rule,
                        start,
                        cap,
                        rec,
                        rng,
                        stop,
                        &mut |_: &mut QTable, _: CellId| None,
                    ),
                    (windows, lookahead) => {
                        if let Some(la) = lookahead.as_mut() {
                            la.new_episode();
                        }
                        let mut hook = |q: &mut QTable, c| {
                            if let Some(w) = windows.as_mut() {
                                w.before_step(grid, q, c);
                            }
                            lookahead.as_mut().and_then(|la| la.before_step(env, q, c))
                        };
                        tql::run_episode(env, q, rule, start, cap, rec, rng, stop, &mut hook)
                    }
                };
                if p.reverse_backups && trace.reached {
                    // Experience replay (Lin 1992): the goal's value runs back along the path.
                    for &c in rec.path().iter().rev().skip(1) {
                        rule.test_all(env, q, c);
                    }
                }
                (trace, windows.map(|w| w.windows_set))
            }
        }
    }
}

fn keep_shorter(best: &mut Option<Path>, cells: &[CellId]) {
    if best.as_ref().is_none_or(|b| cells.len() < b.cells().len()) {
        *best = Some(Path::new(cells.to_vec()));
    }
}
