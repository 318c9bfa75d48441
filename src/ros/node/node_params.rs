//! The node's parameters as it starts: defaults, then parameter files, then `-p`s; and their
//! values as ros2-client holds them.

use super::NodeError;
use crate::ros::args::RosArgs;
use crate::ros::params::NodeParams;
use crate::settings::ParamValue;
use ros2_client::ParameterValue;

/// The node's parameters, the files' names it ignored, and notes on Nav2's plugin parameters.
pub type LoadedParams = (NodeParams, Vec<String>, Vec<String>);

/// Builds the node's parameters: defaults, then `--params-file`s in order, then `-p`s.
pub fn load_params(args: &RosArgs, node_name: &str) -> Result<LoadedParams, NodeError> {
    let mut p = NodeParams::default();
    let mut ignored = Vec::new();
    let mut notes = Vec::new();
    let mut threshold_given = false;
    for file in &args.params_files {
        let text = std::fs::read_to_string(file)
            .map_err(|e| NodeError::Parameters(format!("{}: {e}", file.display())))?;
        let applied = p
            .apply_params_file(&text, node_name)
            .map_err(|e| NodeError::Parameters(format!("{}: {e}", file.display())))?;
        threshold_given |= applied.given.iter().any(|n| n == "occupied_threshold");
        ignored.extend(applied.ignored);
        notes.extend(applied.notes);
    }
    for (name, value) in &args.params {
        p.set(name, value)
            .map_err(|e| NodeError::Parameters(e.to_string()))?;
        threshold_given |= name == "occupied_threshold";
    }
    if p.input_is_costmap() && !threshold_given {
        // nav2_costmap_2d's cost translation: 99 inscribed, 100 lethal; both are obstacles.
        p.set("occupied_threshold", &ParamValue::Integer(99))
            .map_err(|e| NodeError::Parameters(e.to_string()))?;
    }
    Ok((p, ignored, notes))
}

pub(super) fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(d) => ParameterValue::Double(*d),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
    }
}

pub(super) fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        _ => return None,
    })
}
