//! The node's parameters: every planner setting, plus the node's own (frames, tolerances,
//! markers, `map_yaml`, robot radius in metres). `use_sim_time` is ros2-client's own.

use crate::settings::{
    params_file_values, FileValue, ParamType, ParamValue, Settings, SettingsError, PARAMETERS,
};

/// The node's own parameters, with their types.
pub const NODE_PARAMETERS: &[(&str, ParamType)] = &[
    ("global_frame", ParamType::String),
    ("robot_base_frame", ParamType::String),
    ("transform_tolerance", ParamType::Double),
    ("goal_tolerance", ParamType::Double),
    ("use_final_approach_orientation", ParamType::Bool),
    ("map_yaml", ParamType::String),
    ("robot_radius", ParamType::Double),
    ("max_marker_cells", ParamType::Integer),
    ("max_marker_arrows", ParamType::Integer),
    ("status_every_episodes", ParamType::Integer),
    ("max_map_cells", ParamType::Integer),
    ("map_topic", ParamType::String),
    ("expected_planner_frequency", ParamType::Double),
    ("costmap_update_timeout", ParamType::Double),
    ("lifecycle", ParamType::Bool),
    ("bond_heartbeat_period", ParamType::Double),
    ("foxglove_port", ParamType::Integer),
    ("foxglove_host", ParamType::String),
    ("foxglove_rate", ParamType::Double),
    ("foxglove_max_cells", ParamType::Integer),
    ("robot_namespaces", ParamType::String),
    ("max_parallel_plans", ParamType::Integer),
];

/// Planner settings the node does not expose (it takes `robot_radius` in metres instead).
const HIDDEN: &[&str] = &["robot_radius_cells"];

/// Every parameter the node declares, in order.
pub fn declared() -> Vec<(&'static str, ParamType)> {
    PARAMETERS
        .iter()
        .filter(|(n, _)| !HIDDEN.contains(n))
        .chain(NODE_PARAMETERS)
        .copied()
        .collect()
}

/// What a parameters file did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Applied {
    /// The parameters it set.
    pub given: Vec<String>,
    /// The ones the node does not declare (ignored, as rcl does).
    pub ignored: Vec<String>,
    /// What was made of Nav2's planner plugin parameters, to log once.
    pub notes: Vec<String>,
}

/// `planner_plugins`: a list of plugin ids.
fn plugin_ids(value: &FileValue) -> Result<Vec<String>, SettingsError> {
    let invalid = || SettingsError::Invalid {
        name: "planner_plugins".into(),
        reason: "must be a non-empty list of plugin names".into(),
    };
    let FileValue::List(items) = value else {
        return Err(invalid());
    };
    let ids: Vec<String> = items
        .iter()
        .map(|v| match v {
            ParamValue::String(s) if !s.is_empty() && !s.contains('.') => Ok(s.clone()),
            _ => Err(invalid()),
        })
        .collect::<Result<_, _>>()?;
    if ids.is_empty() {
        return Err(invalid());
    }
    Ok(ids)
}

/// `robot_namespaces`: a list of namespaces, each one ROS name token (`robot1`), none twice.
fn robot_namespaces(items: &[ParamValue]) -> Result<Vec<String>, SettingsError> {
    let invalid = |reason: String| SettingsError::Invalid {
        name: "robot_namespaces".into(),
        reason,
    };
    let mut out: Vec<String> = Vec::with_capacity(items.len());
    for v in items {
        let ParamValue::String(s) = v else {
            return Err(invalid(format!("{v:?} is not a namespace")));
        };
        let ns = s.trim().trim_matches('/');
        let token = ns
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && ns.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !token {
            return Err(invalid(format!(
                "'{s}' is not a namespace (letters, digits and '_', not starting with a digit)"
            )));
        }
        if out.iter().any(|o| o == ns) {
            return Err(invalid(format!("'{ns}' is given twice")));
        }
        out.push(ns.to_string());
    }
    Ok(out)
}

