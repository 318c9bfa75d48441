//! This project's own interfaces, defined in `msg/*.msg`.

use super::builtin_interfaces::Time;
use serde::{Deserialize, Serialize};

/// `tql_planner/msg/PlannerStatus` (`msg/PlannerStatus.msg`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerStatus {
    /// When this status was made.
    pub stamp: Time,
    /// One of the state constants.
    pub state: u8,
    /// The learner.
    pub method: String,
    /// Episodes run so far in this plan.
    pub episode: u32,
    /// Moves of the last episode.
    pub episode_steps: u64,
    /// Moves of the current path, -1 when there is none.
    pub path_length: i32,
    /// A* moves for the same query, -1 when unknown.
    pub optimal_length: i32,
    /// Cost of the current path in cells (move lengths times cost factors), -1 when none.
    pub path_cost: f64,
    /// The reference A*'s cost for the same query, -1 when unknown.
    pub optimal_cost: f64,
    /// Whether learning converged.
    pub converged: bool,
    /// Episodes the last replan after a map change took, 0 if none.
    pub replan_episodes: u32,
    /// Cells the deep tentative tests (lookahead) expanded in this plan.
    pub cells_tested: u64,
    /// The plan learned from a kept Q-table (after a map change, or from a new start).
    pub is_replan: bool,
    /// A replan whose change was too large was planned afresh instead.
    pub fell_back: bool,
    /// The goal's values came from the cache (an earlier request to the same goal).
    pub goal_cached: bool,
    /// Cells the reference A* expanded on the same query from scratch.
    pub astar_expanded: u64,
    /// What happened, for a person.
    pub message: String,
}

impl PlannerStatus {
    /// Waiting for a goal.
    pub const IDLE: u8 = 0;
    /// Learning a plan.
    pub const LEARNING: u8 = 1;
    /// A plan was published.
    pub const SUCCEEDED: u8 = 2;
    /// Learning ended without a path.
    pub const FAILED: u8 = 3;
    /// The input was refused (bad goal, map or start).
    pub const REJECTED: u8 = 4;

    /// Field names and `.msg` types in order, checked against `msg/PlannerStatus.msg` by a test.
    pub const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("stamp", "builtin_interfaces/Time"),
        ("state", "uint8"),
        ("method", "string"),
        ("episode", "uint32"),
        ("episode_steps", "uint64"),
        ("path_length", "int32"),
        ("optimal_length", "int32"),
        ("path_cost", "float64"),
        ("optimal_cost", "float64"),
        ("converged", "bool"),
        ("replan_episodes", "uint32"),
        ("cells_tested", "uint64"),
        ("is_replan", "bool"),
        ("fell_back", "bool"),
        ("goal_cached", "bool"),
        ("astar_expanded", "uint64"),
        ("message", "string"),
    ];

    /// Constant names and values, checked against the `.msg` file too.
    pub const CONSTANTS: &'static [(&'static str, u8)] = &[
        ("IDLE", Self::IDLE),
        ("LEARNING", Self::LEARNING),
        ("SUCCEEDED", Self::SUCCEEDED),
        ("FAILED", Self::FAILED),
        ("REJECTED", Self::REJECTED),
    ];
}

super::messages!(PlannerStatus);
