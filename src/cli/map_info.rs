//! `tql_planner map-info`.

use super::args::MapInfoArgs;
use super::error::CliError;
use crate::io;
use serde_json::{json, Value};

/// Reads the map and reports its size, resolution, origin and cell counts.
pub fn run(args: &MapInfoArgs) -> Result<(Value, String), CliError> {
    super::setup::check_occupied_threshold(args.occupied_threshold)?;
    let map = io::load_map(&args.map)?;
    let c = map.counts(args.occupied_threshold);
    let value = json!({
        "status": "ok",
        "map": args.map.display().to_string(),
        "width": map.width,
        "height": map.height,
        "resolution": map.resolution,
        "origin": map.origin,
        "free": c.free,
        "occupied": c.occupied,
        "unknown": c.unknown,
    });
    let text = format!(
        "{}: {}x{} cells, {} m/cell, origin {:?}\nfree {}, occupied {}, unknown {}\n",
        args.map.display(),
        map.width,
        map.height,
        map.resolution,
        map.origin,
        c.free,
        c.occupied,
        c.unknown
    );
    Ok((value, text))
}
