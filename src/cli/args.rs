//! Command-line flags (all of them, in one place).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Plans paths on occupancy grids by tentative Q-learning with rolling-window knowledge transfer.
#[derive(Debug, Parser)]
#[command(name = "tql_planner", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn a path for one query and report it against A*.
    Plan(PlanArgs),
    /// Show how a map file was read: size, resolution, origin and cell counts.
    MapInfo(MapInfoArgs),
    /// Run many queries per method and report figures against A* on the same queries.
    Bench(BenchArgs),
    /// Reproduce the paper's experiments: learning curves, or episodes over random goals.
    Experiment(ExperimentArgs),
    /// Inflate a map_server map as Nav2's global costmap and write it as a `mode: raw` map.
    Costmap(CostmapArgs),
    /// Replay a rosbag2 bag (MCAP or sqlite3) offline through the node's planning code.
    #[cfg(feature = "ros")]
    Replay(ReplayArgs),
}

impl Command {
    /// Whether JSON output was asked for.
    pub fn json(&self) -> bool {
        match self {
            Command::Plan(a) => a.json,
            Command::MapInfo(a) => a.json,
            Command::Bench(a) => a.json,
            Command::Experiment(a) => a.json,
            Command::Costmap(a) => a.json,
            #[cfg(feature = "ros")]
            Command::Replay(a) => a.json,
        }
    }
}

/// Flags shared by the commands that learn.
#[derive(Debug, Args, Clone)]
pub struct LearnArgs {
    /// Map file: map_server YAML (.yaml/.yml) or Moving AI (.map).
    #[arg(long)]
    pub map: PathBuf,
    /// Parameters file (ROS 2 params file or a plain YAML mapping of setting names).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Learner: q_boltzmann, q_egreedy, tql or tql_rwkt.
    #[arg(long)]
    pub method: Option<String>,
    /// Seed of the learner's random numbers.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Most episodes to learn for.
    #[arg(long)]
    pub max_episodes: Option<u32>,
    /// Wall-time budget per plan in seconds (0: none).
    #[arg(long)]
    pub time_budget: Option<f64>,
    /// Any setting, as NAME=VALUE (repeatable; applied after --config).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

/// Flags of the live view (`plan`, `experiment`).
#[derive(Debug, Args, Clone)]
pub struct LiveArgs {
    /// Serve the live view (Foxglove WebSocket protocol) on PORT while learning: open
    /// ws://HOST:PORT in Foxglove or Lichtblick (PORT defaults to 8765; 0 picks a free one).
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "8765")]
    pub live: Option<u16>,
    /// Address the live view listens on: 127.0.0.1 keeps it on this machine, 0.0.0.0 opens it to
    /// the network (the protocol has no authentication).
    #[arg(long, value_name = "HOST", default_value = "127.0.0.1")]
    pub live_host: String,
    /// Before learning, wait up to this many seconds for a viewer to subscribe to the values.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub live_wait: f64,
    /// After learning, keep serving this many seconds instead of waiting for Enter.
    #[arg(long, value_name = "SECONDS")]
    pub live_hold: Option<f64>,
    /// Wait this many seconds after each episode, so that fast learning can be watched.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub live_pace: f64,
    /// Most grid messages a second while learning.
    #[arg(long, value_name = "HZ", default_value_t = 5.0)]
    pub live_rate: f64,
    /// Most cells a grid message shows (larger maps are thinned).
    #[arg(long, value_name = "CELLS", default_value_t = 262_144)]
    pub live_max_cells: usize,
}

/// Flags of `plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Shared learning flags.
    #[command(flatten)]
    pub learn: LearnArgs,
    /// Start cell X,Y in the map file's convention (negative values are read as coordinates).
    #[arg(
        long,
        requires = "goal",
        conflicts_with = "scen",
        allow_hyphen_values = true
    )]
    pub start: Option<String>,
    /// Goal cell X,Y.
    #[arg(long, requires = "start", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// The live view.
    #[command(flatten)]
    pub live: LiveArgs,
    /// Moving AI scenario file to take the query from.
    #[arg(long, requires = "query")]
    pub scen: Option<PathBuf>,
    /// Index (0-based) of the query in the scenario file.
    #[arg(long, requires = "scen")]
    pub query: Option<usize>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `replay`.
#[cfg(feature = "ros")]
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The bag: a rosbag2 directory (metadata.yaml) or one .mcap or .db3 file.
    pub bag: PathBuf,
    /// The node's parameters file (ROS 2 params file, as the node reads it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Any node parameter, as NAME=VALUE (repeatable; applied after --config).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Write the plans as a rosbag2 bag (MCAP) of nav_msgs/Path on `plan` in this new directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `map-info`.
