//! Every tunable of the planner by name: the single place that maps parameter names to the core's
//! parameter structs. The CLI's `--config` files and the node's ROS parameters both go through it.

use crate::core::actions::Connectivity;
use crate::core::grid::GridParams;
use crate::core::params::{
    Bootstrap, Convergence, EgreedyStage, LearningParams, Method, ValuePrior, WindowUpdate,
};
use crate::core::smooth::Smoother;
use serde_yaml::Value;

/// A parameter value, typed as ROS 2 parameters are.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// `bool`.
    Bool(bool),
    /// `integer` (i64).
    Integer(i64),
    /// `double`.
    Double(f64),
    /// `string`.
    String(String),
}

/// The type a parameter is declared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    /// `bool`.
    Bool,
    /// `integer`.
    Integer,
    /// `double` (integers are accepted and widened).
    Double,
    /// `string`.
    String,
}

/// Why a setting was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// No parameter has this name.
    #[error("unknown parameter '{0}'")]
    UnknownName(String),
    /// The value has the wrong type.
    #[error("parameter '{name}' must be of type {expected:?}")]
    WrongType {
        /// The parameter.
        name: String,
        /// Its declared type.
        expected: ParamType,
    },
    /// The value is out of range or inconsistent with the others.
    #[error("parameter '{name}': {reason}")]
    Invalid {
        /// The parameter.
        name: String,
        /// Why.
        reason: String,
    },
    /// A parameters file could not be read.
    #[error("parameters file: {0}")]
    File(String),
}

/// The planner's settings: learning and grid parameters, how the path is smoothed for output,
/// plus the run's budget and seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Learner parameters.
    pub learning: LearningParams,
    /// How the map becomes a grid.
    pub grid: GridParams,
    /// How the grid path becomes the points handed on (the node's `plan`, `plan`'s output);
    /// costs and lengths reported stay the grid path's.
    pub smoother: Smoother,
    /// Wall-time budget for one plan in seconds; 0 means none.
    pub time_budget_s: f64,
    /// Seed of the learner's random numbers.
    pub seed: u64,
    /// Bytes of goals' learned values kept for later requests to the same goals
    /// ([`crate::core::value_cache`]); the last goal planned is kept whatever its size.
    pub value_cache_bytes: u64,
    /// At most this many goals kept ([`crate::core::value_cache`]), the least recently used
    /// dropped first; 1 keeps the last goal planned alone.
    pub value_cache_goals: u64,
    /// Between requests, each cached goal's values are computed for every cell (a search from
    /// the goal over the whole map), so that a later request from any start reads its path out.
    pub value_cache_complete: bool,
    /// Floor layers (`replan_floor_values`) are built on the lowest state each cell has had
    /// since the map came, not on the map of the moment ([`crate::core::value_cache`]'s floor
    /// map): people standing where a goal's layer is built leave no floor to lower.
    pub value_cache_floor_map: bool,
    /// Each map change is taken into the cached goals it can be when it comes (formula 5 on
    /// their tables, their floor layers' intake), not recorded for the next request to each:
    /// a request then pays no net change since its goal was last asked.
    pub value_cache_take_in: bool,
}

impl Settings {
    /// The paper's settings: its learner ([`LearningParams::paper`]) on its grid
    /// ([`GridParams::default`]: 4-connected unit moves, no costs), as `config/paper.yaml` has.
    pub fn paper() -> Self {
        Settings {
            learning: LearningParams::paper(),
            grid: GridParams::default(),
            // The paper keeps the current task's table only.
            value_cache_bytes: 0,
            value_cache_complete: false,
            ..Settings::default()
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            learning: LearningParams::scaled(),
            grid: GridParams::robot(),
            smoother: Smoother::Smac,
            time_budget_s: 0.0,
            seed: 1,
            value_cache_bytes: crate::core::value_cache::DEFAULT_BYTES as u64,
            value_cache_goals: crate::core::value_cache::DEFAULT_GOALS as u64,
            value_cache_complete: true,
            value_cache_floor_map: true,
            value_cache_take_in: true,
        }
    }
}

