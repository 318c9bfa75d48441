//! `tql_planner costmap`: a map_server map inflated as Nav2's global costmap, written as a
//! `mode: raw` map that `plan`, `bench` and the node read.

use super::args::CostmapArgs;
use super::error::CliError;
use crate::core::costmap::{self, Inflation};
use crate::io;
use serde_json::{json, Value};

/// Makes the costmap and writes it.
pub fn run(args: &CostmapArgs) -> Result<(Value, String), CliError> {
    super::setup::check_occupied_threshold(args.occupied_threshold)?;
    let map = io::load_map(&args.map)?;
    let inflation = Inflation {
        robot_radius: args.robot_radius,
        inflation_radius: args.inflation_radius,
        cost_scaling_factor: args.cost_scaling_factor,
    };
    let out = costmap::costmap(&map, args.occupied_threshold, &inflation)
        .map_err(|e| CliError::new("invalid_parameters", e.to_string(), 4))?;
    io::write_raw_map(&out, &args.out)?;
    let count = |f: fn(i8) -> bool| out.data.iter().filter(|v| f(**v)).count();
    let value = json!({
        "status": "ok",
        "map": args.map.display().to_string(),
        "out": args.out.display().to_string(),
        "width": out.width,
        "height": out.height,
        "resolution": out.resolution,
        "lethal": count(|v| v == 100),
        "inscribed": count(|v| v == 99),
        "inflated": count(|v| (1..99).contains(&v)),
        "free": count(|v| v == 0),
        "unknown": count(|v| v < 0),
    });
    let text = format!(
        "{}: {}x{} costmap ({} lethal, {} inscribed, {} inflated cells); plan on it with occupied_threshold 99 to block inscribed cells as Nav2 does\n",
        args.out.display(),
        out.width,
        out.height,
        value["lethal"],
        value["inscribed"],
        value["inflated"]
    );
    Ok((value, text))
}