#[derive(Debug, Args)]
pub struct MapInfoArgs {
    /// Map file: map_server YAML (.yaml/.yml) or Moving AI (.map).
    #[arg(long)]
    pub map: PathBuf,
    /// Occupancy at or above which a cell counts as occupied.
    #[arg(long, default_value_t = 65)]
    pub occupied_threshold: i16,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `costmap` (defaults: nav2_bringup's global costmap).
#[derive(Debug, Args)]
pub struct CostmapArgs {
    /// The map_server YAML (or Moving AI map) to inflate.
    pub map: PathBuf,
    /// Where to write the costmap's YAML (its PGM goes beside it).
    #[arg(long)]
    pub out: PathBuf,
    /// Robot radius in metres: cells this close to an obstacle are inscribed (99).
    #[arg(long, default_value_t = 0.22)]
    pub robot_radius: f64,
    /// How far from obstacles costs reach, in metres.
    #[arg(long, default_value_t = 0.7)]
    pub inflation_radius: f64,
    /// Exponential fall-off of the cost with distance (per metre).
    #[arg(long, default_value_t = 3.0)]
    pub cost_scaling_factor: f64,
    /// Occupancy at or above which a map cell is an obstacle (lethal).
    #[arg(long, default_value_t = 65)]
    pub occupied_threshold: i16,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Shared learning flags (`--method` is ignored: see `--methods`).
    #[command(flatten)]
    pub learn: LearnArgs,
    /// Moving AI scenario file to sample queries from; without it, random reachable pairs.
    #[arg(long)]
    pub scen: Option<PathBuf>,
    /// Number of queries.
    #[arg(long, default_value_t = 20)]
    pub queries: usize,
    /// Comma-separated methods (default: all four).
    #[arg(long)]
    pub methods: Option<String>,
    /// Queries measured at once, each on its own thread with its A* reference (default: the
    /// machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Measure replanning instead: each query learned, the robot moved 0.1, 0.3 and 0.6 of the
    /// way, the map changed ahead of it, then the kept table's replan against a fresh learner
    /// and a fresh tuned A* on the changed map (one thread; `--methods` and `--jobs` ignored).
    #[arg(long)]
    pub replan: bool,
    /// With --replan: comma-separated changes among appear, cost, remove (default: these three)
    /// and people (2, 5 and 10 people walking while the robot drives and replans each second).
    #[arg(long, requires = "replan")]
    pub changes: Option<String>,
    /// Compare the smoothers instead: each query learned once (`--methods` and `--jobs`
    /// ignored), its path handed on raw, smoothed as Smac 2D does and cut by line of sight;
    /// length, turns, clearance, poses on inscribed or lethal cells and smoothing time.
    #[arg(long, conflicts_with = "replan")]
    pub smoothing: bool,
    /// A warehouse day instead: `--stations` stations, `--robots` robots, `--requests` requests
    /// each sending a robot to another station, planned with the goal-value cache and by a
    /// fresh tuned A* (`--queries`, `--scen`, `--methods` and `--jobs` ignored).
    #[arg(long, conflicts_with_all = ["replan", "smoothing"])]
    pub day: bool,
    /// With --day: stations (free cells at least 2 m apart).
    #[arg(long, default_value_t = 20, requires = "day")]
    pub stations: usize,
    /// With --day: robots, each starting at a station.
    #[arg(long, default_value_t = 1, requires = "day")]
    pub robots: usize,
    /// With --day: requests over the day.
    #[arg(long, default_value_t = 200, requires = "day")]
    pub requests: usize,
    /// With --day: people walking between requests (a second each; 0: a static map).
    #[arg(long, default_value_t = 0, requires = "day")]
    pub people: usize,
    /// Also write the grid the queries are planned on, in the text-header format of a grid
    /// planner run beside the bench (`W H costs`, then a byte per cell: 255 blocked, else the
    /// cost as nav2_costmap_2d holds it, 0..252); `tests/tools/navfn_side.py` uses it (with
    /// --day, on a static map only).
    #[arg(long, value_name = "FILE")]
    pub export_grid: Option<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Shared learning flags (`--method` and `--max-episodes` are ignored: see `--methods`, `--episodes`).
    #[command(flatten)]
    pub learn: LearnArgs,
    /// Start cell X,Y.
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal cell X,Y (not with --random-goals).
    #[arg(long, conflicts_with = "random_goals", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Comma-separated curves: the paper's methods (run with the paper's settings, then `--config`
    /// and `--set`) and `default` (the planner's own defaults). Default: all four and `default`;
    /// with --random-goals: tql_rwkt,tql.
    #[arg(long)]
    pub methods: Option<String>,
    /// Episodes per run.
    #[arg(long, default_value_t = 400)]
    pub episodes: u32,
    /// Runs per method (seeds seed, seed+1, ...).
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// The paper's Fig. 9: this many random reachable goals from the start.
    #[arg(long)]
    pub random_goals: Option<usize>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// The live view (each run in turn).
    #[command(flatten)]
    pub live: LiveArgs,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}
