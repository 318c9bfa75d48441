//! Learning parameters, with the paper's defaults, and their validation.

use serde::{Deserialize, Serialize};

/// Which learner plans.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Q-learning (formula 1) with Boltzmann (softmax) selection and a cooling temperature.
    QBoltzmann,
    /// Q-learning (formula 1) with segmented epsilon-greedy selection.
    QEgreedy,
    /// Tentative Q-learning (formulas 2-4).
    Tql,
    /// The full TQL-RWKT-RRL: rolling-window knowledge transfer in the first episode, then TQL.
    #[default]
    TqlRwkt,
}

impl Method {
    /// Every method, in the order the paper presents them.
    pub const ALL: [Method; 4] = [
        Method::QBoltzmann,
        Method::QEgreedy,
        Method::Tql,
        Method::TqlRwkt,
    ];

    /// The method's name as used on the command line and in parameters.
    pub fn name(self) -> &'static str {
        match self {
            Method::QBoltzmann => "q_boltzmann",
            Method::QEgreedy => "q_egreedy",
            Method::Tql => "tql",
            Method::TqlRwkt => "tql_rwkt",
        }
    }

    /// The method called `name`.
    pub fn from_name(name: &str) -> Result<Method, ParamError> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| ParamError::UnknownMethod(name.to_string()))
    }
}

/// What formulas 2 and 4 bootstrap from. See `learners::tql` for the discussion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Bootstrap {
    /// As printed: formula 2 uses `Q(s_t, a_ti)` itself, formula 4 the best tentative value.
    Printed,
    /// As Q-learning would: the successor state's best value `max_a Q(s_ti, a)`.
    #[default]
    Successor,
}

impl Bootstrap {
    /// The reading's parameter name.
    pub fn name(self) -> &'static str {
        match self {
            Bootstrap::Printed => "printed",
            Bootstrap::Successor => "successor",
        }
    }

    /// The reading called `name`.
    pub fn from_name(name: &str) -> Result<Bootstrap, ParamError> {
        match name {
            "printed" => Ok(Bootstrap::Printed),
            "successor" => Ok(Bootstrap::Successor),
            other => Err(ParamError::UnknownBootstrap(other.to_string())),
        }
    }
}

/// What the Q-table holds before the first episode (extension; the paper starts from zeros).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ValuePrior {
    /// All zeros, as in the paper's experiments.
    #[default]
    Zero,
    /// The obstacle-free task's values in closed form over the whole map (the 4x4 source tasks'
    /// window grown to the task), with formula 5 adding `r_b` to every blocked move. See
    /// [`crate::core::prior`].
    ObstacleFree,
}

impl ValuePrior {
    /// The prior's parameter name.
    pub fn name(self) -> &'static str {
        match self {
            ValuePrior::Zero => "zero",
            ValuePrior::ObstacleFree => "obstacle_free",
        }
    }

    /// The prior called `name`.
    pub fn from_name(name: &str) -> Result<ValuePrior, ParamError> {
        match name {
            "zero" => Ok(ValuePrior::Zero),
            "obstacle_free" => Ok(ValuePrior::ObstacleFree),
            other => Err(ParamError::UnknownName("value_prior", other.to_string())),
        }
    }
}

/// When learning counts as converged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Convergence {
    /// The greedy path is the same for `convergence_episodes` consecutive episodes.
    #[default]
    StablePath,
    /// The greedy path is valid and has zero Bellman residual along it (every move's value is
    /// its reward plus the discounted best value of the next cell). Under an optimistic table
    /// (the `obstacle_free` prior) such a path is provably optimal; see [`crate::core::episodes`].
    BellmanResidual,
}

impl Convergence {
    /// The criterion's parameter name.
    pub fn name(self) -> &'static str {
        match self {
            Convergence::StablePath => "stable_path",
            Convergence::BellmanResidual => "bellman_residual",
        }
    }

    /// The criterion called `name`.
    pub fn from_name(name: &str) -> Result<Convergence, ParamError> {
        match name {
            "stable_path" => Ok(Convergence::StablePath),
            "bellman_residual" => Ok(Convergence::BellmanResidual),
            other => Err(ParamError::UnknownName("convergence", other.to_string())),
        }
    }
}

/// How a deep test's window turns what it tested into values (see
/// [`crate::core::learners::lookahead`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WindowUpdate {
    /// LSS-LRTA*: formula 2 backed up over the window to its fixed point, in Dijkstra order.
    #[default]
    Dijkstra,
    /// Real-Time Adaptive A*: one pass leaves each tested cell a state value (gamma 1 and a
    /// prior; otherwise the Dijkstra backup runs).
    Adaptive,
}

