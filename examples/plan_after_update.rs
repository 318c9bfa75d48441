//! What a plan costs on a grid that has just replaced the one before it, with and without the
//! learning scratch handed on (`Grid::succeed`, `Grid::adopt_scratch`), as the node plans
//! after each map update:
//!
//! ```sh
//! tql_planner bench --map MAP --queries 20 --seed 1 --methods tql_rwkt --json [--set occupied_threshold=99] > B.json
//! cargo run --release --example plan_after_update -- MAP B.json [occupied_threshold]
//! ```
//!
//! Reads the queries of a `bench --json` output, plans each on a freshly built grid of MAP
//! without and with the scratch of the grid before, and prints the median and p95 in ms.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::error::Error;
use std::time::Instant;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::Monitor;
use tql_planner::core::planner::{self, Query};
use tql_planner::settings::{ParamValue, Settings};

struct Unbounded;
impl Monitor for Unbounded {
    fn should_stop(&mut self) -> bool {
        false
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(map_path), Some(bench_json)) = (args.get(1), args.get(2)) else {
        return Err("usage: plan_after_update MAP BENCH.json [OCCUPIED_THRESHOLD]".into());
    };
    let map = tql_planner::io::load_map(std::path::Path::new(map_path))?;
    let mut settings = Settings::default();
    if let Some(t) = args.get(3) {
        settings.set("occupied_threshold", &ParamValue::Integer(t.parse()?))?;
    }
    let bench: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(bench_json)?)?;
    let queries: Vec<Query> =
        serde_json::from_value::<Vec<[[i64; 2]; 2]>>(bench["queries"].clone())?
            .into_iter()
            .map(|[s, g]| Query {
                start: Coord::new(s[0], s[1]),
                goal: Coord::new(g[0], g[1]),
            })
            .collect();
    if queries.is_empty() {
        return Err("no queries in the bench output".into());
    }
    let before = map.to_grid(&settings.grid)?;
    before.prepare();
    let _ = planner::plan(
        &before,
        queries[0],
        &settings.learning,
        &mut ChaCha8Rng::seed_from_u64(1),
        &mut Unbounded,
    );
    let (mut without, mut with) = (Vec::new(), Vec::new());
    for q in &queries {
        for handed_on in [false, true] {
            let grid = map.to_grid(&settings.grid)?;
            grid.prepare();
            if handed_on {
                grid.adopt_scratch(&before);
            }
            let t = Instant::now();
            let _ = planner::plan(
                &grid,
                *q,
                &settings.learning,
                &mut ChaCha8Rng::seed_from_u64(1),
                &mut Unbounded,
            );
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if handed_on {
                with.push(ms);
                before.adopt_scratch(&grid);
            } else {
                without.push(ms);
            }
        }
    }
    let quantile = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
    };
    println!(
        "{} cells, {} queries: plan ms on a new grid without the scratch median {:.3} p95 {:.3}; with it handed on median {:.3} p95 {:.3}",
        before.len(),
        queries.len(),
        quantile(&mut without, 0.5),
        quantile(&mut without, 0.95),
        quantile(&mut with, 0.5),
        quantile(&mut with, 0.95)
    );
    Ok(())
}
