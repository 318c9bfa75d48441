//! `tql_planner bench --replan`: for each query, learn it, move the robot part of the way along
//! the path, change the map ahead of it ([`super::map_changes`]), and replan three ways on the
//! changed map: with the kept Q-table (the transfer), with a fresh learner, and with the tuned
//! A* from scratch. Times are taken on one thread, one after the other, for the same query.

use super::args::BenchArgs;
use super::error::CliError;
use super::map_changes::{change_ahead, ChangeKind};
use super::measure::percentile;
use super::replan_measure::{complete_between, measure, prepare, Replan};
use super::setup::Deadline;
use crate::core::astar;
use crate::core::episodes::Unmonitored;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::core::planner::{self, Kept, Query};
use crate::settings::Settings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use std::time::Instant;

/// Fractions of the path the robot has driven when the map changes.
const FRACTIONS: [f64; 3] = [0.1, 0.3, 0.6];

/// Runs the replanning benchmark over `queries` and reports a table and JSON.
pub fn run(
    args: &BenchArgs,
    settings: &Settings,
    map: &OccupancyMap,
    grid: &Grid,
    queries: &[Query],
) -> Result<(Value, String), CliError> {
    let kinds = parse_kinds(args.changes.as_deref())?;
    grid.prepare();
    let mut scratch = astar::Scratch::default();
    let mut by_kind: Vec<(ChangeKind, Vec<Replan>, usize)> =
        kinds.iter().map(|&k| (k, Vec::new(), 0)).collect();
    let learning = &settings.learning;
    let mut prepared: Vec<f64> = Vec::new();
    let mut completed: Vec<f64> = Vec::new();
    // Untimed warm-up: per-cell memory allocated once, as when a map arrives.
    if let Some(&q) = queries.first() {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let _ = planner::plan(grid, q, learning, &mut rng, &mut Unmonitored);
    }
    for (qi, &query) in queries.iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let mut deadline = Deadline::after(settings.time_budget_s);
        let Ok(mut first) = planner::plan(grid, query, learning, &mut rng, &mut deadline) else {
            for entry in by_kind.iter_mut() {
                entry.2 += FRACTIONS.len();
            }
            continue;
        };
        let Some(path) = first.learning.path.clone() else {
            continue;
        };
        let previous = first.learning.converged().then(|| path.clone());
        prepared.extend(prepare(grid, query, settings, &mut first, &mut scratch));
        completed.extend(complete_between(grid, settings, &mut first, None));
        for (fi, &f) in FRACTIONS.iter().enumerate() {
            let at = (f * (path.cells().len() - 1) as f64).floor() as usize;
            for (ki, entry) in by_kind.iter_mut().enumerate() {
                let kind = entry.0;
                let mut change_rng = ChaCha8Rng::seed_from_u64(
                    settings.seed ^ ((qi * 16 + fi * 4 + ki) as u64) << 20,
                );
                let multiplier = settings.grid.cost_travel_multiplier;
                let Some(changed) =
                    change_ahead(grid, path.cells(), at, kind, multiplier, &mut change_rng)
                else {
                    entry.2 += 1;
                    continue;
                };
                let t0 = Instant::now();
                let change = MapChange::between(grid, &changed)
                    .map_err(|e| CliError::new("internal", e.to_string(), 1))?;
                // The map intake as the node runs it (the scratch's move is a pointer's).
                changed.succeed(grid, &change);
                let intake_ms = t0.elapsed().as_secs_f64() * 1e3;
                let robot = grid.coord(path.cells()[at]);
                let q = Query {
                    start: robot,
                    goal: query.goal,
                };
                let kept = Kept {
                    q_table: first.q_table.clone(),
                    change: change.clone(),
                    previous: previous.clone(),
                    fresh_work: first.fresh_work,
                    goal_values: first.goal_values.clone(),
                    layer_change: MapChange::default(),
                };
                let measured = measure(
                    &changed,
                    q,
                    kept,
                    &change,
                    intake_ms,
                    settings,
                    &mut scratch,
                )?;
                grid.adopt_scratch(&changed);
                match measured {
                    Some((replan, _)) => entry.1.push(replan),
                    None => entry.2 += 1,
                }
            }
        }
    }
    let mut rows = Vec::new();
    let mut table = String::from(TABLE_HEADER);
    for (kind, runs, skipped) in &by_kind {
        let (row, line) = summarize(args, kind.name(), runs, *skipped);
        table.push_str(&line);
        rows.push(row);
    }
    if kinds_people(args.changes.as_deref()) {
        for k in super::people::COUNTS {
            let run = super::people::run(settings, map, grid, queries, k)?;
            let (mut row, line) = summarize(args, "people", &run.replans, run.skipped);
            row["people"] = json!(k);
            row["prepare_over_fresh_astar"] = prepare_row(&run.built);
            row["completion_ms"] = completion_row(&run.completed);
            table.push_str(&line.replacen("people  ", &format!("people{k:<2}"), 1));
            rows.push(row);
        }
    }
    let report = json!({
        "prepare_over_fresh_astar": prepare_row(&prepared),
        "completion_ms": completion_row(&completed),
        "rows": rows,
        "map": args.learn.map.display().to_string(),
        "queries": queries.len(),
        "fractions": FRACTIONS,
        "seed": settings.seed,
        "method": settings.learning.method.name(),
        "replan_repair": settings.learning.replan_repair,
    });
    Ok((report, table))
}

