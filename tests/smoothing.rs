//! The smoothers (`core::smooth`) on the bundled ROS maps' costmaps, over many random queries:
//! what a robot is handed never stands on a blocked or inscribed cell (with inscribed cells free
//! for the planner, never on one the grid path did not already cross), starts and ends where the
//! grid path does, is no longer than it and turns back no more often; the line-of-sight
//! shortcuts never cost more; and the node's published path is one `is_path_valid` accepts.
//! The grid paths are the tuned A*'s (cost-optimal, as the learner's converged paths are).

mod common;

use common::{costmap, costmap_grid, random_queries, ROS_MAPS};
use tql_planner::core::astar;
use tql_planner::core::cell::CellId;
use tql_planner::core::escape;
use tql_planner::core::grid::{Grid, GridParams};
use tql_planner::core::maps::OccupancyMap;
use tql_planner::core::smooth::{self, Point, Smoother};

/// Random queries per map and threshold.
const QUERIES: usize = 40;

/// Each query's grid path on `grid`.
fn paths(grid: &Grid, seed: u64) -> Vec<Vec<CellId>> {
    let mut scratch = astar::Scratch::default();
    random_queries(grid, QUERIES, seed)
        .into_iter()
        .map(|(s, g)| {
            astar::search(grid, s, g, &mut scratch)
                .expect("a reachable query has a path")
                .path
                .cells()
                .to_vec()
        })
        .collect()
}

/// Whether a point stands on a cell the planner may not enter or the costmap marks inscribed
/// or lethal (read from the map's values, not through the smoother's own test).
fn on_forbidden(map: &OccupancyMap, grid: &Grid, p: Point) -> bool {
    let c = p.cell();
    match grid.cell(c) {
        None => true,
        Some(id) => grid.is_blocked(id) || map.data[id.index()] >= 99,
    }
}

#[test]
fn on_the_bundled_costmaps_no_smoothed_point_is_on_a_blocked_or_inscribed_cell_and_the_ends_stay() {
    for name in ROS_MAPS {
        let map = costmap(name);
        // 99: inscribed cells blocked, as Nav2 plans; 100: inscribed cells free for the
        // planner, so only the smoother's own refusal keeps points off them.
        for threshold in [99, 100] {
            let grid = costmap_grid(&map, threshold);
            let mut shortened = 0;
            for cells in paths(&grid, 7) {
                let raw = smooth::smooth(&grid, &cells, Smoother::None).points;
                let start = Point::centre(grid.coord(cells[0]));
                let goal = Point::centre(grid.coord(*cells.last().unwrap()));
                for smoother in [Smoother::Smac, Smoother::AnyAngle] {
                    let s = smooth::smooth(&grid, &cells, smoother).points;
                    let what = format!("{name}, threshold {threshold}, {}", smoother.name());
                    assert_eq!(s.first(), Some(&start), "{what}: the start moved");
                    assert_eq!(s.last(), Some(&goal), "{what}: the goal moved");
                    // Under 100 the grid path itself may cross inscribed cells: smoothing
                    // never moves a point onto one, it may only leave a cell centre there.
                    let moved_onto = |p: &&Point| {
                        on_forbidden(&map, &grid, **p) && (threshold == 99 || !raw.contains(p))
                    };
                    if let Some(p) = s.iter().find(moved_onto) {
                        panic!("{what}: point {p:?} is on a blocked or inscribed cell");
                    }
                    let (l, r) = (smooth::length(&s), smooth::length(&raw));
                    assert!(l <= r + 1e-9, "{what}: {l} cells long against {r}");
                    assert!(
                        smooth::reversals(&s) <= smooth::reversals(&raw),
                        "{what}: more heading reversals"
                    );
                    if smoother == Smoother::Smac && l < r - 1e-6 {
                        shortened += 1;
                    }
                }
            }
            // Smoothing does happen where Nav2 plans (inscribed cells blocked): most staircases
            // get shorter, not just reverted. (Under 100 a grid path that crosses an inscribed
            // cell between its ends has the first sweep refused, as Smac refuses it: nothing
            // changes.)
            println!("{name}, threshold {threshold}: Smac shortened {shortened} of {QUERIES}");
            if threshold == 99 {
                assert!(
                    shortened * 2 > QUERIES,
                    "{name}: Smac shortened only {shortened} of {QUERIES}"
                );
            }
        }
    }
}

/// The cost of a polyline integrated along it, sampled every 1/64 cell.
fn integrated_cost(grid: &Grid, points: &[Point]) -> f64 {
    let mut cost = 0.0;
    for w in points.windows(2) {
        let len = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
        let n = (len * 64.0).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = (k as f64 + 0.5) / n as f64;
            let p = Point {
                x: w[0].x + t * (w[1].x - w[0].x),
                y: w[0].y + t * (w[1].y - w[0].y),
            };
            let id = grid.cell(p.cell()).expect("on the map");
            cost += len / n as f64 * grid.cost_factor(id);
        }
    }
    cost
}

