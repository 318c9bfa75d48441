//! `bench --replan --changes people`: a live costmap's workload. A robot drives its plan at
//! 0.5 m/s; each simulated second, K people (discs of 0.3 m, walking 1 m/s on random walks over
//! free space) are stamped into the costmap with Nav2's inflation ([`crate::core::costmap`]) and
//! taken away from where they were, and the robot replans from its cell to the same goal with
//! the table kept from its last plan, beside a fresh tuned A* and a fresh learner on the same
//! changed map. Every update raises some costs and lowers others.
//!
//! # Interpretations
//!
//! - **Scale.** Moving AI maps carry no scale (read at 1 m a cell); people and the robot then
//!   walk them at [`UNSCALED_RESOLUTION`] m a cell, so a person covers a few cells as on a
//!   robot's map.
//! - **Keeping cells free.** A person's move that would block the robot's cell or the goal, or
//!   cut the goal off, is drawn again (up to [`TRIES`] times; then the people stand still).
//! - **Length.** At most [`SECONDS`] replans per query: the robot may not reach the goal.

use super::error::CliError;
use super::replan_measure::{complete_between, measure, prepare, Replan};
use super::setup::Deadline;
use crate::core::astar;
use crate::core::cell::{CellId, Coord};
use crate::core::costmap::{inflation_cost, translate, Inflation};
use crate::core::grid::change::MapChange;
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::core::path::Path;
use crate::core::planner::{self, Kept, Query, KEEP_TOLERANCE};
use crate::core::reference;
use crate::core::value_cache::FloorMap;
use crate::settings::Settings;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::time::Instant;

/// The numbers of people the bench runs with.
pub const COUNTS: [usize; 3] = [2, 5, 10];

/// Metres a cell of a map without a scale (Moving AI's placeholder 1 m) is walked at.
pub const UNSCALED_RESOLUTION: f64 = 0.1;

/// Simulated seconds (replans) per query at most.
pub const SECONDS: usize = 30;

/// Draws of the people's moves before they stand still for a second.
const TRIES: usize = 5;

const ROBOT_SPEED: f64 = 0.5;
const PERSON_SPEED: f64 = 1.0;
const PERSON_RADIUS: f64 = 0.3;

/// One walking person, in cells.
#[derive(Clone, Copy, Debug)]
struct Person {
    x: f64,
    y: f64,
    heading: f64,
}

/// The static map's costs and the people walking over it.
pub(super) struct World {
    values: Vec<u8>,
    resolution: f64,
    threshold: i16,
    multiplier: f64,
    inflation: Inflation,
    people: Vec<Person>,
}

impl World {
    /// `k` people on free cells of `base` at least 1 m from `keep`.
    pub(super) fn new(
        base: &Grid,
        resolution: f64,
        settings: &Settings,
        k: usize,
        keep: &[CellId],
        rng: &mut impl Rng,
    ) -> World {
        let mut people = Vec::new();
        for _ in 0..k * 200 {
            if people.len() == k {
                break;
            }
            let c = CellId(rng.random_range(0..base.len() as u32));
            let at = base.coord(c);
            let far = keep.iter().all(|&s| {
                let p = base.coord(s);
                (((p.x - at.x).pow(2) + (p.y - at.y).pow(2)) as f64).sqrt() * resolution > 1.0
            });
            if !base.is_blocked(c) && far {
                people.push(Person {
                    x: at.x as f64,
                    y: at.y as f64,
                    heading: rng.random_range(0.0..std::f64::consts::TAU),
                });
            }
        }
        World {
            values: (0..base.len() as u32)
                .map(|i| base.cost_value(CellId(i)))
                .collect(),
            resolution,
            threshold: settings.grid.occupied_threshold,
            multiplier: settings.grid.cost_travel_multiplier,
            inflation: Inflation::default(),
            people,
        }
    }

