//! Turning flags into validated settings, a grid and queries.

use super::args::LearnArgs;
use super::error::CliError;
use crate::core::cell::Coord;
use crate::core::episodes::{EpisodeView, Monitor};
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::io;
use crate::settings::{yaml_value, ParamValue, Settings};
use std::time::{Duration, Instant};

/// Settings from defaults, then `--config`, then `--set`, then the dedicated flags.
pub fn settings(args: &LearnArgs) -> Result<Settings, CliError> {
    settings_over(Settings::default(), args)
}

/// Settings from `base`, then `--config`, then `--set`, then the dedicated flags.
pub fn settings_over(base: Settings, args: &LearnArgs) -> Result<Settings, CliError> {
    let mut s = base;
    config_and_sets(
        &mut s,
        args.config.as_deref(),
        &args.set,
        |s, text| Ok(s.apply_params_file(text, "tql_planner")?),
        |s, name, value| Ok(s.set(name, value)?),
    )?;
    if let Some(m) = &args.method {
        s.set("method", &ParamValue::String(m.clone()))?;
    }
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    if let Some(n) = args.max_episodes {
        s.set("max_episodes", &ParamValue::Integer(n.into()))?;
    }
    if let Some(t) = args.time_budget {
        s.set("time_budget_s", &ParamValue::Double(t))?;
    }
    Ok(s)
}

/// Applies `--config` (the file's text, through `file`), then each `--set NAME=VALUE` (through
/// `set`) to `target`.
pub fn config_and_sets<T>(
    target: &mut T,
    config: Option<&std::path::Path>,
    sets: &[String],
    file: impl Fn(&mut T, &str) -> Result<(), CliError>,
    set: impl Fn(&mut T, &str, &ParamValue) -> Result<(), CliError>,
) -> Result<(), CliError> {
    if let Some(path) = config {
        let text = std::fs::read_to_string(path).map_err(|e| {
            CliError::new("invalid_parameters", format!("{}: {e}", path.display()), 4)
        })?;
        file(target, &text)?;
    }
    for item in sets {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| CliError::usage(format!("--set expects NAME=VALUE, got '{item}'")))?;
        set(target, name.trim(), &parse_value(value.trim()))?;
    }
    Ok(())
}

/// A `--set` value, read as a YAML scalar like a `-p name:=value` of the node; anything else is
/// taken as a string.
fn parse_value(v: &str) -> ParamValue {
    serde_yaml::from_str(v)
        .ok()
        .and_then(|y| yaml_value(&y))
        .unwrap_or_else(|| ParamValue::String(v.to_string()))
}

/// Loads the map and builds its grid.
pub fn map_and_grid(
    args: &LearnArgs,
    settings: &Settings,
) -> Result<(OccupancyMap, Grid), CliError> {
    let map = io::load_map(&args.map)?;
    let grid = map.to_grid(&settings.grid)?;
    grid.prepare();
    Ok((map, grid))
}

/// Parses `X,Y`.
pub fn parse_coord(flag: &str, text: &str) -> Result<Coord, CliError> {
    let bad = || CliError::usage(format!("--{flag} expects X,Y (two integers), got '{text}'"));
    let (x, y) = text.split_once(',').ok_or_else(bad)?;
    Ok(Coord::new(
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ))
}

/// Stops learning when the wall-time budget runs out.
pub struct Deadline(Option<Instant>);

impl Deadline {
    /// A deadline `seconds` from now; 0 means none.
    pub fn after(seconds: f64) -> Self {
        Deadline((seconds > 0.0).then(|| Instant::now() + Duration::from_secs_f64(seconds)))
    }
}

impl Monitor for Deadline {
    fn should_stop(&mut self) -> bool {
        self.0.is_some_and(|d| Instant::now() >= d)
    }
}

/// A [`Deadline`] that also shows each episode to a viewer (the live view), when there is one.
pub struct Watched<'a> {
    /// The wall-time budget.
    pub deadline: Deadline,
    /// The viewer, if any.
    pub view: Option<&'a mut dyn FnMut(&EpisodeView<'_>)>,
}

impl Monitor for Watched<'_> {
    fn should_stop(&mut self) -> bool {
        self.deadline.should_stop()
    }

    fn watches(&self) -> bool {
        self.view.is_some()
    }

    fn episode_seen(&mut self, view: &EpisodeView<'_>) {
        if let Some(f) = self.view.as_mut() {
            f(view);
        }
    }
}

/// Checks an `--occupied-threshold` flag (1..=100).
pub fn check_occupied_threshold(value: i16) -> Result<(), CliError> {
    if (1..=100).contains(&value) {
        return Ok(());
    }
    Err(CliError::new(
        "invalid_parameters",
        format!("--occupied-threshold must be in 1..=100, got {value}"),
        4,
    ))
}
