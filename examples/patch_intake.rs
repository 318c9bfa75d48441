//! What a costmap patch costs the node's map intake, built whole and compared
//! (`OccupancyMap::to_grid`, `MapChange::between`) against over the patch alone
//! (`Grid::patched`), each followed by `Grid::succeed`:
//!
//! ```sh
//! cargo run --release --example patch_intake -- COSTMAP.yaml SIDE
//! ```
//!
//! COSTMAP is a `tql_planner costmap` output (planned with `occupied_threshold` 99); each of
//! 20 patches of SIDE x SIDE cells turns costs below 50 into 80 and the rest into 10, raising
//! and lowering cells at once. Prints the median and the largest of each, in ms.

use std::error::Error;
use std::time::Instant;
use tql_planner::core::grid::change::MapChange;
use tql_planner::core::grid::CellRect;
use tql_planner::settings::{ParamValue, Settings};

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(side)) = (args.get(1), args.get(2)) else {
        return Err("usage: patch_intake COSTMAP.yaml SIDE".into());
    };
    let side: u32 = side.parse()?;
    let map = tql_planner::io::load_map(std::path::Path::new(path))?;
    let mut settings = Settings::default();
    settings.set("occupied_threshold", &ParamValue::Integer(99))?;
    let old = map.to_grid(&settings.grid)?;
    old.prepare();
    let (w, h) = (map.width, map.height);
    if side == 0 || side >= w || side >= h {
        return Err(format!("SIDE must be between 1 and the map's sides ({w}x{h})").into());
    }
    let (mut whole, mut patched) = (Vec::new(), Vec::new());
    for k in 0..20u32 {
        let (x0, y0) = ((w / 3 + k * 37) % (w - side), (h / 3 + k * 53) % (h - side));
        let mut next = map.clone();
        for y in y0..y0 + side {
            for x in x0..x0 + side {
                let i = (y * w + x) as usize;
                next.data[i] = if next.data[i] < 50 { 80 } else { 10 };
            }
        }
        let t = Instant::now();
        let built = next.to_grid(&settings.grid)?;
        let change = MapChange::between(&old, &built)?;
        built.succeed(&old, &change);
        whole.push(t.elapsed().as_secs_f64() * 1e3);
        let rect = CellRect {
            x: x0,
            y: y0,
            width: side,
            height: side,
        };
        let t = Instant::now();
        let (grid, over_patch) = old
            .patched(&next.data, &settings.grid, rect)?
            .ok_or("the patch's rectangle could not tell (costs came or went)")?;
        grid.succeed(&old, &over_patch);
        patched.push(t.elapsed().as_secs_f64() * 1e3);
        if over_patch != change {
            return Err("the patch's change is not the whole comparison's".into());
        }
    }
    whole.sort_by(f64::total_cmp);
    patched.sort_by(f64::total_cmp);
    println!(
        "{} cells, {side}x{side} patches: built whole and compared median {:.2} ms (max {:.2}); over the patch median {:.2} ms (max {:.2})",
        old.len(),
        whole[10],
        whole[19],
        patched[10],
        patched[19]
    );
    Ok(())
}
