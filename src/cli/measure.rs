//! One measured query: learning timed, and the tuned A* on the same query as the reference.

use super::error::CliError;
use super::setup::{Deadline, Watched};
use crate::core::astar;
use crate::core::episodes::EpisodeView;
use crate::core::episodes::Learning;
use crate::core::grid::Grid;
use crate::core::planner::{self, Query};
use crate::core::qtable::QTable;
use crate::core::reference;
use crate::settings::Settings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// A learned query and its reference.
#[derive(Clone, Debug)]
pub struct Measured {
    /// The query measured.
    pub query: Query,
    /// What learning did.
    pub learning: Learning,
    /// Wall time of learning, timed as the A* is: the mean over repeats of the whole plan (a
    /// fresh table each time, the same seed) until at least a millisecond has passed. A plan of
    /// a millisecond or more runs once; a watched plan always does.
    pub learn_ms: f64,
    /// Wall time of the first of those runs alone.
    pub learn_ms_first: f64,
    /// Cost of the learned path (cells; move lengths times cost factors).
    pub path_cost: Option<f64>,
    /// Cost of the tuned A*'s path: the optimum.
    pub optimal_cost: f64,
    /// Moves of the tuned A*'s path.
    pub optimal_length: usize,
    /// Cells the tuned A* expanded.
    pub astar_expanded: usize,
    /// Wall time of one tuned A* search (averaged over repeats to at least a millisecond).
    pub astar_ms: f64,
    /// Wall time of one search of the generic (`pathfinding` crate) A*, the cross-check.
    pub generic_astar_ms: f64,
    /// Bytes of the Q-table.
    pub q_table_bytes: usize,
}

impl Measured {
    /// Whether the learned path costs the optimum (to 1e-6 relative).
    pub fn optimal(&self) -> bool {
        self.path_cost
            .is_some_and(|c| (c - self.optimal_cost).abs() <= 1e-6 * self.optimal_cost.max(1.0))
    }
}

/// Bytes written between timed runs so that each starts with cold caches (twice the L3 of
/// common machines): a request comes after the robot drove for a while, not right after
/// another search.
pub(super) const FLUSH_BYTES: usize = 64 << 20;

/// Evicts the caches by writing `scratch` through.
pub(super) fn flush(scratch: &mut [u8]) {
    for (i, b) in scratch.iter_mut().enumerate().step_by(64) {
        *b = b.wrapping_add(i as u8);
    }
    std::hint::black_box(&scratch);
}

/// Times `f` over repeats until at least a millisecond has passed; the mean and the last result.
pub(super) fn timed<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let t = Instant::now();
    let mut repeats = 1u32;
    let mut out = f();
    while t.elapsed().as_secs_f64() < 1e-3 {
        out = f();
        repeats += 1;
    }
    (t.elapsed().as_secs_f64() * 1e3 / repeats as f64, out)
}

/// Learns `query` with `settings` and times the tuned A* on it (with `scratch`, kept by the
/// caller between queries as a planner keeps it), cross-checked by the generic A*.
pub fn measure(
    grid: &Grid,
    query: Query,
    settings: &Settings,
    scratch: &mut astar::Scratch,
) -> Result<Measured, CliError> {
    measure_watched(grid, query, settings, scratch, None).map(|(m, _)| m)
}

/// [`measure`], showing each episode to `view` (the live view); also returns the final table.
pub fn measure_watched(
    grid: &Grid,
    query: Query,
    settings: &Settings,
    scratch: &mut astar::Scratch,
    view: Option<&mut dyn FnMut(&EpisodeView<'_>)>,
) -> Result<(Measured, QTable), CliError> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut monitor = Watched {
        deadline: Deadline::after(settings.time_budget_s),
        view,
    };
    let watched = monitor.view.is_some();
    let t0 = Instant::now();
    let mut plan = planner::plan(grid, query, &settings.learning, &mut rng, &mut monitor)?;
    let learn_ms_first = t0.elapsed().as_secs_f64() * 1e3;
    // Timed as the A* below: short plans are repeated, so that both figures of a ratio are
    // means over warm runs and neither is one run's timer noise or cold caches.
    let mut repeats = 1u32;
    while !watched && t0.elapsed().as_secs_f64() < 1e-3 {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let mut monitor = Watched {
            deadline: Deadline::after(settings.time_budget_s),
            view: None,
        };
        planner::plan(grid, query, &settings.learning, &mut rng, &mut monitor)?;
        repeats += 1;
    }
    let learn_ms = t0.elapsed().as_secs_f64() * 1e3 / repeats as f64;
    // Out of (and into) the inscribed band first, when an end is there; A* between the ends.
    let path_cost = plan.drive_escapes(grid);
    let (start, goal, escapes) = planner::resolve_escaping(grid, query, &settings.learning)?;
    let (astar_ms, found) = timed(|| astar::search(grid, start, goal, scratch));
    let found = found.ok_or_else(|| {
        CliError::new(
            "internal",
            "A* found no path where the connectivity check found one",
            1,
        )
    })?;
    let (generic_astar_ms, generic) = timed(|| reference::astar(grid, start, goal));
    let generic_cost = generic.map_or(f64::INFINITY, |p| p.cost(grid));
    if (generic_cost - found.cost).abs() > 1e-6 * found.cost.max(1.0) {
        return Err(CliError::new(
            "internal",
            format!(
                "the tuned A* ({}) and the generic A* ({generic_cost}) disagree on the optimum",
                found.cost
            ),
            1,
        ));
    }
    let measured = Measured {
        query,
        path_cost,
        learning: plan.learning,
        learn_ms,
        learn_ms_first,
        optimal_cost: found.cost + escapes.cost(),
        optimal_length: found.path.moves() + escapes.moves(),
        astar_expanded: found.expanded,
        astar_ms,
        generic_astar_ms,
        q_table_bytes: plan.q_table.bytes(),
    };
    Ok((measured, plan.q_table))
}

/// The `p` quantile (nearest rank) of `values`.
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}