/// Names and types of every setting, in declaration order.
pub const PARAMETERS: &[(&str, ParamType)] = &[
    ("method", ParamType::String),
    ("alpha", ParamType::Double),
    ("gamma", ParamType::Double),
    ("reward_obstacle", ParamType::Double),
    ("reward_edge", ParamType::Double),
    ("reward_goal", ParamType::Double),
    ("reward_step", ParamType::Double),
    ("r_b", ParamType::Double),
    ("window", ParamType::Integer),
    ("source_episodes", ParamType::Integer),
    ("tql_bootstrap", ParamType::String),
    ("max_episodes", ParamType::Integer),
    ("max_steps_per_episode", ParamType::Integer),
    ("convergence_episodes", ParamType::Integer),
    ("stop_on_convergence", ParamType::Bool),
    ("boltzmann_temperature", ParamType::Double),
    ("boltzmann_decay", ParamType::Double),
    ("boltzmann_min_temperature", ParamType::Double),
    ("egreedy_stages", ParamType::String),
    ("value_prior", ParamType::String),
    ("lookahead", ParamType::Integer),
    ("window_update", ParamType::String),
    ("reverse_backups", ParamType::Bool),
    ("convergence", ParamType::String),
    ("random_ties", ParamType::Bool),
    ("bootstrap_state_values", ParamType::Bool),
    ("escape_inscribed", ParamType::Bool),
    ("replan_repair", ParamType::Bool),
    ("replan_fallback_share", ParamType::Double),
    ("replan_repair_lowered", ParamType::Bool),
    ("replan_propagate_lowered", ParamType::Bool),
    ("replan_work_bound", ParamType::Double),
    ("replan_keep_path", ParamType::Bool),
    ("replan_predict_fallback", ParamType::Bool),
    ("replan_backoff", ParamType::Bool),
    ("replan_goal_values", ParamType::Bool),
    ("replan_deepest_ties", ParamType::Bool),
    ("replan_floor_values", ParamType::Bool),
    ("occupied_threshold", ParamType::Integer),
    ("allow_unknown", ParamType::Bool),
    ("robot_radius_cells", ParamType::Integer),
    ("connectivity", ParamType::Integer),
    ("cost_travel_multiplier", ParamType::Double),
    ("smoother", ParamType::String),
    ("time_budget_s", ParamType::Double),
    ("seed", ParamType::Integer),
    ("value_cache_bytes", ParamType::Integer),
    ("value_cache_goals", ParamType::Integer),
    ("value_cache_complete", ParamType::Bool),
    ("value_cache_floor_map", ParamType::Bool),
    ("value_cache_take_in", ParamType::Bool),
];