/// All of the node's configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeParams {
    /// Planner settings.
    pub settings: Settings,
    /// Frame of maps, goals and paths.
    pub global_frame: String,
    /// The robot's frame, looked up in TF for the start.
    pub robot_base_frame: String,
    /// Oldest acceptable age of a dynamic transform, seconds.
    pub transform_tolerance: f64,
    /// How far (metres) a goal in an obstacle may be moved to a free cell.
    pub goal_tolerance: f64,
    /// The path's last pose faces along its last move instead of the goal's yaw (Nav2's
    /// `use_final_approach_orientation`).
    pub use_final_approach_orientation: bool,
    /// map_server YAML to load and publish on `map` at start ("" for none).
    pub map_yaml: String,
    /// Robot radius in metres: obstacles are inflated by `ceil(radius / resolution)` cells.
    pub robot_radius: f64,
    /// Most cells in the Q-value heat map.
    pub max_marker_cells: i64,
    /// Most policy arrows.
    pub max_marker_arrows: i64,
    /// Publish `planner_status` every this many episodes while learning.
    pub status_every_episodes: i64,
    /// Largest map (width x height) the node takes; larger ones are refused before any grid or
    /// Q-table is allocated for them.
    pub max_map_cells: i64,
    /// Plans slower than `1 / expected_planner_frequency` seconds are warned about (0: never),
    /// as Nav2's planner_server does.
    pub expected_planner_frequency: f64,
    /// How long a goal or request that comes before the first map waits for one, in seconds,
    /// before it fails TIMEOUT (Nav2's planner_server waits as long for a current costmap;
    /// 0: no wait, the request fails at once).
    pub costmap_update_timeout: f64,
    /// The planner ids of Nav2's `planner_plugins` (`["GridBased"]`): each is accepted as an
    /// action's `planner_id`. Read from a parameters file only.
    pub planner_plugins: Vec<String>,
    /// The occupancy input: `map` (map_server), or a costmap such as `global_costmap/costmap`
    /// (nav2_costmap_2d); its patches are read from `<map_topic>_updates`.
    pub map_topic: String,
    /// Start UNCONFIGURED as a managed (lifecycle) node, as Nav2's servers do, and serve goals
    /// only while ACTIVE; false: start serving at once.
    pub lifecycle: bool,
    /// Seconds between bond heartbeats to the lifecycle manager while ACTIVE (0: no bond).
    pub bond_heartbeat_period: f64,
    /// TCP port of the live view, a Foxglove WebSocket server (0: off). Read at start.
    pub foxglove_port: i64,
    /// Address the live view listens on: `127.0.0.1` (this machine), `0.0.0.0` to open it to the
    /// network (the protocol has no authentication). Read at start.
    pub foxglove_host: String,
    /// Most grid messages a second the live view sends while learning.
    pub foxglove_rate: f64,
    /// Most cells a live grid message shows (larger maps are thinned).
    pub foxglove_max_cells: i64,
    /// Stamp with the time on `/clock` (`rosgraph_msgs/Clock`); declared by ros2-client itself.
    pub use_sim_time: bool,
    /// The robots one node plans for (`[robot1, robot2]`), each served under its namespace
    /// with its start from `<namespace>/<robot_base_frame>`; empty: the node's own robot. A
    /// list in a parameters file, or `-p robot_namespaces:=robot1,robot2`. Read at start.
    pub robot_namespaces: Vec<String>,
    /// Most plans learning at once (requests from different robots, or a robot's actions and
    /// services); 0: one per core. Read at start.
    pub max_parallel_plans: i64,
}

impl Default for NodeParams {
    fn default() -> Self {
        NodeParams {
            settings: Settings::default(),
            global_frame: "map".into(),
            robot_base_frame: "base_link".into(),
            transform_tolerance: 0.5,
            goal_tolerance: 0.0,
            use_final_approach_orientation: false,
            map_yaml: String::new(),
            robot_radius: 0.0,
            max_marker_cells: 1000,
            max_marker_arrows: 300,
            status_every_episodes: 10,
            max_map_cells: 25_000_000,
            map_topic: "map".into(),
            expected_planner_frequency: 0.0,
            costmap_update_timeout: 1.0,
            planner_plugins: vec!["GridBased".into()],
            lifecycle: false,
            bond_heartbeat_period: 0.1,
            foxglove_port: 0,
            foxglove_host: "127.0.0.1".into(),
            foxglove_rate: 5.0,
            foxglove_max_cells: 262_144, // the live view's default, 512 x 512
            use_sim_time: false,
            robot_namespaces: Vec::new(),
            max_parallel_plans: 0,
        }
    }
}