    /// `base` with the people stamped in: lethal within their radius, inflated around it as
    /// Nav2's inflation layer does, the larger of the map's and the person's value kept.
    fn stamp(&self, base: &Grid, people: &[Person]) -> Option<Grid> {
        let mut values = self.values.clone();
        let mut blocked = Vec::new();
        let r = self.resolution;
        let reach = ((PERSON_RADIUS + self.inflation.inflation_radius) / r).ceil() as i64;
        for p in people {
            let (cx, cy) = (p.x.round() as i64, p.y.round() as i64);
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let Some(c) = base.cell(Coord::new(cx + dx, cy + dy)) else {
                        continue;
                    };
                    let d = (((cx + dx) as f64 - p.x).powi(2) + ((cy + dy) as f64 - p.y).powi(2))
                        .sqrt();
                    let edge = d - PERSON_RADIUS / r;
                    let cost = if edge <= 0.0 {
                        crate::core::costmap::LETHAL
                    } else if edge * r > self.inflation.inflation_radius {
                        continue;
                    } else {
                        inflation_cost(edge, r, &self.inflation)
                    };
                    let v = translate(cost).max(0) as u8;
                    if i16::from(v) >= self.threshold {
                        blocked.push(c);
                    } else {
                        values[c.index()] = values[c.index()].max(v);
                    }
                }
            }
        }
        let mut g = base.with_costs(&values, self.multiplier.max(1.0)).ok()?;
        for c in blocked {
            g.set_blocked(c, true);
        }
        Some(g)
    }

    /// One second of walking, and the map with the people where they got to: a draw that
    /// would block a cell of `keep` or cut one off from the first is drawn again (up to
    /// [`TRIES`] times; `None` when none would do, and the people stand still).
    pub(super) fn second(
        &mut self,
        base: &Grid,
        keep: &[CellId],
        rng: &mut impl Rng,
    ) -> Option<Grid> {
        for _ in 0..TRIES {
            let mut people = self.people.clone();
            self.walk(base, &mut people, rng);
            let Some(g) = self.stamp(base, &people) else {
                continue;
            };
            if keep.iter().any(|&c| g.is_blocked(c)) {
                continue;
            }
            g.prepare();
            if keep.iter().all(|&c| g.connected(keep[0], c)) {
                self.people = people;
                return Some(g);
            }
        }
        None
    }

    /// Walks every person for a second: the heading turns a little, and a step into a wall
    /// turns them round instead.
    fn walk(&self, base: &Grid, people: &mut [Person], rng: &mut impl Rng) {
        let cells = PERSON_SPEED / self.resolution;
        for p in people {
            p.heading += rng.random_range(-0.6..0.6);
            let steps = cells.ceil() as usize;
            for _ in 0..steps {
                let (nx, ny) = (
                    p.x + p.heading.cos() * cells / steps as f64,
                    p.y + p.heading.sin() * cells / steps as f64,
                );
                match base.cell(Coord::new(nx.round() as i64, ny.round() as i64)) {
                    Some(c) if !base.is_blocked(c) => {
                        p.x = nx;
                        p.y = ny;
                    }
                    _ => {
                        p.heading = rng.random_range(0.0..std::f64::consts::TAU);
                        break;
                    }
                }
            }
        }
    }
}