fn parse_kinds(list: Option<&str>) -> Result<Vec<ChangeKind>, CliError> {
    match list {
        None => Ok(ChangeKind::ALL.to_vec()),
        Some(l) => l
            .split(',')
            .filter(|n| n.trim() != "people")
            .map(|n| {
                ChangeKind::from_name(n.trim()).ok_or_else(|| {
                    CliError::usage(format!(
                        "--changes: unknown change '{}' (expected appear, cost, remove or people)",
                        n.trim()
                    ))
                })
            })
            .collect(),
    }
}

/// The table's header line.
const TABLE_HEADER: &str = "change   replans  skipped  conv  optimal  fallbacks  med_x_astar  p95_x_astar  med_x_warm  med_x_learner  med_ms  astar_ms  tested/expanded  episodes (fresh)\n";

/// Median and p95 of the layer builds' time over A*'s (`replan_goal_values`), and how many.
fn prepare_row(ratios: &[f64]) -> Value {
    json!({
        "builds": ratios.len(),
        "median": percentile(ratios, 0.5),
        "p95": percentile(ratios, 0.95),
    })
}

/// Median and p95 of the layers' completions between requests in ms
/// (`value_cache_complete`), and how many.
fn completion_row(ms: &[f64]) -> Value {
    json!({
        "completions": ms.len(),
        "median": percentile(ms, 0.5),
        "p95": percentile(ms, 0.95),
    })
}

