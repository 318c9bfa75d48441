//! Shared fixtures for the integration tests: bundled maps and the built binary.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};
use tql_planner::core::grid::{Grid, GridParams};
use tql_planner::core::maps::OccupancyMap;

/// A file under `config/maps/`.
pub fn map_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("config/maps")
        .join(name)
}

/// A bundled map, loaded.
pub fn load(name: &str) -> OccupancyMap {
    tql_planner::io::load_map(&map_path(name)).expect("bundled map loads")
}

/// A bundled map's grid with default parameters.
pub fn grid(name: &str) -> Grid {
    load(name)
        .to_grid(&GridParams::default())
        .expect("bundled map makes a grid")
}

/// A bundled map's grid as the command line builds it by default (octile moves, costs).
pub fn default_grid(name: &str) -> Grid {
    load(name)
        .to_grid(&tql_planner::settings::Settings::default().grid)
        .expect("bundled map makes a grid")
}

/// Runs the `tql_planner` binary.
pub fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tql_planner"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs the binary and parses its stdout as JSON.
pub fn cli_json(args: &[&str]) -> (i32, serde_json::Value) {
    let out = cli(args);
    let text = String::from_utf8_lossy(&out.stdout);
    let value = serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}): {text}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code().unwrap_or(-1), value)
}