impl WindowUpdate {
    /// The update's parameter name.
    pub fn name(self) -> &'static str {
        match self {
            WindowUpdate::Dijkstra => "dijkstra",
            WindowUpdate::Adaptive => "adaptive",
        }
    }

    /// The update called `name`.
    pub fn from_name(name: &str) -> Result<WindowUpdate, ParamError> {
        match name {
            "dijkstra" => Ok(WindowUpdate::Dijkstra),
            "adaptive" => Ok(WindowUpdate::Adaptive),
            other => Err(ParamError::UnknownName("window_update", other.to_string())),
        }
    }
}

/// One stage of the segmented epsilon-greedy schedule.
///
/// The paper's convention is inverted: epsilon is the probability of the *greedy* action,
/// and it is raised in stages as learning goes on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EgreedyStage {
    /// First episode (1-based) of the stage.
    pub from_episode: u32,
    /// Probability of taking the greedy action in this stage.
    pub greedy_probability: f64,
}

/// Everything the learners need besides the grid and the query.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningParams {
    /// Which learner.
    pub method: Method,
    /// Learning rate, in (0, 1].
    pub alpha: f64,
    /// Discount factor, in [0, 1] (1: undiscounted, the episode ends at the goal).
    pub gamma: f64,
    /// Reward for a move into an obstacle (the robot stays).
    pub reward_obstacle: f64,
    /// Reward for a move off the map (the robot stays).
    pub reward_edge: f64,
    /// Reward for reaching the goal.
    pub reward_goal: f64,
    /// Reward for any other move.
    pub reward_step: f64,
    /// Formula 5: added to transferred Q-values of moves into obstacles.
    pub r_b: f64,
    /// Side of the rolling window and of the source tasks, in cells (the paper: 4).
    pub window: u32,
    /// Episodes of TQL used to learn each obstacle-free source task.
    pub source_episodes: u32,
    /// Reading of formulas 2 and 4.
    pub tql_bootstrap: Bootstrap,
    /// Most episodes to learn for.
    pub max_episodes: u32,
    /// Most moves in one episode; 0 picks `20 * cells`.
    pub max_steps_per_episode: u64,
    /// Converged when the greedy path stays the same this many consecutive episodes.
    pub convergence_episodes: u32,
    /// Whether learning ends at convergence; experiments turn this off to record whole curves.
    pub stop_on_convergence: bool,
    /// Boltzmann temperature in the first episode.
    pub boltzmann_temperature: f64,
    /// Factor applied to the temperature after each episode.
    pub boltzmann_decay: f64,
    /// Lowest temperature.
    pub boltzmann_min_temperature: f64,
    /// Segmented epsilon-greedy schedule, ordered by `from_episode`, the first from episode 1.
    pub egreedy_stages: Vec<EgreedyStage>,
    /// Extension: the Q-table's starting values (TQL methods).
    pub value_prior: ValuePrior,
    /// Extension: deep tentative tests. 0 is the paper's one-step test; `n > 0` tests moves
    /// best-first over up to `n` cells around the robot and backs formula 2 up over them to its
    /// fixed point before the robot moves (see [`crate::core::learners::lookahead`]).
    pub lookahead: u32,
    /// Extension: how a deep test's window becomes values.
    pub window_update: WindowUpdate,
    /// Extension: after an episode reaches the goal, test every move of each cell of its
    /// loop-erased path again with formula 2, from the goal back to the start.
    pub reverse_backups: bool,
    /// Extension: when learning counts as converged.
    pub convergence: Convergence,
    /// Whether TQL breaks exact ties at random (the paper's reading) or by the lowest action, so
    /// that the robot walks the path the greedy read-out (and the convergence test) looks at.
    pub random_ties: bool,
    /// Extension (tables with a prior): formula 2's successor value `max_a Q(s', a)`, for a
    /// row never written, is read as the value that row is computed from (a search's state
    /// value, else the prior's `V0`) instead of computing the row from `s'`'s own successors.
    /// One read instead of eight for each tested move (see [`crate::core::learners::tql`]).
    pub bootstrap_state_values: bool,
    /// Extension: a start (or goal) in the inscribed band (blocked only by the robot's
    /// footprint, [`crate::core::escape`]) plans out of it by the cheapest way to the first free
    /// cell instead of failing START_OCCUPIED (GOAL_OCCUPIED).
    pub escape_inscribed: bool,
    /// Extension: a replan after a map change repairs the kept table (lifts values where costs
    /// fell) and reuses the kept path's unchanged tail ([`crate::core::repair`]).
    pub replan_repair: bool,
    /// Extension: a replan whose change touches more than this share of the map's cells starts
    /// afresh instead, in [0, 1].
    pub replan_fallback_share: f64,
    /// Extension: a replan after costs fell (obstacles removed, people walked on) repairs the
    /// kept table too; off, it starts afresh.
    pub replan_repair_lowered: bool,
    /// Extension: after costs fell, raise exactly the kept values the change makes too low
    /// ([`crate::core::relax`], LPA*'s over-consistent states); off, lift every kept value to a
    /// bound through the lowered cells' boxes (the earlier repair).
    pub replan_propagate_lowered: bool,
    /// Extension: a replan's work (values repaired and cells tested) may reach this many times
    /// what a fresh plan from the robot's cell is estimated to test; past it the replan plans
    /// afresh (`fell_back`). 0 sets no bound.
    pub replan_work_bound: f64,
    /// Extension: when the kept path from the robot's cell costs what the replan found (to
    /// 1e-6 relative), the replan returns the kept path, so equally cheap paths never flip.
    pub replan_keep_path: bool,
    /// Extension (with a work bound of at least 256 cells): on a costmap, a replan whose
    /// search before the kept path's unchanged tail would cover most of the way left plans
    /// afresh at once.
    pub replan_predict_fallback: bool,
    /// Extension (with a work bound): after a repair that fell back, the next 1, 3, 7 or 15
    /// replans to the goal (doubling with each failure in a row) plan afresh without trying.
    pub replan_backoff: bool,
    /// Extension: a replan repairs a goal-rooted value layer kept beside the Q-table (D* Lite,
    /// [`crate::core::goal_values`]) instead of searching the kept table again: costs that rose
    /// and fell in one update are repaired in one pass, only where they reach the robot's way.
    pub replan_goal_values: bool,
    /// Extension (with `replan_goal_values`): the value layer's queue breaks ties of its first
    /// key toward the deepest cell (the largest value, nearest the robot) once the cells whose
    /// value must rise are out, as the reference A* breaks its ties; off, D* Lite's
    /// smallest-value-first ([`crate::core::goal_values::ValueTies`]).
    pub replan_deepest_ties: bool,
    /// Extension (with `replan_goal_values`): a completed layer keeps floor values, each
    /// cell's lowest state since the layer was built and the exact cost to the goal over those
    /// states, a lower bound that costs rising leave as it is; a replan is then an A* from the
    /// robot guided by it, stopping where the floor is the truth
    /// (`crate::core::goal_values`'s `floor` module). Off: D* Lite's exact values.
    pub replan_floor_values: bool,
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            method: Method::TqlRwkt,
            alpha: 0.5,
            gamma: 0.8,
            reward_obstacle: -300.0,
            reward_edge: -300.0,
            reward_goal: 100.0,
            reward_step: -1.0,
            r_b: -300.0,
            window: 4,
            source_episodes: 50,
            tql_bootstrap: Bootstrap::Successor,
            max_episodes: 400,
            max_steps_per_episode: 0,
            convergence_episodes: 3,
            stop_on_convergence: true,
            boltzmann_temperature: 10.0,
            boltzmann_decay: 0.98,
            boltzmann_min_temperature: 0.1,
            egreedy_stages: vec![
                EgreedyStage {
                    from_episode: 1,
                    greedy_probability: 0.6,
                },
                EgreedyStage {
                    from_episode: 100,
                    greedy_probability: 0.8,
                },
                EgreedyStage {
                    from_episode: 200,
                    greedy_probability: 0.95,
                },
            ],
            value_prior: ValuePrior::Zero,
            lookahead: 0,
            window_update: WindowUpdate::Dijkstra,
            reverse_backups: false,
            convergence: Convergence::StablePath,
            random_ties: true,
            bootstrap_state_values: false,
            escape_inscribed: false,
            replan_repair: false,
            replan_fallback_share: DEFAULT_FALLBACK_SHARE,
            replan_repair_lowered: false,
            replan_propagate_lowered: false,
            replan_work_bound: 0.0,
            replan_keep_path: false,
            replan_predict_fallback: false,
            replan_backoff: false,
            replan_goal_values: false,
            replan_deepest_ties: false,
            replan_floor_values: false,
        }
    }
}

