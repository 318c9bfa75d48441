//! `tql_planner replay`: a rosbag2 bag through the node's planning code, offline.

use super::args::ReplayArgs;
use super::error::CliError;
use super::setup::config_and_sets;
use crate::ros::bag;
use crate::ros::node::replay::{replay, ReplayError};
use crate::ros::params::NodeParams;
use serde_json::{json, Value};
use std::fmt::Write as _;

impl From<ReplayError> for CliError {
    fn from(e: ReplayError) -> Self {
        CliError::new(e.code(), e.to_string(), 3)
    }
}

/// The node's parameters: defaults, then `--config`, then `--set`.
fn params(args: &ReplayArgs) -> Result<NodeParams, CliError> {
    let mut p = NodeParams::default();
    config_and_sets(
        &mut p,
        args.config.as_deref(),
        &args.set,
        |p, text| {
            p.apply_params_file(text, "tql_planner")?;
            Ok(())
        },
        |p, name, value| Ok(p.set(name, value)?),
    )?;
    Ok(p)
}

/// Runs `replay`.
pub fn run(args: &ReplayArgs) -> Result<(Value, String), CliError> {
    let params = params(args)?;
    let bag = bag::read(&args.bag).map_err(ReplayError::from)?;
    let report = replay(&bag, params)?;
    if let Some(out) = &args.out {
        let mut messages = Vec::new();
        for p in &report.plans {
            if let Some(msg) = &p.msg {
                let data = bag::encode(msg)
                    .map_err(|e| CliError::new("io_error", format!("encoding a path: {e}"), 3))?;
                messages.push((p.goal_time_ns, data));
            }
        }
        bag::write_mcap_bag(out, "/plan", &messages).map_err(ReplayError::from)?;
    }
    let value = json!({
        "status": "ok",
        "bag": args.bag.display().to_string(),
        "plans": report.plans,
        "skipped": report.skipped,
        "messages": report.messages,
    });
    let mut text = format!(
        "{}: {} messages, {} plans\n",
        args.bag.display(),
        report.messages,
        report.plans.len()
    );
    for (i, p) in report.plans.iter().enumerate() {
        let _ = writeln!(
            text,
            "{:>3}  t={:.3} s  {:<9} {}{}",
            i + 1,
            p.goal_time_ns as f64 * 1e-9,
            p.state,
            if p.replan { "[replan] " } else { "" },
            p.message
        );
    }
    for s in &report.skipped {
        let _ = writeln!(
            text,
            "skipped  t={:.3} s  {}: {}",
            s.time_ns as f64 * 1e-9,
            s.topic,
            s.reason
        );
    }
    Ok((value, text))
}
