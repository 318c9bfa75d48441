//! One measured query: learning timed, and A* on the same query as the reference.

use super::error::CliError;
use super::setup::Deadline;
use crate::core::episodes::Learning;
use crate::core::grid::Grid;
use crate::core::planner::{self, Query};
use crate::core::reference;
use crate::settings::Settings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// A learned query and its reference.
#[derive(Clone, Debug)]
pub struct Measured {
    /// What learning did.
    pub learning: Learning,
    /// Wall time of learning.
    pub learn_ms: f64,
    /// A* length in moves.
    pub optimal_length: usize,
    /// Wall time of one A* search (averaged over repeats to at least a millisecond).
    pub astar_ms: f64,
    /// Bytes of the Q-table.
    pub q_table_bytes: usize,
}

/// Learns `query` with `settings` and times A* on it.
pub fn measure(grid: &Grid, query: Query, settings: &Settings) -> Result<Measured, CliError> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut deadline = Deadline::after(settings.time_budget_s);
    let t0 = Instant::now();
    let plan = planner::plan(grid, query, &settings.learning, &mut rng, &mut deadline)?;
    let learn_ms = t0.elapsed().as_secs_f64() * 1e3;
    let (start, goal) = planner::resolve(grid, query)?;
    let mut repeats = 0u32;
    let mut optimal = None;
    let t1 = Instant::now();
    while repeats == 0 || t1.elapsed().as_secs_f64() < 1e-3 {
        optimal = reference::astar(grid, start, goal).map(|p| p.moves());
        repeats += 1;
    }
    let astar_ms = t1.elapsed().as_secs_f64() * 1e3 / repeats as f64;
    let optimal_length = optimal.ok_or_else(|| {
        CliError::new(
            "internal",
            "A* found no path where the connectivity check found one",
            1,
        )
    })?;
    Ok(Measured {
        learning: plan.learning,
        learn_ms,
        optimal_length,
        astar_ms,
        q_table_bytes: plan.q_table.bytes(),
    })
}