impl NodeParams {
    /// The value of parameter `name`.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        use ParamValue::*;
        Some(match name {
            "global_frame" => String(self.global_frame.clone()),
            "robot_base_frame" => String(self.robot_base_frame.clone()),
            "transform_tolerance" => Double(self.transform_tolerance),
            "goal_tolerance" => Double(self.goal_tolerance),
            "use_final_approach_orientation" => Bool(self.use_final_approach_orientation),
            "map_yaml" => String(self.map_yaml.clone()),
            "robot_radius" => Double(self.robot_radius),
            "max_marker_cells" => Integer(self.max_marker_cells),
            "max_marker_arrows" => Integer(self.max_marker_arrows),
            "status_every_episodes" => Integer(self.status_every_episodes),
            "max_map_cells" => Integer(self.max_map_cells),
            "map_topic" => String(self.map_topic.clone()),
            "expected_planner_frequency" => Double(self.expected_planner_frequency),
            "costmap_update_timeout" => Double(self.costmap_update_timeout),
            "lifecycle" => Bool(self.lifecycle),
            "bond_heartbeat_period" => Double(self.bond_heartbeat_period),
            "foxglove_port" => Integer(self.foxglove_port),
            "foxglove_host" => String(self.foxglove_host.clone()),
            "foxglove_rate" => Double(self.foxglove_rate),
            "foxglove_max_cells" => Integer(self.foxglove_max_cells),
            "use_sim_time" => Bool(self.use_sim_time),
            "robot_namespaces" => String(self.robot_namespaces.join(",")),
            "max_parallel_plans" => Integer(self.max_parallel_plans),
            n if HIDDEN.contains(&n) => return None,
            n => return self.settings.get(n),
        })
    }

    /// Sets `name` if the value is valid; otherwise nothing changes.
    pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), SettingsError> {
        let invalid = |reason: &str| SettingsError::Invalid {
            name: name.to_string(),
            reason: reason.to_string(),
        };
        let wrong = |expected| SettingsError::WrongType {
            name: name.to_string(),
            expected,
        };
        let frame = |v: &ParamValue| match v {
            ParamValue::String(s) if !s.trim().is_empty() && !s.contains(char::is_whitespace) => {
                Ok(s.clone())
            }
            ParamValue::String(_) => Err(invalid("must be a non-empty frame name without spaces")),
            _ => Err(wrong(ParamType::String)),
        };
        let non_negative = |v: &ParamValue| {
            let d = match v {
                ParamValue::Double(d) => *d,
                ParamValue::Integer(i) => *i as f64,
                _ => return Err(wrong(ParamType::Double)),
            };
            if d.is_finite() && d >= 0.0 {
                Ok(d)
            } else {
                Err(invalid("must be a finite number >= 0"))
            }
        };
        let count = |v: &ParamValue, min: i64| match v {
            ParamValue::Integer(i) if *i >= min && *i <= 1_000_000 => Ok(*i),
            ParamValue::Integer(_) => Err(invalid(&format!("must be in {min}..=1000000"))),
            _ => Err(wrong(ParamType::Integer)),
        };
        match name {
            "global_frame" => self.global_frame = frame(value)?,
            "robot_base_frame" => self.robot_base_frame = frame(value)?,
            "transform_tolerance" => self.transform_tolerance = non_negative(value)?,
            "goal_tolerance" => self.goal_tolerance = non_negative(value)?,
            "robot_radius" => self.robot_radius = non_negative(value)?,
            "map_yaml" => match value {
                ParamValue::String(s) => self.map_yaml = s.clone(),
                _ => return Err(wrong(ParamType::String)),
            },
            "max_marker_cells" => self.max_marker_cells = count(value, 0)?,
            "max_marker_arrows" => self.max_marker_arrows = count(value, 0)?,
            "status_every_episodes" => self.status_every_episodes = count(value, 1)?,
            "max_map_cells" => {
                self.max_map_cells = match value {
                    ParamValue::Integer(i) if (1..=4_000_000_000).contains(i) => *i,
                    ParamValue::Integer(_) => return Err(invalid("must be in 1..=4000000000")),
                    _ => return Err(wrong(ParamType::Integer)),
                }
            }
            "expected_planner_frequency" => self.expected_planner_frequency = non_negative(value)?,
            "costmap_update_timeout" => self.costmap_update_timeout = non_negative(value)?,
            "map_topic" => match value {
                ParamValue::String(s)
                    if !s.is_empty() && !s.ends_with('/') && !s.contains(char::is_whitespace) =>
                {
                    self.map_topic = s.clone()
                }
                ParamValue::String(_) => {
                    return Err(invalid("must be a topic name (not empty, no spaces)"))
                }
                _ => return Err(wrong(ParamType::String)),
            },
            "use_final_approach_orientation" => match value {
                ParamValue::Bool(b) => self.use_final_approach_orientation = *b,
                _ => return Err(wrong(ParamType::Bool)),
            },
            "lifecycle" => match value {
                ParamValue::Bool(b) => self.lifecycle = *b,
                _ => return Err(wrong(ParamType::Bool)),
            },
            "bond_heartbeat_period" => self.bond_heartbeat_period = non_negative(value)?,
            "foxglove_port" => {
                self.foxglove_port = match value {
                    ParamValue::Integer(i) if (0..=65535).contains(i) => *i,
                    ParamValue::Integer(_) => {
                        return Err(invalid("must be a TCP port, 0..=65535 (0: off)"))
                    }
                    _ => return Err(wrong(ParamType::Integer)),
                }
            }
            "foxglove_host" => match value {
                ParamValue::String(s)
                    if !s.trim().is_empty() && !s.contains(char::is_whitespace) =>
                {
                    self.foxglove_host = s.clone()
                }
                ParamValue::String(_) => {
                    return Err(invalid("must be an address such as 127.0.0.1"))
                }
                _ => return Err(wrong(ParamType::String)),
            },
            "foxglove_rate" => match non_negative(value)? {
                r if r > 0.0 => self.foxglove_rate = r,
                _ => return Err(invalid("must be a rate > 0 (messages a second)")),
            },
            "foxglove_max_cells" => self.foxglove_max_cells = count(value, 1)?,
            "use_sim_time" => match value {
                ParamValue::Bool(b) => self.use_sim_time = *b,
                _ => return Err(wrong(ParamType::Bool)),
            },
            "robot_namespaces" => match value {
                ParamValue::String(s) => {
                    let items: Vec<ParamValue> = s
                        .split(',')
                        .map(str::trim)
                        .filter(|n| !n.is_empty())
                        .map(|n| ParamValue::String(n.to_string()))
                        .collect();
                    self.robot_namespaces = robot_namespaces(&items)?;
                }
                _ => return Err(wrong(ParamType::String)),
            },
            "max_parallel_plans" => self.max_parallel_plans = count(value, 0)?,
            n if HIDDEN.contains(&n) => return Err(SettingsError::UnknownName(n.to_string())),
            n => self.settings.set(n, value)?,
        }
        Ok(())
    }

    /// Applies a ROS 2 parameters file; parameters the node does not declare are returned so the
    /// caller can warn about them, as rcl ignores them. Nav2's planner_server section is read as
    /// written (`planner_plugins`, `expected_planner_frequency`, and of the first plugin
    /// `tolerance`, `allow_unknown`, `use_final_approach_orientation`; its `plugin` and other
    /// keys are noted and ignored).
    pub fn apply_params_file(
        &mut self,
        text: &str,
        node_name: &str,
    ) -> Result<Applied, SettingsError> {
        let mut applied = Applied::default();
        let entries = params_file_values(text, node_name)?;
        // The plugin ids first: their parameters may come before the list in the file.
        for (name, value) in &entries {
            if name == "planner_plugins" {
                self.planner_plugins = plugin_ids(value)?;
                applied.given.push(name.clone());
            }
        }
        for (name, value) in entries {
            if name == "planner_plugins" {
                continue;
            }
            if let (true, FileValue::List(items)) = (name == "robot_namespaces", &value) {
                self.robot_namespaces = robot_namespaces(items)?;
                applied.given.push(name);
                continue;
            }
            if let Some((id, key)) = name.split_once('.') {
                if self.planner_plugins.iter().any(|p| p == id) {
                    self.apply_plugin_parameter(id, key, &value, &mut applied)?;
                    continue;
                }
            }
            let FileValue::Scalar(value) = value else {
                applied.ignored.push(name);
                continue;
            };
            if self.get(&name).is_none() {
                applied.ignored.push(name);
                continue;
            }
            self.set(&name, &value)?;
            applied.given.push(name);
        }
        Ok(applied)
    }

    /// `<plugin>.<key>` of Nav2's planner_server: the first plugin's planning keys are ours.
    fn apply_plugin_parameter(
        &mut self,
        id: &str,
        key: &str,
        value: &FileValue,
        applied: &mut Applied,
    ) -> Result<(), SettingsError> {
        let first = self.planner_plugins.first().is_some_and(|p| p == id);
        let ours = match key {
            "tolerance" => Some("goal_tolerance"),
            "allow_unknown" => Some("allow_unknown"),
            "use_final_approach_orientation" => Some("use_final_approach_orientation"),
            _ => None,
        };
        match (key, ours, value) {
            ("plugin", _, FileValue::Scalar(ParamValue::String(plugin))) => applied.notes.push(
                format!("planner plugin '{id}' ({plugin}) is planned by tql_planner"),
            ),
            (_, Some(ours), FileValue::Scalar(v)) if first => {
                let v = match (ours, v) {
                    ("goal_tolerance", ParamValue::Integer(i)) => ParamValue::Double(*i as f64),
                    _ => v.clone(),
                };
                self.set(ours, &v)?;
                applied.given.push(ours.to_string());
            }
            _ => applied.notes.push(format!(
                "planner plugin parameter '{id}.{key}' is not one of tql_planner's; ignored"
            )),
        }
        Ok(())
    }

    /// Whether the input is a nav2_costmap_2d costmap (its topic's last name is `costmap`, or
    /// `costmap_raw`, read through the same translation): its cost translation puts inscribed
    /// cells at 99 and lethal at 100, so both are obstacles unless `occupied_threshold` is set.
    pub fn input_is_costmap(&self) -> bool {
        self.map_topic.rsplit('/').next() == Some("costmap")
            || crate::ros::costmap_raw::is_raw_topic(&self.map_topic)
    }

    /// How many plans may learn at once: `max_parallel_plans`, or one per core.
    pub fn parallel_plans(&self) -> usize {
        match usize::try_from(self.max_parallel_plans) {
            Ok(n) if n > 0 => n,
            _ => std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }

    /// Obstacle inflation in cells for a map of this resolution.
    pub fn radius_cells(&self, resolution: f64) -> u32 {
        if self.robot_radius <= 0.0 || resolution <= 0.0 {
            0
        } else {
            (self.robot_radius / resolution - 1e-9).ceil().min(1000.0) as u32
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_declared_parameter_has_a_value_that_can_be_set_back() {
        let mut p = NodeParams::default();
        for (name, _) in declared() {
            let v = p.get(name).unwrap_or_else(|| panic!("{name}"));
            p.set(name, &v).unwrap();
        }
        assert_eq!(p, NodeParams::default());
    }

    #[test]
    fn the_bundled_parameters_file_is_valid() {
        let text = include_str!("../../config/tql_planner.yaml");
        let mut p = NodeParams::default();
        let applied = p.apply_params_file(text, "tql_planner").unwrap();
        assert!(applied.ignored.is_empty(), "{:?}", applied.ignored);
    }

    #[test]
    fn invalid_values_are_refused_with_a_reason() {
        let mut p = NodeParams::default();
        assert!(p
            .set("global_frame", &ParamValue::String("".into()))
            .is_err());
        assert!(p
            .set("transform_tolerance", &ParamValue::Double(-1.0))
            .is_err());
        assert!(p.set("gamma", &ParamValue::Double(1.5)).is_err());
        assert!(p
            .set("robot_radius_cells", &ParamValue::Integer(1))
            .is_err());
        assert_eq!(p, NodeParams::default());
        p.set("robot_radius", &ParamValue::Double(0.12)).unwrap();
        assert_eq!(p.radius_cells(0.05), 3);
        assert_eq!(p.radius_cells(0.06), 2);
    }

    #[test]
    fn robot_namespaces_come_as_a_list_in_a_file_or_a_comma_list_and_bad_ones_are_named() {
        let mut p = NodeParams::default();
        let text = "tql_planner:\n  ros__parameters:\n    robot_namespaces: [robot1, /robot2]\n";
        p.apply_params_file(text, "tql_planner").unwrap();
        assert_eq!(p.robot_namespaces, vec!["robot1", "robot2"]);
        p.set("robot_namespaces", &ParamValue::String("a, b_2".into()))
            .unwrap();
        assert_eq!(p.robot_namespaces, vec!["a", "b_2"]);
        p.set("robot_namespaces", &ParamValue::String("".into()))
            .unwrap();
        assert!(p.robot_namespaces.is_empty());
        for bad in ["r1,r1", "2robot", "robot 1", "a/b"] {
            let e = p
                .set("robot_namespaces", &ParamValue::String(bad.into()))
                .unwrap_err();
            assert!(e.to_string().contains("robot_namespaces"), "{bad}: {e}");
        }
        assert!(p.robot_namespaces.is_empty());
        p.set("max_parallel_plans", &ParamValue::Integer(3))
            .unwrap();
        assert_eq!(p.parallel_plans(), 3);
        p.set("max_parallel_plans", &ParamValue::Integer(0))
            .unwrap();
        assert!(p.parallel_plans() >= 1);
        assert!(p
            .set("max_parallel_plans", &ParamValue::Integer(-1))
            .is_err());
    }

    #[test]
    fn navs_own_parameter_file_is_read_as_written_for_planner_server() {
        let text = include_str!("../../config/nav2/nav2_params.yaml");
        let mut p = NodeParams::default();
        let applied = p.apply_params_file(text, "planner_server").unwrap();
        assert_eq!(p.planner_plugins, vec!["GridBased".to_string()]);
        assert_eq!(p.expected_planner_frequency, 20.0);
        assert_eq!(p.goal_tolerance, 0.5);
        assert!(p.settings.grid.allow_unknown);
        assert!(applied
            .notes
            .iter()
            .any(|n| n.contains("nav2_navfn_planner::NavfnPlanner")));
        assert!(applied
            .notes
            .iter()
            .any(|n| n.contains("'GridBased.use_astar'")));
        assert!(applied
            .given
            .contains(&"costmap_update_timeout".to_string()));
        // The same file under another node name leaves everything at its default.
        let mut q = NodeParams::default();
        q.apply_params_file(text, "tql_planner").unwrap();
        assert_eq!(q, NodeParams::default());
    }

    #[test]
    fn a_second_plugins_parameters_and_a_bad_plugin_list_are_not_taken() {
        let text = "planner_server:\n  ros__parameters:\n    planner_plugins: [\"A\", \"B\"]\n    B:\n      tolerance: 2.0\n    A:\n      tolerance: 0.25\n";
        let mut p = NodeParams::default();
        let applied = p.apply_params_file(text, "planner_server").unwrap();
        assert_eq!(p.goal_tolerance, 0.25);
        assert!(applied.notes.iter().any(|n| n.contains("'B.tolerance'")));
        let bad = "planner_server:\n  ros__parameters:\n    planner_plugins: []\n";
        assert!(NodeParams::default()
            .apply_params_file(bad, "planner_server")
            .is_err());
    }
}
