//! The ROS 2 command line (`--ros-args ... [--]`), parsed as rcl does, and `ROS_DOMAIN_ID`.

use crate::settings::{yaml_value, ParamValue};
use std::path::PathBuf;

/// A remapping rule `[node:]from:=to`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Remap {
    /// Only for this node name, when given as `node:from:=to`.
    pub node: Option<String>,
    /// The name to replace (relative names are resolved in the node's namespace).
    pub from: String,
    /// The replacement.
    pub to: String,
}

/// A log severity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Debug.
    Debug,
    /// Info.
    Info,
    /// Warn.
    Warn,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl LogLevel {
    fn parse(s: &str) -> Option<LogLevel> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Some(LogLevel::Debug),
            "info" => Some(LogLevel::Info),
            "warn" | "warning" => Some(LogLevel::Warn),
            "error" => Some(LogLevel::Error),
            "fatal" => Some(LogLevel::Fatal),
            _ => None,
        }
    }
}

/// What the command line asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// Other `-r` rules, in order.
    pub remaps: Vec<Remap>,
    /// `-p name:=value`, in order (they win over parameter files).
    pub params: Vec<(String, ParamValue)>,
    /// `--params-file FILE`, in order.
    pub params_files: Vec<PathBuf>,
    /// `--log-level LEVEL`.
    pub log_level: Option<LogLevel>,
}

/// Why the command line was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArgsError {
    /// An argument outside `--ros-args` (the node takes none of its own).
    #[error("unexpected argument '{0}' (ROS arguments go after --ros-args)")]
    Unexpected(String),
    /// An unknown flag inside `--ros-args`.
    #[error("unknown ROS argument '{0}' (supported: -r/--remap, -p/--param, --params-file, --log-level)")]
    Unknown(String),
    /// A flag without its value.
    #[error("'{0}' needs a value")]
    MissingValue(String),
    /// A remap that is not `from:=to`.
    #[error("bad remap '{0}' (expected [node:]from:=to)")]
    BadRemap(String),
    /// A parameter that is not `name:=value` or whose value is not a scalar.
    #[error("bad parameter '{0}' (expected name:=value with a bool, integer, double or string)")]
    BadParam(String),
    /// An unknown log level.
    #[error("bad log level '{0}' (expected debug, info, warn, error or fatal)")]
    BadLogLevel(String),
    /// `ROS_DOMAIN_ID` is not an integer in 0..=232.
    #[error("ROS_DOMAIN_ID must be an integer in 0..=232, got '{0}'")]
    BadDomainId(String),
}

/// Parses the arguments after the program name.
pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<RosArgs, ArgsError> {
    let mut out = RosArgs::default();
    let mut it = args.into_iter();
    let mut in_ros = false;
    while let Some(arg) = it.next() {
        if arg == "--ros-args" {
            in_ros = true;
            continue;
        }
        if !in_ros {
            return Err(ArgsError::Unexpected(arg));
        }
        let mut value = |flag: &str| {
            it.next()
                .ok_or_else(|| ArgsError::MissingValue(flag.to_string()))
        };
        match arg.as_str() {
            "--" => in_ros = false,
            "-r" | "--remap" => {
                let rule = value(&arg)?;
                remap(&mut out, &rule)?;
            }
            "-p" | "--param" => {
                let p = value(&arg)?;
                let (name, v) = p
                    .split_once(":=")
                    .ok_or_else(|| ArgsError::BadParam(p.clone()))?;
                let parsed: serde_yaml::Value =
                    serde_yaml::from_str(v).map_err(|_| ArgsError::BadParam(p.clone()))?;
                let v = yaml_value(&parsed).ok_or_else(|| ArgsError::BadParam(p.clone()))?;
                out.params.push((name.to_string(), v));
            }
            "--params-file" => out.params_files.push(PathBuf::from(value(&arg)?)),
            "--log-level" => {
                let l = value(&arg)?;
                // `--log-level name:=level` sets one logger; this node has one.
                let level = l.rsplit_once(":=").map_or(l.as_str(), |(_, lv)| lv);
                out.log_level =
                    Some(LogLevel::parse(level).ok_or_else(|| ArgsError::BadLogLevel(l.clone()))?);
            }
            other => return Err(ArgsError::Unknown(other.to_string())),
        }
    }
    Ok(out)
}

