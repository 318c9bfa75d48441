//! `tql_planner bench --day`: a warehouse day. N stations (random free cells at least 2 m
//! apart, all joined), R robots each starting at one; each request sends the next robot (in
//! turn) from where it stands to a random other station. Each request is planned by the
//! learner with the goal-value cache ([`crate::core::value_cache`]) and by a fresh tuned A* on
//! the same map, one after the other on this thread; with `--people K`, K people walk for a
//! second between requests and every cached goal takes the change in (timed apart: it is work
//! the node does when a costmap update arrives, not when a request does).
//!
//! # Interpretations
//!
//! - **Scale.** A map without one (Moving AI's 1 m placeholder) is read at the people bench's
//!   [`super::people::UNSCALED_RESOLUTION`] m a cell, for the stations' 2 m apart.
//! - **Timed.** A request's time is the whole planner call (the cache's entry taken, the plan
//!   or replan, the values put back); A* is timed as the other benches time it (repeated to a
//!   millisecond, warm caches).

use super::args::BenchArgs;
use super::error::CliError;
use super::measure::{flush, FLUSH_BYTES};
use super::measure::{percentile, timed};
use super::people::{World, UNSCALED_RESOLUTION};
use super::setup::Deadline;
use crate::core::astar;
use crate::core::cell::CellId;
use crate::core::episodes::Unmonitored;
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::core::planner::{self, Query, KEEP_TOLERANCE};
use crate::core::reference;
use crate::core::value_cache::{CachedGoal, ValueCache};
use crate::settings::Settings;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::Instant;

/// Metres between stations at least.
const STATION_SPACING_M: f64 = 2.0;

/// Draws of a station before giving up.
const STATION_TRIES: usize = 100_000;

/// One request of the day.
#[derive(Clone, Debug)]
struct Request {
    robot: usize,
    to_station: usize,
    /// The request's cells (the robot's station, the goal station).
    query: Query,
    /// The goal was cached when the request came.
    cached: bool,
    /// The first request to this station of the day.
    cold: bool,
    ms: f64,
    astar_ms: f64,
    /// A* once, from cold caches as the request ran.
    astar_cold_ms: f64,
    astar_expanded: usize,
    /// Cells the value layer processed (0 for a plan without it).
    processed: u64,
    /// Time and cells of completing the goal's values after the request (between requests).
    idle_ms: f64,
    completed: u64,
    optimal: bool,
    fell_back: bool,
    bytes: usize,
}

/// `n` stations on free cells of `grid`, pairwise at least `spacing` cells apart and joined to
/// the first.
fn stations(
    grid: &Grid,
    n: usize,
    spacing: f64,
    rng: &mut impl Rng,
) -> Result<Vec<CellId>, CliError> {
    let mut out: Vec<CellId> = Vec::new();
    for _ in 0..STATION_TRIES {
        if out.len() == n {
            break;
        }
        let c = CellId(rng.random_range(0..grid.len() as u32));
        if grid.is_blocked(c) {
            continue;
        }
        let at = grid.coord(c);
        let far = out.iter().all(|&s| {
            let p = grid.coord(s);
            (((p.x - at.x).pow(2) + (p.y - at.y).pow(2)) as f64).sqrt() >= spacing
        });
        if far
            && out
                .first()
                .is_none_or(|&f| reference::reachable(grid, f, c))
        {
            out.push(c);
        }
    }
    if out.len() < n.max(2) {
        return Err(CliError::usage(format!(
            "found only {} of {n} stations on free cells at least {STATION_SPACING_M} m apart",
            out.len()
        )));
    }
    Ok(out)
}

