//! # tql_planner
//!
//! Path planning on occupancy grids by reinforcement learning: tentative Q-learning with
//! rolling-window knowledge transfer (TQL-RWKT-RRL), and the paper's Q-learning baselines.
//!
//! - [`core`]: the planner itself: grids, learners, transfer, episodes, A* reference, map parsers.
//! - [`settings`]: every tunable by name, shared by the CLI's config files and the node's parameters.
//! - [`io`]: reading maps and scenario files from disk.
//! - [`process`]: process-wide memory housekeeping (free memory returned to the system).
//! - [`cli`]: the `tql_planner` command line.
//! - `live` (feature `live`, on by default): the live view, a Foxglove WebSocket server.
//! - `ros` (feature `ros`, on by default): the `tql_planner_node` ROS 2 node.
#![forbid(missing_docs)]

pub mod cli;
pub mod core;
pub mod io;
#[cfg(feature = "live")]
pub mod live;
pub mod process;
#[cfg(feature = "ros")]
pub mod ros;
pub mod settings;