fn remap(out: &mut RosArgs, rule: &str) -> Result<(), ArgsError> {
    let (lhs, to) = rule
        .split_once(":=")
        .filter(|(l, t)| !l.is_empty() && !t.is_empty())
        .ok_or_else(|| ArgsError::BadRemap(rule.to_string()))?;
    let (node, from) = match lhs.split_once(':') {
        Some((n, f)) => (Some(n.to_string()), f),
        None => (None, lhs),
    };
    match from {
        "__node" | "__name" => out.node_name = Some(to.to_string()),
        "__ns" => out.namespace = Some(to.to_string()),
        _ => out.remaps.push(Remap {
            node,
            from: from.to_string(),
            to: to.to_string(),
        }),
    }
    Ok(())
}

/// The DDS domain from `ROS_DOMAIN_ID` (0 when unset or empty).
pub fn domain_id(var: Option<&str>) -> Result<u16, ArgsError> {
    match var.map(str::trim) {
        None | Some("") => Ok(0),
        Some(v) => v
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| ArgsError::BadDomainId(v.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(args: &[&str]) -> Result<RosArgs, ArgsError> {
        parse(args.iter().map(|s| s.to_string()))
    }

    #[test]
    fn remaps_params_and_files_are_read_in_order() {
        let a = p(&[
            "--ros-args",
            "-r",
            "__ns:=/robot1",
            "-r",
            "__node:=planner",
            "-r",
            "map:=/global_map",
            "--remap",
            "tql_planner:plan:=path",
            "-p",
            "gamma:=0.9",
            "-p",
            "method:=tql",
            "-p",
            "allow_unknown:=true",
            "-p",
            "max_episodes:=50",
            "--params-file",
            "a.yaml",
            "--log-level",
            "debug",
        ])
        .unwrap();
        assert_eq!(a.namespace.as_deref(), Some("/robot1"));
        assert_eq!(a.node_name.as_deref(), Some("planner"));
        assert_eq!(
            a.remaps[0],
            Remap {
                node: None,
                from: "map".into(),
                to: "/global_map".into()
            }
        );
        assert_eq!(a.remaps[1].node.as_deref(), Some("tql_planner"));
        assert_eq!(
            a.params,
            vec![
                ("gamma".into(), ParamValue::Double(0.9)),
                ("method".into(), ParamValue::String("tql".into())),
                ("allow_unknown".into(), ParamValue::Bool(true)),
                ("max_episodes".into(), ParamValue::Integer(50)),
            ]
        );
        assert_eq!(a.params_files, vec![PathBuf::from("a.yaml")]);
        assert_eq!(a.log_level, Some(LogLevel::Debug));
    }

    #[test]
    fn bad_arguments_are_named() {
        assert_eq!(p(&["--foo"]), Err(ArgsError::Unexpected("--foo".into())));
        assert_eq!(
            p(&["--ros-args", "--enclave"]),
            Err(ArgsError::Unknown("--enclave".into()))
        );
        assert_eq!(
            p(&["--ros-args", "-r"]),
            Err(ArgsError::MissingValue("-r".into()))
        );
        assert!(matches!(
            p(&["--ros-args", "-r", "map"]),
            Err(ArgsError::BadRemap(_))
        ));
        assert!(matches!(
            p(&["--ros-args", "-p", "gamma=1"]),
            Err(ArgsError::BadParam(_))
        ));
        assert!(matches!(
            p(&["--ros-args", "-p", "x:=[1, 2]"]),
            Err(ArgsError::BadParam(_))
        ));
        assert!(matches!(
            p(&["--ros-args", "--log-level", "loud"]),
            Err(ArgsError::BadLogLevel(_))
        ));
        assert_eq!(p(&["--ros-args", "--"]), Ok(RosArgs::default()));
    }

    #[test]
    fn domain_id_comes_from_the_environment() {
        assert_eq!(domain_id(None), Ok(0));
        assert_eq!(domain_id(Some("42")), Ok(42));
        assert!(domain_id(Some("x")).is_err());
        assert!(domain_id(Some("300")).is_err());
    }
}