/// Runs the day and reports a table and JSON.
pub fn run(
    args: &BenchArgs,
    settings: &Settings,
    map: &OccupancyMap,
    base: &Grid,
) -> Result<(Value, String), CliError> {
    let resolution = if map.resolution >= 0.5 {
        UNSCALED_RESOLUTION
    } else {
        map.resolution
    };
    if args.robots == 0 || args.requests == 0 {
        return Err(CliError::usage(
            "--robots and --requests must be at least 1",
        ));
    }
    // A static day's grid, for a grid planner run beside it (`tests/tools/navfn_side.py --day`);
    // with people the grid changes every second.
    if let Some(path) = &args.export_grid {
        if args.people > 0 {
            return Err(CliError::usage(
                "--export-grid with --day needs a static map (--people 0)",
            ));
        }
        super::grid_export::write(base, path)?;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0xda7);
    let spacing = STATION_SPACING_M / resolution;
    let stations = stations(base, args.stations, spacing, &mut rng)?;
    let mut robots: Vec<usize> = (0..args.robots).map(|r| r % stations.len()).collect();
    let learning = &settings.learning;
    let mut cache = ValueCache::new(settings.value_cache_bytes as usize);
    cache.set_max_goals(settings.value_cache_goals as usize);
    cache.set_floor_values(settings.learning.replan_floor_values);
    cache.set_floor_map(settings.value_cache_floor_map);
    cache.set_take_in(settings.value_cache_take_in.then_some(learning.r_b));
    let mut scratch = astar::Scratch::default();
    let mut grid = Arc::new(base.clone());
    grid.prepare();
    let mut world = (args.people > 0)
        .then(|| World::new(base, resolution, settings, args.people, &stations, &mut rng));
    let mut asked = vec![false; stations.len()];
    let mut requests: Vec<Request> = Vec::new();
    let mut absorb_ms = Vec::new();
    let mut skipped = 0usize;
    let mut flushed = vec![0u8; FLUSH_BYTES];
    // Untimed warm-up: per-cell memory allocated once, as when a map arrives.
    {
        let q = Query {
            start: grid.coord(stations[0]),
            goal: grid.coord(stations[1]),
        };
        let mut warm = ChaCha8Rng::seed_from_u64(settings.seed);
        let _ = planner::plan(&grid, q, learning, &mut warm, &mut Unmonitored);
    }
    for i in 0..args.requests {
        if let Some(w) = world.as_mut() {
            if let Some(next) = w.second(base, &stations, &mut rng) {
                let next = Arc::new(next);
                let t0 = Instant::now();
                let change = MapChange::between(&grid, &next)
                    .map_err(|e| CliError::new("internal", e.to_string(), 1))?;
                next.prepare();
                next.adopt_scratch(&grid);
                cache.absorb(&next, Some((&grid, &change)));
                absorb_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                grid = next;
            }
        }
        let robot = i % robots.len();
        let from = robots[robot];
        let mut to = rng.random_range(0..stations.len() - 1);
        if to >= from {
            to += 1;
        }
        let query = Query {
            start: grid.coord(stations[from]),
            goal: grid.coord(stations[to]),
        };
        let mut plan_rng = ChaCha8Rng::seed_from_u64(settings.seed + i as u64);
        let mut deadline = Deadline::after(settings.time_budget_s);
        let cached = cache.contains(query.goal);
        flush(&mut flushed);
        let t0 = Instant::now();
        let kept = cache.take(query.goal).and_then(|e| e.into_kept(&grid).ok());
        let plan = match kept {
            Some(k) => planner::replan(&grid, query, learning, k, &mut plan_rng, &mut deadline),
            None => planner::plan(&grid, query, learning, &mut plan_rng, &mut deadline),
        };
        let Ok(mut plan) = plan else {
            skipped += 1;
            continue;
        };
        let path_cost = plan.drive_escapes(&grid);
        let processed = plan.repair.as_ref().map_or(0, |r| r.work);
        let fell_back = plan.repair.as_ref().is_some_and(|r| r.fell_back);
        cache.put(CachedGoal::of_plan(Arc::clone(&grid), query.goal, plan));
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        // Between requests (the robot drives): the goal's values for the whole map.
        let t0 = Instant::now();
        let completed = if settings.value_cache_complete {
            cache.complete(query.goal).unwrap_or(0)
        } else {
            0
        };
        let idle_ms = t0.elapsed().as_secs_f64() * 1e3;
        let (s, g) = planner::resolve(&grid, query)?;
        flush(&mut flushed);
        let t0 = Instant::now();
        let _ = std::hint::black_box(astar::search(&grid, s, g, &mut scratch));
        let astar_cold_ms = t0.elapsed().as_secs_f64() * 1e3;
        let (astar_ms, found) = timed(|| astar::search(&grid, s, g, &mut scratch));
        let Some(found) = found else {
            skipped += 1;
            continue;
        };
        let optimal = path_cost
            .is_some_and(|c| (c - found.cost).abs() <= KEEP_TOLERANCE * found.cost.max(1.0));
        requests.push(Request {
            robot,
            to_station: to,
            query,
            cached,
            cold: !asked[to],
            ms,
            astar_ms,
            astar_cold_ms,
            astar_expanded: found.expanded,
            processed,
            idle_ms,
            completed,
            optimal,
            fell_back,
            bytes: cache.bytes(),
        });
        asked[to] = true;
        robots[robot] = to;
    }
    Ok(report(
        args,
        &requests,
        &absorb_ms,
        &cache,
        stations.len(),
        skipped,
    ))
}