#[test]
fn line_of_sight_shortcuts_never_raise_the_cost_integrated_along_the_path() {
    for name in ROS_MAPS {
        let map = costmap(name);
        let grid = costmap_grid(&map, 99);
        for cells in paths(&grid, 11) {
            let raw = smooth::smooth(&grid, &cells, Smoother::None).points;
            let cut = smooth::smooth(&grid, &cells, Smoother::AnyAngle).points;
            let (a, b) = (integrated_cost(&grid, &cut), integrated_cost(&grid, &raw));
            // The sampling's error is below a sample's share of a cell on each side.
            assert!(
                a <= b * 1.01 + 0.05,
                "{name}: {a} against the grid path's {b}"
            );
        }
    }
}

#[cfg(feature = "ros")]
#[test]
fn the_path_the_node_publishes_is_valid_for_is_path_valid_and_faces_along_itself() {
    use tql_planner::core::validity::{invalid_poses, ValidityQuery};
    use tql_planner::ros::convert::{path_msg, MapFrame};
    use tql_planner::ros::msgs::std_msgs::Header;
    for name in ROS_MAPS {
        let map = costmap(name);
        let grid = costmap_grid(&map, 99);
        let frame = MapFrame {
            width: map.width,
            height: map.height,
            resolution: map.resolution,
            origin_x: map.origin[0],
            origin_y: map.origin[1],
            origin_yaw: map.origin[2],
        };
        for cells in paths(&grid, 13) {
            for smoother in Smoother::ALL {
                let msg = path_msg(
                    &frame,
                    &grid,
                    &[&cells],
                    smoother,
                    Header::default(),
                    1.0,
                    false,
                );
                let at: Vec<_> = msg
                    .poses
                    .iter()
                    .map(|p| frame.cell_of(p.pose.position.x, p.pose.position.y))
                    .collect();
                assert_eq!(at.first().copied().flatten(), Some(grid.coord(cells[0])));
                let end = grid.coord(*cells.last().unwrap());
                assert_eq!(at.last().copied().flatten(), Some(end));
                // Nav2's is_path_valid with max_cost 253: no pose inscribed or lethal.
                let query = ValidityQuery {
                    max_cost: 253,
                    unknown_is_obstacle: true,
                };
                let bad = invalid_poses(&map, &grid, &at, 0, query);
                assert!(bad.is_empty(), "{name}, {}: {bad:?}", smoother.name());
                for w in msg.poses.windows(2) {
                    let (a, b) = (&w[0].pose.position, &w[1].pose.position);
                    let yaw = w[0].pose.orientation.yaw();
                    let along = (b.y - a.y).atan2(b.x - a.x);
                    let off = (yaw - along + std::f64::consts::PI)
                        .rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    assert!(off.abs() < 1e-9, "{name}: a pose does not face the next");
                }
                let last = msg.poses.last().unwrap().pose.orientation.yaw();
                assert!(
                    (last - 1.0).abs() < 1e-9,
                    "the last pose keeps the goal's yaw"
                );
            }
        }
    }
}