impl LearningParams {
    /// The paper's settings exactly (section 5): alpha 0.5, gamma 0.8, zero table, one-step
    /// tests, convergence on a stable path. `config/paper.yaml` holds the same values.
    pub fn paper() -> Self {
        LearningParams::default()
    }

    /// The scaled profile, chosen by measurement (README, "Scaling to robot maps"): undiscounted
    /// values (gamma 1), the obstacle-free prior with formula 5, deep tentative tests whose
    /// windows may grow to the goal ([`SCALED_LOOKAHEAD`] cells) with the adaptive update,
    /// convergence on the Bellman residual along the walked path. The rest is the paper's: alpha
    /// 0.5 and random tie-breaking measured the same as alpha 1 and lowest-index ties, since deep
    /// tests write formula 2's fixed point, which no alpha changes.
    pub fn scaled() -> Self {
        LearningParams {
            gamma: 1.0,
            value_prior: ValuePrior::ObstacleFree,
            lookahead: SCALED_LOOKAHEAD,
            window_update: WindowUpdate::Adaptive,
            reverse_backups: false,
            convergence: Convergence::BellmanResidual,
            replan_repair: true,
            replan_repair_lowered: true,
            // Off: tests/replan_repair.rs found chains of mixed updates where the propagation
            // (and its deferred raises) let a replan cost more than the optimum.
            replan_propagate_lowered: false,
            replan_work_bound: DEFAULT_WORK_BOUND,
            replan_keep_path: true,
            replan_predict_fallback: true,
            replan_backoff: true,
            replan_goal_values: true,
            replan_deepest_ties: true,
            replan_floor_values: true,
            escape_inscribed: true,
            bootstrap_state_values: true,
            ..LearningParams::default()
        }
    }
}