/// The JSON row and the table line of one change kind's replans.
pub(super) fn summarize(
    args: &BenchArgs,
    name: &str,
    runs: &[Replan],
    skipped: usize,
) -> (Value, String) {
    let ratio = |f: fn(&Replan) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    let over_astar = ratio(|r| r.transfer_ms / r.astar_once_ms.max(1e-6));
    let over_warm_astar = ratio(|r| r.transfer_ms / r.astar_ms.max(1e-6));
    let over_cold_astar = ratio(|r| r.transfer_ms / r.astar_cold_ms.max(1e-6));
    // The transfer's whole work for the change and the replan, against A*'s search.
    let with_take_in = ratio(|r| (r.take_in_ms + r.transfer_ms) / r.astar_once_ms.max(1e-6));
    let over_learner = ratio(|r| r.transfer_ms / r.fresh_learner_ms.max(1e-6));
    let share = |f: fn(&Replan) -> bool| {
        if runs.is_empty() {
            0.0
        } else {
            runs.iter().filter(|r| f(r)).count() as f64 / runs.len() as f64
        }
    };
    let converged: Vec<&Replan> = runs.iter().filter(|r| r.converged).collect();
    let optimal_share = if converged.is_empty() {
        0.0
    } else {
        converged.iter().filter(|r| r.optimal).count() as f64 / converged.len() as f64
    };
    let med = |f: fn(&Replan) -> f64| percentile(&ratio(f), 0.5);
    let mut row = json!({
        "map": args.learn.map.display().to_string(),
        "change": name,
        "replans": runs.len(),
        "skipped": skipped,
        "converged_share": share(|r| r.converged),
        "optimal_share": optimal_share,
        "fallbacks": runs.iter().filter(|r| r.fell_back).count(),
        "median_over_fresh_astar": percentile(&over_astar, 0.5),
        "p95_over_fresh_astar": percentile(&over_astar, 0.95),
        "median_over_cold_astar": percentile(&over_cold_astar, 0.5),
        "p95_over_cold_astar": percentile(&over_cold_astar, 0.95),
        "median_over_warm_astar": percentile(&over_warm_astar, 0.5),
        "p95_over_warm_astar": percentile(&over_warm_astar, 0.95),
        "median_over_fresh_learner": percentile(&over_learner, 0.5),
        "p95_over_fresh_learner": percentile(&over_learner, 0.95),
        "median_transfer_ms": med(|r| r.transfer_ms),
        "median_fresh_learner_ms": med(|r| r.fresh_learner_ms),
        "median_astar_ms": med(|r| r.astar_once_ms),
        "median_warm_astar_ms": med(|r| r.astar_ms),
        "median_intake_ms": med(|r| r.intake_ms),
        "median_take_in_ms": med(|r| r.take_in_ms),
        "p95_take_in_ms": percentile(&ratio(|r| r.take_in_ms), 0.95),
        "median_with_take_in_over_fresh_astar": percentile(&with_take_in, 0.5),
        "p95_with_take_in_over_fresh_astar": percentile(&with_take_in, 0.95),
        "median_transfer_cells_tested": med(|r| r.transfer_tested as f64),
        "median_fresh_learner_cells_tested": med(|r| r.fresh_tested as f64),
        "median_astar_expanded": med(|r| r.astar_expanded as f64),
        "median_transfer_episodes": med(|r| r.transfer_episodes as f64),
        "median_fresh_learner_episodes": med(|r| r.fresh_episodes as f64),
        "transfer_episodes": runs.iter().map(|r| r.transfer_episodes as u64).sum::<u64>(),
        "fresh_learner_episodes": runs.iter().map(|r| r.fresh_episodes as u64).sum::<u64>(),
        "median_reused_cells": med(|r| r.reused_cells as f64),
        "median_changed_cells": med(|r| r.changed_cells as f64),
    });
    let kept_optimal = runs.iter().filter(|r| r.kept_optimal == Some(true)).count();
    let kept_worse = runs
        .iter()
        .filter(|r| r.kept_optimal == Some(false))
        .count();
    row["flips"] = json!(runs.iter().filter(|r| r.flip).count());
    row["median_deferred"] = json!(percentile(
        &runs.iter().map(|r| r.deferred as f64).collect::<Vec<f64>>(),
        0.5
    ));
    row["max_deferred"] = json!(runs.iter().map(|r| r.deferred).max().unwrap_or(0));
    row["kept_path_optimal"] = json!(kept_optimal);
    row["kept_path_worse"] = json!(kept_worse);
    row["fell_back_share"] = json!(share(|r| r.fell_back));
    row["work_over_bound_max"] = json!(runs
        .iter()
        .filter(|r| r.bound != u64::MAX && r.bound > 0)
        .map(|r| r.work as f64 / r.bound as f64)
        .fold(0.0, f64::max));
    let f = |k: &str| row[k].as_f64().unwrap_or(f64::NAN);
    let line = format!(
        "{:<8} {:>7} {:>8} {:>5.2} {:>8.2} {:>10} {:>12.3} {:>12.3} {:>11.3} {:>14.3} {:>7.2} {:>9.2} {:>8.0}/{:<8.0} {:>6.0} ({:.0})\n",
        name,
        runs.len(),
        skipped,
        f("converged_share"),
        f("optimal_share"),
        row["fallbacks"],
        f("median_over_fresh_astar"),
        f("p95_over_fresh_astar"),
        f("median_over_warm_astar"),
        f("median_over_fresh_learner"),
        f("median_transfer_ms"),
        f("median_astar_ms"),
        f("median_transfer_cells_tested"),
        f("median_astar_expanded"),
        f("transfer_episodes"),
        f("fresh_learner_episodes"),
    );
    (row, line)
}

/// Whether `--changes` asks for the people runs (`people`; not among the defaults, which
/// are the single changes).
fn kinds_people(list: Option<&str>) -> bool {
    list.is_some_and(|l| l.split(',').any(|n| n.trim() == "people"))
}