#[test]
fn the_smoothing_bench_reports_every_smoother_and_no_pose_on_an_inscribed_or_lethal_cell() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("costmap.yaml");
    let (code, v) = common::cli_json(&[
        "costmap",
        &common::map_path("turtlebot3_world.yaml")
            .display()
            .to_string(),
        "--out",
        &out.display().to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    let (code, v) = common::cli_json(&[
        "bench",
        "--map",
        &out.display().to_string(),
        "--queries",
        "5",
        "--smoothing",
        "--set",
        "occupied_threshold=99",
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    for s in Smoother::ALL {
        let row = &v[s.name()];
        assert_eq!(row["paths"], 5, "{v}");
        assert_eq!(row["forbidden_poses"], 0, "{}: {v}", s.name());
        assert!(
            row["mean_length_over_raw"].as_f64().unwrap() <= 1.0 + 1e-9,
            "{v}"
        );
    }
    assert_eq!(v["none"]["mean_length_over_raw"], 1.0);
}

/// Smac's `smoothImpl` as `smoother.cpp` writes it: in place, the whole path copied to
/// `last_path` after each admitted sweep, every interior point's cell checked after each sweep.
/// The update and the change are rounded in `core::smooth`'s order (the point before added
/// last, a point's two changes summed before they join the sweep's). Smoothed is the span
/// between the leading and trailing runs of refused points, their innermost points its fixed
/// ends (`core::smooth`'s docs). Returns the points, the sweeps admitted, whether one was
/// refused.
fn reference_smac(grid: &Grid, cells: &[CellId]) -> (Vec<Point>, u32, bool) {
    let mut path: Vec<Point> = cells
        .iter()
        .map(|&c| Point::centre(grid.coord(c)))
        .collect();
    let refused = |p: &Point| smooth::refused(grid, p.cell());
    let (Some(first), Some(last)) = (
        path.iter().position(|p| !refused(p)),
        path.iter().rposition(|p| !refused(p)),
    ) else {
        return (path, 0, false);
    };
    let end = path.len() - 1;
    let span = &mut path[first.saturating_sub(1)..=(last + 1).min(end)];
    let n = span.len();
    let (mut sweeps, mut stopped_by_refusal) = (0, false);
    if n < smooth::MIN_SMOOTHED_POSES {
        return (path, 0, false);
    }
    for _ in 0..=smooth::REFINEMENT_NUM {
        let data = span.to_vec();
        let mut new_path = data.clone();
        let mut last_path = data.clone();
        let (mut its, mut change) = (0, smooth::TOLERANCE);
        let mut stopped = false;
        while change >= smooth::TOLERANCE {
            its += 1;
            change = 0.0;
            if its >= smooth::MAX_ITERATIONS {
                stopped = true;
                break;
            }
            for i in 1..n - 1 {
                let (old, next, prev, d) = (new_path[i], new_path[i + 1], new_path[i - 1], data[i]);
                let step = |o: f64, nx: f64, pv: f64, dv: f64| {
                    o + smooth::W_DATA * (dv - o)
                        + smooth::W_SMOOTH * (nx - 2.0 * o)
                        + smooth::W_SMOOTH * pv
                };
                let p = Point {
                    x: step(old.x, next.x, prev.x, d.x),
                    y: step(old.y, next.y, prev.y, d.y),
                };
                change += (p.x - old.x).abs() + (p.y - old.y).abs();
                new_path[i] = p;
            }
            if new_path[1..n - 1].iter().any(refused) {
                new_path.clone_from(&last_path);
                stopped = true;
                stopped_by_refusal = true;
                break;
            }
            last_path.clone_from(&new_path);
            sweeps += 1;
        }
        span.copy_from_slice(&new_path);
        if stopped {
            break;
        }
    }
    (path, sweeps, stopped_by_refusal)
}

/// Paths from cells inside the inscribed band, two or three cells from free space (so that the
/// escape the planner drives first crosses band cells between the path's ends), out of it and
/// on by the tuned A* to a free goal, on a costmap's grid with inscribed cells blocked.
fn band_paths(grid: &Grid, seed: u64) -> Vec<Vec<CellId>> {
    use tql_planner::core::cell::Coord;
    let goals = random_queries(grid, QUERIES, seed);
    // The Chebyshev distance from `c` to the nearest free cell, up to `most`.
    let to_free = |c: CellId, most: i64| {
        let p = grid.coord(c);
        (1..=most).find(|&d| {
            (-d..=d).any(|dy| {
                (-d..=d).any(|dx| {
                    grid.cell(Coord::new(p.x + dx, p.y + dy))
                        .is_some_and(|n| !grid.is_blocked(n))
                })
            })
        })
    };
    let band: Vec<CellId> = (0..grid.len() as u32)
        .map(CellId)
        .filter(|&c| grid.is_inscribed(c))
        .filter(|&c| matches!(to_free(c, 3), Some(2..=3)))
        .collect();
    let stride = band.len().div_ceil(QUERIES).max(1);
    let mut scratch = astar::Scratch::default();
    let mut out = Vec::new();
    for (&b, &(_, goal)) in band.iter().step_by(stride).zip(&goals) {
        let Some(escape) = escape::from_start(grid, b, |c| grid.connected(c, goal)) else {
            continue;
        };
        let exit = *escape.cells.last().expect("an escape ends at its exit");
        let Some(found) = astar::search(grid, exit, goal, &mut scratch) else {
            continue;
        };
        let mut cells = escape.cells.clone();
        cells.extend_from_slice(&found.path.cells()[1..]);
        out.push(cells);
    }
    out
}

#[test]
fn smac_gives_the_literal_sweep_by_sweep_result_on_many_paths() {
    let (mut compared, mut refused, mut banded) = (0, 0, 0);
    for name in ROS_MAPS {
        let map = costmap(name);
        let raw = common::default_grid(name);
        for (what, grid) in [
            ("costmap 99", costmap_grid(&map, 99)),
            ("costmap 100", costmap_grid(&map, 100)),
            ("raw map", raw),
        ] {
            let mut all = paths(&grid, 17);
            if what == "costmap 99" {
                let band = band_paths(&grid, 19);
                banded += band.len();
                all.extend(band);
            }
            // Reversed too: a goal in the band, and the sweeps run the other way along.
            let reversed: Vec<Vec<CellId>> = all
                .iter()
                .map(|c| c.iter().rev().copied().collect())
                .collect();
            all.extend(reversed);
            for cells in &all {
                let s = smooth::smooth(&grid, cells, Smoother::Smac);
                let (points, sweeps, r) = reference_smac(&grid, cells);
                assert_eq!(
                    (s.sweeps, s.refused),
                    (sweeps, r),
                    "{name}, {what}: sweeps, refused"
                );
                let off = s
                    .points
                    .iter()
                    .zip(&points)
                    .map(|(a, b)| (a.x - b.x).abs().max((a.y - b.y).abs()))
                    .fold(0.0, f64::max);
                assert!(off == 0.0, "{name}, {what}: {off} cells from the reference");
                compared += 1;
                refused += usize::from(r);
            }
        }
    }
    println!(
        "{compared} paths ({banded} from the band, and reversed) identical, {refused} refused"
    );
    assert!(refused > 0, "some paths have a sweep refused");
}

/// A grid whose three left columns are inscribed (OccupancyGrid 99, blocked under threshold
/// 99 but in the band a start may escape), the rest free, with costs.
fn banded_grid() -> Grid {
    let (w, h) = (40u32, 20u32);
    let data: Vec<i8> = (0..w * h).map(|i| if i % w < 3 { 99 } else { 0 }).collect();
    let params = GridParams {
        occupied_threshold: 99,
        ..tql_planner::settings::Settings::default().grid
    };
    Grid::from_occupancy(w, h, &data, &params).unwrap()
}

#[test]
fn a_path_escaping_the_inscribed_band_is_smoothed_after_the_band_which_stays_as_it_is() {
    use tql_planner::core::cell::Coord;
    let grid = banded_grid();
    // Out of the band along row 5, then a staircase up through free space.
    let mut coords: Vec<(i64, i64)> = vec![(0, 5), (1, 5), (2, 5)];
    coords.extend((3..30).map(|x| (x, 5 + (x - 3) / 2)));
    let cells: Vec<CellId> = coords
        .iter()
        .map(|&(x, y)| grid.cell(Coord::new(x, y)).unwrap())
        .collect();
    assert!(cells[..3].iter().all(|&c| grid.is_inscribed(c)));
    for path in [cells.clone(), cells.iter().rev().copied().collect()] {
        let raw = smooth::smooth(&grid, &path, Smoother::None).points;
        let s = smooth::smooth(&grid, &path, Smoother::Smac);
        assert!(!s.refused && s.sweeps > 0, "smoothed, not refused");
        assert_eq!(s.points.len(), raw.len());
        assert_eq!((s.points[0], s.points.last()), (raw[0], raw.last()));
        for (p, r) in s.points.iter().zip(&raw) {
            if smooth::refused(&grid, r.cell()) {
                assert_eq!(p, r, "a band point stays on its cell's centre");
            } else {
                assert!(!smooth::refused(&grid, p.cell()), "{p:?} onto the band");
            }
        }
        assert!(smooth::length(&s.points) < smooth::length(&raw) - 0.1);
        // Beyond the band the staircase's corners are smoothed away.
        let moved = s.points.iter().zip(&raw).filter(|(p, r)| p != r).count();
        assert!(moved > 20, "{moved} points moved");
    }
}

#[test]
fn on_the_bundled_costmaps_paths_from_the_band_are_smoothed_beyond_it_and_never_onto_it() {
    for name in ROS_MAPS {
        let map = costmap(name);
        let grid = costmap_grid(&map, 99);
        let band = band_paths(&grid, 23);
        assert!(
            band.len() >= QUERIES / 2,
            "{name}: {} band paths",
            band.len()
        );
        let mut shortened = 0;
        let mut total = 0;
        for cells in &band {
            // From the band, and into it (a goal there).
            for path in [cells.clone(), cells.iter().rev().copied().collect()] {
                let raw = smooth::smooth(&grid, &path, Smoother::None).points;
                let s = smooth::smooth(&grid, &path, Smoother::Smac).points;
                assert_eq!((s.first(), s.last()), (raw.first(), raw.last()), "{name}");
                for (p, r) in s.iter().zip(&raw) {
                    if on_forbidden(&map, &grid, *r) {
                        assert_eq!(p, r, "{name}: a band point moved");
                    } else {
                        assert!(
                            !on_forbidden(&map, &grid, *p),
                            "{name}: {p:?} onto the band"
                        );
                    }
                }
                total += 1;
                if smooth::length(&s) < smooth::length(&raw) - 1e-6 {
                    shortened += 1;
                }
            }
        }
        println!("{name}: Smac shortened {shortened} of {total} paths from or into the band");
        assert!(
            shortened * 4 > total * 3,
            "{name}: only {shortened} of {total}"
        );
    }
}