/// Where the robot is after driving a second along `path` from index `at`.
fn drive(grid: &Grid, path: &[CellId], at: usize, resolution: f64) -> usize {
    let mut metres = 0.0;
    let mut i = at;
    while i + 1 < path.len() && metres < ROBOT_SPEED {
        let (a, b) = (grid.coord(path[i]), grid.coord(path[i + 1]));
        let step = if a.x != b.x && a.y != b.y {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        metres += step * resolution;
        i += 1;
    }
    i
}

/// Runs the people bench with `k` people over `queries`; returns the replans and how many
/// queries could not start.
pub(super) fn run(
    settings: &Settings,
    map: &OccupancyMap,
    base: &Grid,
    queries: &[Query],
    k: usize,
) -> Result<PeopleRun, CliError> {
    let resolution = if map.resolution >= 0.5 {
        UNSCALED_RESOLUTION
    } else {
        map.resolution
    };
    let learning = &settings.learning;
    let mut scratch = astar::Scratch::default();
    let mut out = Vec::new();
    let mut skipped = 0;
    let mut built = Vec::new();
    let mut completed = Vec::new();
    // As the node's cache keeps it over a day (`value_cache_floor_map`): the lowest state each
    // cell has had over every query's seconds, which floor layers are built on.
    let keep_floor = settings.value_cache_floor_map && learning.replan_floor_values;
    let mut floor: Option<FloorMap> = None;
    for (qi, &query) in queries.iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ ((qi * 131 + k) as u64) << 24);
        let (Some(s0), Some(goal)) = (base.cell(query.start), base.cell(query.goal)) else {
            skipped += 1;
            continue;
        };
        let mut world = World::new(base, resolution, settings, k, &[s0, goal], &mut rng);
        let Some(grid) = world.stamp(base, &world.people) else {
            skipped += 1;
            continue;
        };
        let mut grid = Arc::new(grid);
        grid.prepare();
        let mut learn_rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let mut deadline = Deadline::after(settings.time_budget_s);
        let Ok(mut plan) = planner::plan(&grid, query, learning, &mut learn_rng, &mut deadline)
        else {
            skipped += 1;
            continue;
        };
        built.extend(prepare(&grid, query, settings, &mut plan, &mut scratch));
        let t0 = Instant::now();
        if keep_floor {
            FloorMap::see_into(&mut floor, &grid, None);
        }
        let seen_ms = t0.elapsed().as_secs_f64() * 1e3;
        completed.extend(
            complete_between(&grid, settings, &mut plan, floor.as_ref()).map(|ms| ms + seen_ms),
        );
        for _ in 0..SECONDS {
            let Some(path) = plan.learning.path.clone() else {
                break;
            };
            let at = drive(&grid, path.cells(), 0, resolution);
            let robot = path.cells()[at];
            if robot == goal {
                break;
            }
            // The people walk; a second whose moves would block the robot or the goal is drawn
            // again.
            let mut next = None;
            for _ in 0..TRIES {
                let mut people = world.people.clone();
                world.walk(base, &mut people, &mut rng);
                if let Some(g) = world.stamp(base, &people).filter(|g| {
                    !g.is_blocked(robot)
                        && !g.is_blocked(goal)
                        && reference::reachable(g, robot, goal)
                }) {
                    world.people = people;
                    next = Some(g);
                    break;
                }
            }
            let Some(changed) = next else {
                continue;
            };
            let changed = Arc::new(changed);
            let t0 = Instant::now();
            let change = MapChange::between(&grid, &changed)
                .map_err(|e| CliError::new("internal", e.to_string(), 1))?;
            changed.prepare();
            let intake_ms = t0.elapsed().as_secs_f64() * 1e3;
            changed.adopt_scratch(&grid);
            let q = Query {
                start: grid.coord(robot),
                goal: query.goal,
            };
            let previous = plan
                .learning
                .converged()
                .then(|| Path::new(path.cells()[at..].to_vec()));
            let kept_suffix = previous.clone();
            let fresh_work = plan.fresh_work;
            let kept = Kept {
                q_table: plan.q_table,
                change: change.clone(),
                previous,
                fresh_work,
                goal_values: plan.goal_values,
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
            let Some((mut replan, transfer)) = measured else {
                break;
            };
            let new_path = transfer.learning.path.clone();
            let best = replan.astar_cost;
            let kept_optimal = kept_suffix.as_ref().map(|p| {
                let c = p.cost(&changed);
                c.is_finite() && c <= best + KEEP_TOLERANCE * best.max(1.0)
            });
            replan.kept_optimal = kept_optimal;
            replan.flip = kept_optimal == Some(true)
                && kept_suffix.as_ref().map(Path::cells) != new_path.as_ref().map(Path::cells);
            out.push(replan);
            // The floor map takes the change in as the node's cache does when a map comes
            // (timed with the completion it serves).
            let t0 = Instant::now();
            if keep_floor {
                FloorMap::see_into(&mut floor, &changed, Some((&grid, &change)));
            }
            let seen_ms = t0.elapsed().as_secs_f64() * 1e3;
            grid = changed;
            plan = transfer;
            completed.extend(
                complete_between(&grid, settings, &mut plan, floor.as_ref()).map(|ms| ms + seen_ms),
            );
        }
    }
    Ok(PeopleRun {
        replans: out,
        skipped,
        built,
        completed,
    })
}

/// One people count's replans, with the layers' builds (over a fresh A*) and their completions
/// between requests (ms).
pub(super) struct PeopleRun {
    /// The replans measured.
    pub(super) replans: Vec<Replan>,
    /// Queries skipped.
    pub(super) skipped: usize,
    /// Each layer build's time over a fresh A*'s.
    pub(super) built: Vec<f64>,
    /// Each completion's time between requests, in ms.
    pub(super) completed: Vec<f64>,
}