impl Settings {
    /// The current value of setting `name`.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        let l = &self.learning;
        let g = &self.grid;
        use ParamValue::*;
        Some(match name {
            "method" => String(l.method.name().into()),
            "alpha" => Double(l.alpha),
            "gamma" => Double(l.gamma),
            "reward_obstacle" => Double(l.reward_obstacle),
            "reward_edge" => Double(l.reward_edge),
            "reward_goal" => Double(l.reward_goal),
            "reward_step" => Double(l.reward_step),
            "r_b" => Double(l.r_b),
            "window" => Integer(l.window.into()),
            "source_episodes" => Integer(l.source_episodes.into()),
            "tql_bootstrap" => String(l.tql_bootstrap.name().into()),
            "max_episodes" => Integer(l.max_episodes.into()),
            "max_steps_per_episode" => Integer(l.max_steps_per_episode as i64),
            "convergence_episodes" => Integer(l.convergence_episodes.into()),
            "stop_on_convergence" => Bool(l.stop_on_convergence),
            "boltzmann_temperature" => Double(l.boltzmann_temperature),
            "boltzmann_decay" => Double(l.boltzmann_decay),
            "boltzmann_min_temperature" => Double(l.boltzmann_min_temperature),
            "egreedy_stages" => String(format_stages(&l.egreedy_stages)),
            "value_prior" => String(l.value_prior.name().into()),
            "lookahead" => Integer(l.lookahead.into()),
            "window_update" => String(l.window_update.name().into()),
            "reverse_backups" => Bool(l.reverse_backups),
            "convergence" => String(l.convergence.name().into()),
            "random_ties" => Bool(l.random_ties),
            "bootstrap_state_values" => Bool(l.bootstrap_state_values),
            "escape_inscribed" => Bool(l.escape_inscribed),
            "replan_repair" => Bool(l.replan_repair),
            "replan_fallback_share" => Double(l.replan_fallback_share),
            "replan_repair_lowered" => Bool(l.replan_repair_lowered),
            "replan_propagate_lowered" => Bool(l.replan_propagate_lowered),
            "replan_work_bound" => Double(l.replan_work_bound),
            "replan_keep_path" => Bool(l.replan_keep_path),
            "replan_predict_fallback" => Bool(l.replan_predict_fallback),
            "replan_backoff" => Bool(l.replan_backoff),
            "replan_goal_values" => Bool(l.replan_goal_values),
            "replan_deepest_ties" => Bool(l.replan_deepest_ties),
            "replan_floor_values" => Bool(l.replan_floor_values),
            "occupied_threshold" => Integer(g.occupied_threshold.into()),
            "allow_unknown" => Bool(g.allow_unknown),
            "robot_radius_cells" => Integer(g.robot_radius_cells.into()),
            "connectivity" => Integer(u8::from(g.connectivity).into()),
            "cost_travel_multiplier" => Double(g.cost_travel_multiplier),
            "smoother" => String(self.smoother.name().into()),
            "time_budget_s" => Double(self.time_budget_s),
            "seed" => Integer(self.seed as i64),
            "value_cache_bytes" => Integer(self.value_cache_bytes.min(i64::MAX as u64) as i64),
            "value_cache_goals" => Integer(self.value_cache_goals.min(i64::MAX as u64) as i64),
            "value_cache_complete" => Bool(self.value_cache_complete),
            "value_cache_floor_map" => Bool(self.value_cache_floor_map),
            "value_cache_take_in" => Bool(self.value_cache_take_in),
            _ => return None,
        })
    }

    /// Sets `name` to `value` if the result is valid as a whole; otherwise nothing changes.
    pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), SettingsError> {
        let mut next = self.clone();
        next.assign(name, value)?;
        next.validate().map_err(|reason| SettingsError::Invalid {
            name: name.to_string(),
            reason,
        })?;
        *self = next;
        Ok(())
    }

    /// Checks the whole set, as the learners and the grid builder would.
    pub fn validate(&self) -> Result<(), String> {
        self.learning.validate().map_err(|e| e.to_string())?;
        if !(1..=100).contains(&self.grid.occupied_threshold) {
            return Err(format!(
                "occupied_threshold must be in 1..=100, got {}",
                self.grid.occupied_threshold
            ));
        }
        let m = self.grid.cost_travel_multiplier;
        if !(m.is_finite() && m >= 0.0) {
            return Err(format!(
                "cost_travel_multiplier must be a finite number >= 0, got {m}"
            ));
        }
        if !(self.time_budget_s.is_finite() && self.time_budget_s >= 0.0) {
            return Err(format!(
                "time_budget_s must be a finite number >= 0, got {}",
                self.time_budget_s
            ));
        }
        Ok(())
    }

    fn assign(&mut self, name: &str, value: &ParamValue) -> Result<(), SettingsError> {
        let ty = PARAMETERS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| SettingsError::UnknownName(name.to_string()))?;
        let wrong = || SettingsError::WrongType {
            name: name.to_string(),
            expected: ty,
        };
        let invalid = |reason: String| SettingsError::Invalid {
            name: name.to_string(),
            reason,
        };
        let double = || match value {
            ParamValue::Double(d) => Ok(*d),
            ParamValue::Integer(i) => Ok(*i as f64),
            _ => Err(wrong()),
        };
        let int = |lo: i64, hi: i64| match value {
            ParamValue::Integer(i) if (lo..=hi).contains(i) => Ok(*i),
            ParamValue::Integer(i) => Err(invalid(format!("must be in {lo}..={hi}, got {i}"))),
            _ => Err(wrong()),
        };
        let string = || match value {
            ParamValue::String(s) => Ok(s.as_str()),
            _ => Err(wrong()),
        };
        let boolean = || match value {
            ParamValue::Bool(b) => Ok(*b),
            _ => Err(wrong()),
        };
        let u32_max = u32::MAX as i64;
        let l = &mut self.learning;
        let g = &mut self.grid;
        match name {
            "method" => {
                l.method = Method::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "alpha" => l.alpha = double()?,
            "gamma" => l.gamma = double()?,
            "reward_obstacle" => l.reward_obstacle = double()?,
            "reward_edge" => l.reward_edge = double()?,
            "reward_goal" => l.reward_goal = double()?,
            "reward_step" => l.reward_step = double()?,
            "r_b" => l.r_b = double()?,
            "window" => l.window = int(0, 64)? as u32,
            "source_episodes" => l.source_episodes = int(0, u32_max)? as u32,
            "tql_bootstrap" => {
                l.tql_bootstrap =
                    Bootstrap::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "max_episodes" => l.max_episodes = int(0, u32_max)? as u32,
            "max_steps_per_episode" => l.max_steps_per_episode = int(0, i64::MAX)? as u64,
            "convergence_episodes" => l.convergence_episodes = int(0, u32_max)? as u32,
            "boltzmann_temperature" => l.boltzmann_temperature = double()?,
            "boltzmann_decay" => l.boltzmann_decay = double()?,
            "boltzmann_min_temperature" => l.boltzmann_min_temperature = double()?,
            "egreedy_stages" => l.egreedy_stages = parse_stages(string()?).map_err(invalid)?,
            "value_prior" => {
                l.value_prior =
                    ValuePrior::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "lookahead" => l.lookahead = int(0, u32_max)? as u32,
            "window_update" => {
                l.window_update =
                    WindowUpdate::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "reverse_backups" => l.reverse_backups = boolean()?,
            "random_ties" => l.random_ties = boolean()?,
            "bootstrap_state_values" => l.bootstrap_state_values = boolean()?,
            "escape_inscribed" => l.escape_inscribed = boolean()?,
            "replan_repair" => l.replan_repair = boolean()?,
            "replan_fallback_share" => l.replan_fallback_share = double()?,
            "replan_repair_lowered" => l.replan_repair_lowered = boolean()?,
            "replan_propagate_lowered" => l.replan_propagate_lowered = boolean()?,
            "replan_work_bound" => l.replan_work_bound = double()?,
            "replan_keep_path" => l.replan_keep_path = boolean()?,
            "replan_predict_fallback" => l.replan_predict_fallback = boolean()?,
            "replan_backoff" => l.replan_backoff = boolean()?,
            "replan_goal_values" => l.replan_goal_values = boolean()?,
            "replan_deepest_ties" => l.replan_deepest_ties = boolean()?,
            "replan_floor_values" => l.replan_floor_values = boolean()?,
            "convergence" => {
                l.convergence =
                    Convergence::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "occupied_threshold" => g.occupied_threshold = int(1, 100)? as i16,
            "allow_unknown" => g.allow_unknown = boolean()?,
            "stop_on_convergence" => l.stop_on_convergence = boolean()?,
            "robot_radius_cells" => g.robot_radius_cells = int(0, 1000)? as u32,
            "connectivity" => {
                g.connectivity = Connectivity::try_from(int(0, 255)? as u8).map_err(invalid)?
            }
            "cost_travel_multiplier" => g.cost_travel_multiplier = double()?,
            "smoother" => {
                self.smoother =
                    Smoother::from_name(string()?).map_err(|e| invalid(e.to_string()))?
            }
            "time_budget_s" => self.time_budget_s = double()?,
            "seed" => self.seed = int(0, i64::MAX)? as u64,
            "value_cache_bytes" => self.value_cache_bytes = int(0, i64::MAX)? as u64,
            "value_cache_goals" => self.value_cache_goals = int(1, i64::MAX)? as u64,
            "value_cache_complete" => self.value_cache_complete = boolean()?,
            "value_cache_floor_map" => self.value_cache_floor_map = boolean()?,
            "value_cache_take_in" => self.value_cache_take_in = boolean()?,
            _ => return Err(SettingsError::UnknownName(name.to_string())),
        }
        Ok(())
    }

    /// Applies a YAML parameters file (see [`params_file_entries`]); names that are not settings
    /// (a node's own parameters) are skipped.
    pub fn apply_params_file(&mut self, text: &str, node_name: &str) -> Result<(), SettingsError> {
        for (name, value) in params_file_entries(text, node_name)? {
            if PARAMETERS.iter().any(|(n, _)| *n == name) {
                self.set(&name, &value)?;
            }
        }
        Ok(())
    }
}

/// A value in a parameters file: a scalar, or a list of scalars (`planner_plugins: ["GridBased"]`).
#[derive(Clone, Debug, PartialEq)]
pub enum FileValue {
    /// One value.
    Scalar(ParamValue),
    /// A sequence of values.
    List(Vec<ParamValue>),
}

/// The `(name, value)` pairs of a parameters file that apply to `node_name`: a ROS 2 params file
/// (`/**`, `node_name` or `/node_name` sections, each with `ros__parameters`, in that order) or a
/// plain mapping of names to values. Lists are refused: these are the settings' files.
pub fn params_file_entries(
    text: &str,
    node_name: &str,
) -> Result<Vec<(String, ParamValue)>, SettingsError> {
    params_file_values(text, node_name)?
        .into_iter()
        .map(|(name, v)| match v {
            FileValue::Scalar(v) => Ok((name, v)),
            FileValue::List(_) => Err(SettingsError::File(format!(
                "parameter '{name}' is a list; no setting takes one"
            ))),
        })
        .collect()
}

/// As [`params_file_entries`], with lists kept and nested mappings flattened into dotted names
/// as rcl does (`GridBased: {tolerance: 0.5}` is `GridBased.tolerance`).
pub fn params_file_values(
    text: &str,
    node_name: &str,
) -> Result<Vec<(String, FileValue)>, SettingsError> {
    let doc: Value = serde_yaml::from_str(text).map_err(|e| SettingsError::File(e.to_string()))?;
    let Some(map) = doc.as_mapping() else {
        return Err(SettingsError::File("the file is not a mapping".into()));
    };
    let is_ros_file = map.values().any(|v| v.get("ros__parameters").is_some());
    let sections: Vec<&Value> = if is_ros_file {
        ["/**", node_name, &format!("/{node_name}")]
            .iter()
            .filter_map(|k| map.get(*k))
            .filter_map(|section| section.get("ros__parameters"))
            .collect()
    } else {
        vec![&doc]
    };
    let mut out = Vec::new();
    for section in sections {
        if !section.is_mapping() {
            return Err(SettingsError::File(
                "ros__parameters is not a mapping".into(),
            ));
        }
        flatten("", section, &mut out)?;
    }
    Ok(out)
}

fn flatten(
    prefix: &str,
    v: &Value,
    out: &mut Vec<(String, FileValue)>,
) -> Result<(), SettingsError> {
    let Some(params) = v.as_mapping() else {
        return Ok(());
    };
    for (k, v) in params {
        let key = k
            .as_str()
            .ok_or_else(|| SettingsError::File(format!("parameter name {k:?} is not a string")))?;
        let name = if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        };
        let bad =
            || SettingsError::File(format!("parameter '{name}' has an unsupported value {v:?}"));
        match v {
            Value::Mapping(_) => flatten(&name, v, out)?,
            Value::Sequence(items) => {
                let list = items.iter().map(yaml_value).collect::<Option<Vec<_>>>();
                out.push((name.clone(), FileValue::List(list.ok_or_else(bad)?)));
            }
            _ => {
                let value = yaml_value(v).ok_or_else(bad)?;
                out.push((name, FileValue::Scalar(value)));
            }
        }
    }
    Ok(())
}

/// A YAML scalar as a parameter value.
pub fn yaml_value(v: &Value) -> Option<ParamValue> {
    match v {
        Value::Bool(b) => Some(ParamValue::Bool(*b)),
        Value::Number(n) if n.is_i64() => n.as_i64().map(ParamValue::Integer),
        Value::Number(n) => n.as_f64().map(ParamValue::Double),
        Value::String(s) => Some(ParamValue::String(s.clone())),
        _ => None,
    }
}

/// Formats stages as `episode:probability,...`.
pub fn format_stages(stages: &[EgreedyStage]) -> String {
    stages
        .iter()
        .map(|s| format!("{}:{}", s.from_episode, s.greedy_probability))
        .collect::<Vec<_>>()
        .join(",")
}

/// Parses `episode:probability,...` (e.g. `1:0.6,100:0.8,200:0.95`).
pub fn parse_stages(text: &str) -> Result<Vec<EgreedyStage>, String> {
    text.split(',')
        .map(|part| {
            let (e, p) = part
                .trim()
                .split_once(':')
                .ok_or_else(|| format!("stage '{part}' is not episode:probability"))?;
            Ok(EgreedyStage {
                from_episode: e
                    .trim()
                    .parse()
                    .map_err(|_| format!("bad episode in '{part}'"))?,
                greedy_probability: p
                    .trim()
                    .parse()
                    .map_err(|_| format!("bad probability in '{part}'"))?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_declared_parameter_round_trips() {
        let mut s = Settings::default();
        for (name, _) in PARAMETERS {
            let v = s.get(name).unwrap();
            s.set(name, &v).unwrap();
        }
        assert_eq!(s, Settings::default());
    }

    #[test]
    fn invalid_values_leave_the_settings_unchanged() {
        let mut s = Settings::default();
        let e = s.set("alpha", &ParamValue::Double(1.5)).unwrap_err();
        assert!(matches!(e, SettingsError::Invalid { .. }), "{e}");
        assert_eq!(s, Settings::default());
        assert!(matches!(
            s.set("alpha", &ParamValue::String("x".into())),
            Err(SettingsError::WrongType { .. })
        ));
        assert!(matches!(
            s.set("nope", &ParamValue::Bool(true)),
            Err(SettingsError::UnknownName(_))
        ));
        s.set("alpha", &ParamValue::Integer(1)).unwrap();
        assert_eq!(s.learning.alpha, 1.0);
    }

    #[test]
    fn ros_params_files_and_plain_mappings_are_read() {
        let mut s = Settings::default();
        s.apply_params_file(
            "tql_planner:\n  ros__parameters:\n    method: tql\n    gamma: 0.9\n    global_frame: map\n",
            "tql_planner",
        )
        .unwrap();
        assert_eq!((s.learning.method, s.learning.gamma), (Method::Tql, 0.9));
        s.apply_params_file(
            "/**:\n  ros__parameters:\n    max_episodes: 50\n",
            "tql_planner",
        )
        .unwrap();
        assert_eq!(s.learning.max_episodes, 50);
        s.apply_params_file("connectivity: 8\negreedy_stages: '1:0.5,10:0.9'\n", "x")
            .unwrap();
        assert_eq!(s.grid.connectivity, Connectivity::Eight);
        assert_eq!(s.learning.egreedy_stages.len(), 2);
        assert!(s.apply_params_file("gamma: 2.0\n", "x").is_err());
    }
}
