//! The map changes `bench --replan` replans after, made ahead of a robot on its path: a wall
//! across the path, a blob of cost over it, or an obstacle near it removed.

use crate::core::cell::{CellId, Coord};
use crate::core::grid::Grid;
use crate::core::reference;
use rand::Rng;

/// A kind of map change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChangeKind {
    /// A wall of 3-9 cells across the path, 3-8 cells ahead of the robot; the goal stays reachable.
    Appear,
    /// A new obstacle's inflation: cost values falling off from 98 over 3-6 cells, on the path
    /// 3-8 cells ahead (the obstacle itself is not blocked, so every move stays open).
    Cost,
    /// The blocked cells of a 7x7 square around an obstacle cell within 6 cells of the path ahead
    /// removed, kept only if that makes the robot's cheapest way to the goal cheaper.
    Remove,
}

impl ChangeKind {
    /// All kinds, in report order.
    pub const ALL: [ChangeKind; 3] = [ChangeKind::Appear, ChangeKind::Cost, ChangeKind::Remove];

    /// The name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ChangeKind::Appear => "appear",
            ChangeKind::Cost => "cost",
            ChangeKind::Remove => "remove",
        }
    }

    /// The kind named `name`.
    pub fn from_name(name: &str) -> Option<ChangeKind> {
        ChangeKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Tries per change before giving up on a query.
const TRIES: usize = 20;

/// `grid` changed by `kind` ahead of the robot at `path[at]`, or `None` when no such change
/// fits (the path ends too soon, or every wall would cut the goal off, or no removal shortens
/// the way). `multiplier` is the cost travel multiplier cost blobs are laid under.
pub fn change_ahead(
    grid: &Grid,
    path: &[CellId],
    at: usize,
    kind: ChangeKind,
    multiplier: f64,
    rng: &mut impl Rng,
) -> Option<Grid> {
    let robot = *path.get(at)?;
    let goal = *path.last()?;
    let ahead = |rng: &mut dyn rand::RngCore| -> Option<usize> {
        let j = at + rng.random_range(3..=8);
        (j + 1 < path.len()).then_some(j)
    };
    match kind {
        ChangeKind::Appear => (0..TRIES).find_map(|_| {
            let j = ahead(rng)?;
            let wall = wall_across(grid, path, j, rng.random_range(3..=9));
            let mut g = grid.clone();
            for &c in &wall {
                if c != robot && c != goal {
                    g.set_blocked(c, true);
                }
            }
            (g.is_blocked(path[j]) && reference::reachable(&g, robot, goal)).then_some(g)
        }),
        ChangeKind::Cost => {
            let j = ahead(rng)?;
            let radius = rng.random_range(3..=6) as i64;
            let centre = grid.coord(path[j]);
            let mut values: Vec<u8> = (0..grid.len() as u32)
                .map(|i| grid.cost_value(CellId(i)))
                .collect();
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let Some(c) = grid.cell(Coord::new(centre.x + dx, centre.y + dy)) else {
                        continue;
                    };
                    let d = ((dx * dx + dy * dy) as f64).sqrt();
                    if d <= radius as f64 {
                        let v = (98.0 * (-0.5 * d).exp()).round() as u8;
                        values[c.index()] = values[c.index()].max(v);
                    }
                }
            }
            grid.with_costs(&values, multiplier.max(1.0)).ok()
        }
        ChangeKind::Remove => {
            let before = crate::core::astar::search(
                grid,
                robot,
                goal,
                &mut crate::core::astar::Scratch::default(),
            )?
            .cost;
            let seeds = blocked_near(grid, &path[at..], 6);
            (0..TRIES.min(seeds.len())).find_map(|_| {
                let seed = grid.coord(seeds[rng.random_range(0..seeds.len())]);
                let mut g = grid.clone();
                for dy in -3..=3 {
                    for dx in -3..=3 {
                        if let Some(c) = grid.cell(Coord::new(seed.x + dx, seed.y + dy)) {
                            if grid.is_blocked(c) {
                                g.set_blocked(c, false);
                            }
                        }
                    }
                }
                let after = crate::core::astar::search(
                    &g,
                    robot,
                    goal,
                    &mut crate::core::astar::Scratch::default(),
                )?
                .cost;
                (after < before - 1e-9).then_some(g)
            })
        }
    }
}

/// The cells of a wall of `length` cells through `path[j]`, across the path's direction there.
fn wall_across(grid: &Grid, path: &[CellId], j: usize, length: i64) -> Vec<CellId> {
    let (a, b) = (grid.coord(path[j - 1]), grid.coord(path[j + 1]));
    let (dx, dy) = ((b.x - a.x).signum(), (b.y - a.y).signum());
    let (px, py) = (-dy, dx);
    let centre = grid.coord(path[j]);
    let mut cells = Vec::new();
    for t in -(length / 2)..=(length - 1 - length / 2) {
        let c = Coord::new(centre.x + t * px, centre.y + t * py);
        if let Some(id) = grid.cell(c) {
            cells.push(id);
            // A diagonal wall is closed against diagonal moves through it.
            if px != 0 && py != 0 {
                if let Some(side) = grid.cell(Coord::new(c.x + px, c.y)) {
                    cells.push(side);
                }
            }
        }
    }
    cells
}

/// Blocked cells within `radius` (Chebyshev) of any cell of `path`.
fn blocked_near(grid: &Grid, path: &[CellId], radius: i64) -> Vec<CellId> {
    let mut out = Vec::new();
    for &p in path.iter().step_by(2) {
        let c = grid.coord(p);
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                if let Some(n) = grid.cell(Coord::new(c.x + dx, c.y + dy)) {
                    if grid.is_blocked(n) {
                        out.push(n);
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