/// The scaled profile's `replan_work_bound`, chosen by measurement (README "Replanning").
pub const DEFAULT_WORK_BOUND: f64 = 1.0;

/// The share of changed cells past which a replan starts afresh (`replan_fallback_share`).
pub const DEFAULT_FALLBACK_SHARE: f64 = 0.05;

/// The scaled profile's `lookahead`: as many cells as the largest map the node accepts by
/// default, so a window grows until it reaches the goal.
pub const SCALED_LOOKAHEAD: u32 = 25_000_000;

/// Why a set of learning parameters was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A number that must be finite is NaN or infinite.
    #[error("{0} must be a finite number")]
    NotFinite(&'static str),
    /// `alpha` outside (0, 1].
    #[error("alpha must be in (0, 1], got {0}")]
    Alpha(f64),
    /// `gamma` outside [0, 1].
    #[error("gamma must be in [0, 1], got {0}")]
    Gamma(f64),
    /// `window` below 2.
    #[error("window must be at least 2 cells, got {0}")]
    Window(u32),
    /// A count that must be positive is zero.
    #[error("{0} must be at least 1")]
    Zero(&'static str),
    /// A Boltzmann temperature setting out of range.
    #[error("boltzmann temperatures must be > 0 and the decay in (0, 1]: {0}")]
    Temperature(String),
    /// The epsilon-greedy schedule is malformed.
    #[error("egreedy_stages: {0}")]
    Egreedy(String),
    /// No learner has this name.
    #[error("unknown method '{0}' (expected one of q_boltzmann, q_egreedy, tql, tql_rwkt)")]
    UnknownMethod(String),
    /// No reading of formula 2 has this name.
    #[error("unknown tql_bootstrap '{0}' (expected printed or successor)")]
    UnknownBootstrap(String),
    /// A named choice (`value_prior`, `convergence`) got a name it does not know.
    #[error("unknown {0} '{1}'")]
    UnknownName(&'static str, String),
    /// `replan_work_bound` negative or not finite.
    #[error("replan_work_bound must be a finite number >= 0, got {0}")]
    WorkBound(f64),
    /// `replan_fallback_share` outside [0, 1].
    #[error("replan_fallback_share must be in [0, 1], got {0}")]
    FallbackShare(f64),
}

impl LearningParams {
    /// Checks every field; the learners assume a validated set.
    pub fn validate(&self) -> Result<(), ParamError> {
        let finite = [
            ("alpha", self.alpha),
            ("gamma", self.gamma),
            ("reward_obstacle", self.reward_obstacle),
            ("reward_edge", self.reward_edge),
            ("reward_goal", self.reward_goal),
            ("reward_step", self.reward_step),
            ("r_b", self.r_b),
            ("boltzmann_temperature", self.boltzmann_temperature),
            ("boltzmann_decay", self.boltzmann_decay),
            ("boltzmann_min_temperature", self.boltzmann_min_temperature),
        ];
        if let Some((name, _)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(ParamError::NotFinite(name));
        }
        if !(self.replan_work_bound.is_finite() && self.replan_work_bound >= 0.0) {
            return Err(ParamError::WorkBound(self.replan_work_bound));
        }
        if !(0.0..=1.0).contains(&self.replan_fallback_share) {
            return Err(ParamError::FallbackShare(self.replan_fallback_share));
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(ParamError::Alpha(self.alpha));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(ParamError::Gamma(self.gamma));
        }
        if self.window < 2 {
            return Err(ParamError::Window(self.window));
        }
        for (name, v) in [
            ("max_episodes", self.max_episodes),
            ("convergence_episodes", self.convergence_episodes),
            ("source_episodes", self.source_episodes),
        ] {
            if v == 0 {
                return Err(ParamError::Zero(name));
            }
        }
        if self.boltzmann_temperature <= 0.0
            || self.boltzmann_min_temperature <= 0.0
            || !(self.boltzmann_decay > 0.0 && self.boltzmann_decay <= 1.0)
        {
            return Err(ParamError::Temperature(format!(
                "temperature {}, min {}, decay {}",
                self.boltzmann_temperature, self.boltzmann_min_temperature, self.boltzmann_decay
            )));
        }
        self.validate_egreedy()
    }

    fn validate_egreedy(&self) -> Result<(), ParamError> {
        let stages = &self.egreedy_stages;
        match stages.first() {
            None => return Err(ParamError::Egreedy("needs at least one stage".into())),
            Some(s) if s.from_episode != 1 => {
                return Err(ParamError::Egreedy(
                    "the first stage must start at episode 1".into(),
                ))
            }
            Some(_) => {}
        }
        if stages
            .windows(2)
            .any(|w| w[1].from_episode <= w[0].from_episode)
        {
            return Err(ParamError::Egreedy(
                "stages must be in increasing from_episode order".into(),
            ));
        }
        if let Some(s) = stages
            .iter()
            .find(|s| !(0.0..=1.0).contains(&s.greedy_probability))
        {
            return Err(ParamError::Egreedy(format!(
                "greedy_probability must be in [0, 1], got {}",
                s.greedy_probability
            )));
        }
        Ok(())
    }

    /// Probability of the greedy action in `episode` (1-based) under the segmented schedule.
    pub fn greedy_probability(&self, episode: u32) -> f64 {
        self.egreedy_stages
            .iter()
            .rev()
            .find(|s| s.from_episode <= episode)
            .map_or(0.0, |s| s.greedy_probability)
    }

    /// Boltzmann temperature in `episode` (1-based).
    pub fn temperature(&self, episode: u32) -> f64 {
        let t = self.boltzmann_temperature * self.boltzmann_decay.powi(episode as i32 - 1);
        t.max(self.boltzmann_min_temperature)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_are_valid() {
        let p = LearningParams::default();
        p.validate().unwrap();
        assert_eq!((p.alpha, p.gamma, p.r_b, p.window), (0.5, 0.8, -300.0, 4));
    }

    #[test]
    fn out_of_range_values_are_rejected_with_the_field_named() {
        let bad = |f: fn(&mut LearningParams)| {
            let mut p = LearningParams::default();
            f(&mut p);
            p.validate().unwrap_err()
        };
        assert_eq!(bad(|p| p.alpha = 0.0), ParamError::Alpha(0.0));
        assert_eq!(bad(|p| p.gamma = 1.5), ParamError::Gamma(1.5));
        assert_eq!(bad(|p| p.alpha = f64::NAN), ParamError::NotFinite("alpha"));
        assert_eq!(bad(|p| p.window = 0), ParamError::Window(0));
        assert_eq!(
            bad(|p| p.max_episodes = 0),
            ParamError::Zero("max_episodes")
        );
        assert!(matches!(
            bad(|p| p.egreedy_stages[1].greedy_probability = 1.5),
            ParamError::Egreedy(_)
        ));
    }

    #[test]
    fn egreedy_schedule_is_segmented_and_rising() {
        let p = LearningParams::default();
        assert_eq!(p.greedy_probability(1), 0.6);
        assert_eq!(p.greedy_probability(150), 0.8);
        assert_eq!(p.greedy_probability(400), 0.95);
    }
}
