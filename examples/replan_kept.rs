//! What a replan costs when the kept path is still optimal (a person walked past, off the
//! path): the floor layer checks the kept path against the robot's value and returns it, no
//! search. Timed with warm caches (replans one after another) and after 64 MiB written through
//! (as `bench --replan` times its cold A*: a robot's replan comes a second after the last, its
//! memory cold), beside the tuned A* on the same query:
//!
//! ```sh
//! cargo run --release --example replan_kept -- MAP SX SY GX GY [occupied_threshold]
//! ```
//!
//! Plans SX,SY to GX,GY, completes the goal's layer (a floor layer under the default profile),
//! then replans 200 times from cells along the first half of the path, a cell further each
//! time, with the path's rest and the last replan's layer kept (as the node keeps them), and
//! prints the median and p90 in microseconds.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::error::Error;
use std::time::Instant;
use tql_planner::core::astar;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::Monitor;
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::path::Path;
use tql_planner::core::planner::{self, Kept, Query};
use tql_planner::settings::{ParamValue, Settings};

struct Unbounded;
impl Monitor for Unbounded {
    fn should_stop(&mut self) -> bool {
        false
    }
}

const REPLANS: usize = 200;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        return Err("usage: replan_kept MAP SX SY GX GY [OCCUPIED_THRESHOLD]".into());
    }
    let map = tql_planner::io::load_map(std::path::Path::new(&args[1]))?;
    let mut settings = Settings::default();
    if let Some(t) = args.get(6) {
        settings.set("occupied_threshold", &ParamValue::Integer(t.parse()?))?;
    }
    let grid = map.to_grid(&settings.grid)?;
    grid.prepare();
    let coord = |x: &str, y: &str| -> Result<Coord, Box<dyn Error>> {
        Ok(Coord::new(x.parse()?, y.parse()?))
    };
    let query = Query {
        start: coord(&args[2], &args[3])?,
        goal: coord(&args[4], &args[5])?,
    };
    let learning = &settings.learning;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut plan = planner::plan(&grid, query, learning, &mut rng, &mut Unbounded)?;
    planner::prepare_replans(&grid, query, learning, &mut plan);
    let layer = plan
        .goal_values
        .as_mut()
        .ok_or("no value layer was built")?;
    layer.complete(&grid);
    let floor = layer.is_floor();
    let path = plan.learning.path.clone().ok_or("no path")?;
    let mut flush = vec![0u8; 64 << 20];
    let mut scratch = astar::Scratch::default();
    println!("{} cells a path, floor layer {floor}", path.cells().len());
    for cold in [false, true] {
        let (mut replan_us, mut astar_us) = (Vec::new(), Vec::new());
        // The layer each replan returns goes to the next, as the node keeps it.
        let mut layer = plan.goal_values.clone();
        for i in 0..REPLANS {
            let at = i % (path.cells().len() / 2).max(1);
            let q = Query {
                start: grid.coord(path.cells()[at]),
                goal: query.goal,
            };
            let kept = Kept {
                q_table: plan.q_table.clone(),
                change: MapChange::default(),
                previous: Some(Path::new(path.cells()[at..].to_vec())),
                fresh_work: plan.fresh_work,
                goal_values: if at == 0 {
                    plan.goal_values.clone()
                } else {
                    layer.take()
                },
                layer_change: MapChange::default(),
            };
            if cold {
                for j in (0..flush.len()).step_by(64) {
                    flush[j] = flush[j].wrapping_add(1);
                }
                std::hint::black_box(&flush);
            }
            let t = Instant::now();
            let mut replanned =
                planner::replan(&grid, q, learning, kept, &mut rng, &mut Unbounded)?;
            replan_us.push(t.elapsed().as_secs_f64() * 1e6);
            layer = replanned.goal_values.take();
            if replanned.learning.path.as_ref().map(Path::cells) != Some(&path.cells()[at..]) {
                return Err("the replan did not return the kept path".into());
            }
            let (s, g) = planner::resolve(&grid, q)?;
            let t = Instant::now();
            std::hint::black_box(astar::search(&grid, s, g, &mut scratch));
            astar_us.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let quantile = |v: &mut Vec<f64>, p: f64| {
            v.sort_by(f64::total_cmp);
            v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
        };
        println!(
            "{}: replan us median {:.2} p90 {:.2}; tuned A* right after it, us median {:.2}",
            if cold { "after a 64 MiB flush" } else { "warm" },
            quantile(&mut replan_us, 0.5),
            quantile(&mut replan_us, 0.9),
            quantile(&mut astar_us, 0.5)
        );
    }
    Ok(())
}