/// Median, p95 and the ratio of sums of `ms / astar_ms` over `rows`.
fn ratios(rows: &[&Request]) -> Value {
    let r: Vec<f64> = rows.iter().map(|q| q.ms / q.astar_ms.max(1e-9)).collect();
    let cold: Vec<f64> = rows
        .iter()
        .map(|q| q.ms / q.astar_cold_ms.max(1e-9))
        .collect();
    let (ms, astar): (f64, f64) = rows
        .iter()
        .fold((0.0, 0.0), |(a, b), q| (a + q.ms, b + q.astar_ms));
    json!({
        "requests": rows.len(),
        "median_over_fresh_astar": percentile(&r, 0.5),
        "p95_over_fresh_astar": percentile(&r, 0.95),
        "total_over_fresh_astar": (astar > 0.0).then(|| ms / astar),
        "median_over_cold_astar": percentile(&cold, 0.5),
        "p95_over_cold_astar": percentile(&cold, 0.95),
        "optimal_share": if rows.is_empty() { 1.0 } else {
            rows.iter().filter(|q| q.optimal).count() as f64 / rows.len() as f64
        },
    })
}

fn report(
    args: &BenchArgs,
    requests: &[Request],
    absorb_ms: &[f64],
    cache: &ValueCache,
    stations: usize,
    skipped: usize,
) -> (Value, String) {
    let all: Vec<&Request> = requests.iter().collect();
    let warm: Vec<&Request> = requests.iter().filter(|q| !q.cold).collect();
    let cold: Vec<&Request> = requests.iter().filter(|q| q.cold).collect();
    let hits = requests.iter().filter(|q| q.cached).count();
    let max_bytes = requests.iter().map(|q| q.bytes).max().unwrap_or(0);
    // All the planner's work over the fresh A*'s: requests, completions between them, and the
    // people's updates taken into the cache.
    let astar: f64 = requests.iter().map(|q| q.astar_ms).sum();
    let planner: f64 =
        requests.iter().map(|q| q.ms + q.idle_ms).sum::<f64>() + absorb_ms.iter().sum::<f64>();
    let cpu_ratio = (astar > 0.0).then(|| planner / astar);
    let summary = json!({
        "stations": stations,
        "robots": args.robots,
        "requests": args.requests,
        "people": args.people,
        "skipped": skipped,
        "cache_hits": hits,
        "fell_back": requests.iter().filter(|q| q.fell_back).count(),
        "cache_bytes_max": max_bytes,
        "cache_bytes_end": cache.bytes(),
        "cache_budget": cache.budget(),
        "cache_goals_end": cache.len(),
        "cache_dropped": cache.dropped(),
        "bytes_per_cached_goal": (!cache.is_empty()).then(|| cache.bytes() / cache.len()),
        "day": ratios(&all),
        "after_first_to_each_station": ratios(&warm),
        "first_to_each_station": ratios(&cold),
        "absorb_ms_median": percentile(absorb_ms, 0.5),
        "absorb_ms_p95": percentile(absorb_ms, 0.95),
        "absorb_ms_total": absorb_ms.iter().sum::<f64>(),
        "learner_ms_total": requests.iter().map(|q| q.ms).sum::<f64>(),
        "completion_ms_total": requests.iter().map(|q| q.idle_ms).sum::<f64>(),
        "completions": requests.iter().filter(|q| q.completed > 0).count(),
        "cpu_total_over_fresh_astar": cpu_ratio,
        "astar_ms_total": requests.iter().map(|q| q.astar_ms).sum::<f64>(),
        "astar_expanded_median": percentile(
            &requests.iter().map(|q| q.astar_expanded as f64).collect::<Vec<_>>(), 0.5),
        "processed_median_after_first": percentile(
            &warm.iter().map(|q| q.processed as f64).collect::<Vec<_>>(), 0.5),
    });
    let per_request: Vec<Value> = requests
        .iter()
        .map(|q| {
            json!({
                "robot": q.robot, "to_station": q.to_station, "cached": q.cached, "cold": q.cold,
                "start": [q.query.start.x, q.query.start.y], "goal": [q.query.goal.x, q.query.goal.y],
                "ms": q.ms, "astar_ms": q.astar_ms, "astar_cold_ms": q.astar_cold_ms, "astar_expanded": q.astar_expanded,
                "processed": q.processed, "idle_ms": q.idle_ms, "completed": q.completed,
                "optimal": q.optimal, "fell_back": q.fell_back,
                "cache_bytes": q.bytes,
            })
        })
        .collect();
    let row = |name: &str, v: &Value| {
        let f = |k: &str| v[k].as_f64().map_or("-".to_string(), |x| format!("{x:.3}"));
        format!(
            "{name:<24} {:>5} {:>9} {:>9} {:>9} {:>10} {:>10} {:>8}\n",
            v["requests"],
            f("median_over_fresh_astar"),
            f("p95_over_fresh_astar"),
            f("total_over_fresh_astar"),
            f("median_over_cold_astar"),
            f("p95_over_cold_astar"),
            f("optimal_share"),
        )
    };
    let mut table = format!(
        "{:<24} {:>5} {:>9} {:>9} {:>9} {:>10} {:>10} {:>8}\n",
        "requests",
        "n",
        "med_x_A*",
        "p95_x_A*",
        "sum_x_A*",
        "med_x_coldA*",
        "p95_x_coldA*",
        "optimal"
    );
    table += &row("whole day", &summary["day"]);
    table += &row("first to each station", &summary["first_to_each_station"]);
    table += &row("after the first", &summary["after_first_to_each_station"]);
    table += &format!(
        "cache: {hits} hits of {}, {} goals, {} bytes at the end ({} max, budget {}), {} dropped\n",
        requests.len(),
        cache.len(),
        cache.bytes(),
        max_bytes,
        cache.budget(),
        cache.dropped()
    );
    table += &format!(
        "between requests: {} goals completed in {:.1} ms; all the planner's time (requests, completions, updates) {:.3}x the fresh A*'s\n",
        summary["completions"],
        summary["completion_ms_total"].as_f64().unwrap_or(0.0),
        summary["cpu_total_over_fresh_astar"].as_f64().unwrap_or(f64::NAN),
    );
    if !absorb_ms.is_empty() {
        table += &format!(
            "people updates taken into the cache: median {:.3} ms, p95 {:.3} ms, {:.1} ms in all\n",
            percentile(absorb_ms, 0.5).unwrap_or(0.0),
            percentile(absorb_ms, 0.95).unwrap_or(0.0),
            absorb_ms.iter().sum::<f64>()
        );
    }
    (json!({ "day": summary, "per_request": per_request }), table)
}
