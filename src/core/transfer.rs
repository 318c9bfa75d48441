//! Rolling-window knowledge transfer (RWKT, section 3 of the paper) and formula 5.
//!
//! Two obstacle-free `w x w` source tasks (the paper: 4x4) are learned once with TQL: start and goal
//! on one edge ([`SourceClass::Edge`], corners `(0,0)` to `(w-1,0)`) and on the diagonal
//! ([`SourceClass::Diagonal`], `(0,0)` to `(w-1,w-1)`). Around the robot `S` there are eight guiding
//! points `S + (w-1) * d` for the eight directions `d`; the one nearest the target (Euclidean) that
//! lies on the map ends the window. The source task of the matching class is laid onto the window by
//! a rotation/reflection (a signed permutation of the axes, applied to cells and to move directions),
//! and formula 5 adds `r_b` to each transferred value whose move is blocked in the target map.
//!
//! # Interpretations
//!
//! - **Where `r_b` goes.** "The Q value at the location of the obstacle": the value of every move
//!   *into* an obstacle (or off the map, or cutting a corner) from a window cell gets `+ r_b`.
//! - **Edge windows.** For an axis guiding point the window's other side is taken towards the target
//!   (away from the map edge when the target is level with the robot).
//! - **When a new window is set (steps 4-5).** When the robot steps out of the window, and also when it
//!   reaches the window's guiding point (it is then still inside, but the window has nothing left to
//!   teach). Once the target lies inside the window no further windows are set (step 3).
//! - **Learned values win.** Transfer writes only cells the target task has not yet tested, so prior
//!   knowledge never overwrites experience of the real map.
//! - **Source training.** Each source task is learned by `source_episodes` TQL episodes from its start
//!   corner, with the target task's rewards, `alpha`, `gamma`, reading and connectivity.

use crate::core::actions::Connectivity;
use crate::core::cell::{CellId, Coord};
use crate::core::env::Env;
use crate::core::grid::{Grid, GridError};
use crate::core::learners::tql::{run_episode, TqlRule};
use crate::core::learners::LoopErasedPath;
use crate::core::params::LearningParams;
use crate::core::qtable::QTable;
use rand::Rng;

/// The two universal settings of start and end point (the paper's Fig. 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceClass {
    /// Start and end on one edge.
    Edge,
    /// Start and end on the diagonal.
    Diagonal,
}

/// The learned Q-tables of the two obstacle-free source tasks.
#[derive(Clone, Debug)]
pub struct SourceTasks {
    size: u32,
    connectivity: Connectivity,
    edge: QTable,
    diagonal: QTable,
}

impl SourceTasks {
    /// Learns both source tasks with TQL.
    pub fn learn(
        params: &LearningParams,
        connectivity: Connectivity,
        rng: &mut impl Rng,
    ) -> Result<Self, GridError> {
        let w = params.window;
        let grid = Grid::from_blocked(w, w, vec![false; w as usize * w as usize], connectivity)?;
        let learn = |goal: CellId, rng: &mut _| {
            let start = CellId(0);
            let env = Env::new(&grid, goal, params);
            let rule = TqlRule::from_params(params);
            let mut q = QTable::new(grid.len(), connectivity.action_count());
            let mut rec = LoopErasedPath::new(grid.len());
            let cap = 20 * grid.len() as u64;
            for _ in 0..params.source_episodes {
                run_episode(
                    &env,
                    &mut q,
                    rule,
                    start,
                    cap,
                    &mut rec,
                    rng,
                    &mut || false,
                    &mut |_, _| None,
                );
            }
            q
        };
        let edge = learn(CellId(w - 1), rng);
        let diagonal = learn(CellId(w * w - 1), rng);
        Ok(SourceTasks {
            size: w,
            connectivity,
            edge,
            diagonal,
        })
    }

    /// Side of the source tasks in cells.
    pub fn size(&self) -> u32 {
        self.size
    }

    /// The learned table of one class, indexed by source cell `y * size + x`.
    pub fn table(&self, class: SourceClass) -> &QTable {
        match class {
            SourceClass::Edge => &self.edge,
            SourceClass::Diagonal => &self.diagonal,
        }
    }
}

/// The eight guiding directions, in the paper's D1..D8 order (counter-clockwise from +x).
const DIRECTIONS: [(i64, i64); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// A rolling window: the source task laid onto the map at the robot's cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    origin: Coord,
    /// Signed permutation matrix, row-major: map offset = M * source offset.
    m: [i64; 4],
    size: i64,
    class: SourceClass,
    guide: Coord,
}

impl Window {
    /// The window from `robot` towards the guiding point nearest `target`, or `None` when no guiding
    /// point lies on the map.
    pub fn towards(grid: &Grid, size: u32, robot: Coord, target: Coord) -> Option<Window> {
        let reach = size as i64 - 1;
        let dist2 = |c: Coord| (c.x - target.x).pow(2) + (c.y - target.y).pow(2);
        let (d, guide) = DIRECTIONS
            .iter()
            .map(|&(dx, dy)| {
                (
                    (dx, dy),
                    Coord::new(robot.x + dx * reach, robot.y + dy * reach),
                )
            })
            .filter(|(_, g)| grid.cell(*g).is_some())
            .min_by_key(|(_, g)| dist2(*g))?;
        let toward = |delta: i64, pos: i64, limit: u32| {
            if delta != 0 {
                delta.signum()
            } else if pos + reach < limit as i64 {
                1
            } else {
                -1
            }
        };
        let (class, m) = match d {
            (dx, 0) => (
                SourceClass::Edge,
                [dx, 0, 0, toward(target.y - robot.y, robot.y, grid.height())],
            ),
            (0, dy) => (
                SourceClass::Edge,
                [0, toward(target.x - robot.x, robot.x, grid.width()), dy, 0],
            ),
            (dx, dy) => (SourceClass::Diagonal, [dx, 0, 0, dy]),
        };
        Some(Window {
            origin: robot,
            m,
            size: size as i64,
            class,
            guide,
        })
    }

    /// The source class laid onto this window.
    pub fn class(&self) -> SourceClass {
        self.class
    }

    /// The guiding point that ends the window.
    pub fn guide(&self) -> Coord {
        self.guide
    }

    fn apply(&self, (x, y): (i64, i64)) -> (i64, i64) {
        (self.m[0] * x + self.m[1] * y, self.m[2] * x + self.m[3] * y)
    }

    fn apply_inverse(&self, (x, y): (i64, i64)) -> (i64, i64) {
        // A signed permutation matrix is orthogonal: its inverse is its transpose.
        (self.m[0] * x + self.m[2] * y, self.m[1] * x + self.m[3] * y)
    }

    /// The map cell of source cell `(i, j)`.
    pub fn map_cell(&self, i: i64, j: i64) -> Coord {
        let (dx, dy) = self.apply((i, j));
        Coord::new(self.origin.x + dx, self.origin.y + dy)
    }

    /// Whether `c` lies inside the window.
    pub fn contains(&self, c: Coord) -> bool {
        let (i, j) = self.apply_inverse((c.x - self.origin.x, c.y - self.origin.y));
        (0..self.size).contains(&i) && (0..self.size).contains(&j)
    }

    /// Writes the source values onto the window's untested map cells, with formula 5.
    pub fn transfer(
        &self,
        sources: &SourceTasks,
        grid: &Grid,
        q: &mut QTable,
        tested: &[bool],
        r_b: f64,
    ) {
        let source = sources.table(self.class);
        let conn = sources.connectivity;
        let w = self.size;
        for j in 0..w {
            for i in 0..w {
                let Some(cell) = grid.cell(self.map_cell(i, j)) else {
                    continue;
                };
                if tested[cell.index()] || grid.is_blocked(cell) {
                    continue;
                }
                let src = CellId((j * w + i) as u32);
                for (sa, &offset) in conn.offsets().iter().enumerate() {
                    let Some(ta) = conn.action_of(self.apply(offset)) else {
                        continue;
                    };
                    let barrier = grid.can_move(cell, ta).is_none();
                    let value = source.get(src, sa) + if barrier { r_b } else { 0.0 };
                    q.set(cell, ta, value);
                }
            }
        }
    }
}

/// Formula 5 for a map update: adds `r_b` to the value of every move from a free cell into one of
/// `new_obstacles`, so that learning kept from the old map avoids them. A table of another
/// grid's shape (cells or moves) is left as it is: it is not this map's learning.
pub fn penalize_moves_into(grid: &Grid, q: &mut QTable, new_obstacles: &[CellId], r_b: f64) {
    if q.cells() != grid.len() || q.actions() != grid.connectivity().action_count() {
        return;
    }
    let conn = grid.connectivity();
    for &obstacle in new_obstacles {
        let c = grid.coord(obstacle);
        for (a, &(dx, dy)) in conn.offsets().iter().enumerate() {
            let Some(from) = grid.cell(Coord::new(c.x - dx, c.y - dy)) else {
                continue;
            };
            if !grid.is_blocked(from) {
                q.add(from, a, r_b);
            }
        }
    }
}

/// The rolling-window state of the first TQL-RWKT episode (steps 2-6).
#[derive(Debug)]
pub struct RollingWindows<'s> {
    sources: &'s SourceTasks,
    target: Coord,
    r_b: f64,
    window: Option<Window>,
    tested: Vec<bool>,
    finished: bool,
    /// How many windows were set.
    pub windows_set: u32,
}

impl<'s> RollingWindows<'s> {
    /// Rolling windows towards `target` on a grid of `cells` cells.
    pub fn new(sources: &'s SourceTasks, target: Coord, cells: usize, r_b: f64) -> Self {
        RollingWindows {
            sources,
            target,
            r_b,
            window: None,
            tested: vec![false; cells],
            finished: false,
            windows_set: 0,
        }
    }

    /// Called before each TQL step with the robot's cell: sets a new window when needed, then notes
    /// that the robot's cell is about to be tested.
    pub fn before_step(&mut self, grid: &Grid, q: &mut QTable, cell: CellId) {
        let robot = grid.coord(cell);
        if !self.finished {
            let needs_window = match &self.window {
                None => true,
                Some(w) => !w.contains(robot) || w.guide() == robot,
            };
            if needs_window {
                if let Some(w) = Window::towards(grid, self.sources.size(), robot, self.target) {
                    w.transfer(self.sources, grid, q, &self.tested, self.r_b);
                    self.windows_set += 1;
                    self.finished = w.contains(self.target);
                    self.window = Some(w);
                }
            }
        }
        self.tested[cell.index()] = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn open(w: u32, h: u32) -> Grid {
        Grid::from_blocked(w, h, vec![false; (w * h) as usize], Connectivity::Four).unwrap()
    }

    #[test]
    fn the_guiding_point_nearest_the_target_is_chosen() {
        let g = open(20, 20);
        let w = Window::towards(&g, 4, Coord::new(5, 5), Coord::new(15, 6)).unwrap();
        assert_eq!(w.guide(), Coord::new(8, 5));
        assert_eq!(w.class(), SourceClass::Edge);
        // The window's other side goes towards the target (up).
        assert!(w.contains(Coord::new(6, 8)));
        assert!(!w.contains(Coord::new(6, 2)));
        let d = Window::towards(&g, 4, Coord::new(5, 5), Coord::new(0, 0)).unwrap();
        assert_eq!(d.guide(), Coord::new(2, 2));
        assert_eq!(d.class(), SourceClass::Diagonal);
    }

    #[test]
    fn guiding_points_off_the_map_are_skipped() {
        let g = open(10, 10);
        let w = Window::towards(&g, 4, Coord::new(0, 0), Coord::new(-5, 0)).unwrap();
        assert!(g.cell(w.guide()).is_some());
    }

    #[test]
    fn source_tasks_lead_to_their_goal_corner() {
        let params = LearningParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let s = SourceTasks::learn(&params, Connectivity::Four, &mut rng).unwrap();
        let q = s.table(SourceClass::Edge);
        // From the start corner, moving right (towards the goal on the same edge) is best.
        assert_eq!(q.argmax_first(CellId(0)), 0);
        let d = s.table(SourceClass::Diagonal);
        let best = d.argmax_first(CellId(0));
        assert!(best == 0 || best == 1, "{best}");
    }

    #[test]
    fn formula_5_adds_r_b_to_moves_into_obstacles() {
        let mut g = open(10, 10);
        let blocked = g.cell(Coord::new(2, 0)).unwrap();
        g.set_blocked(blocked, true);
        let params = LearningParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let s = SourceTasks::learn(&params, Connectivity::Four, &mut rng).unwrap();
        let w = Window::towards(&g, 4, Coord::new(0, 0), Coord::new(9, 0)).unwrap();
        let mut q = QTable::new(g.len(), 4);
        w.transfer(&s, &g, &mut q, &vec![false; g.len()], -300.0);
        let src = s.table(SourceClass::Edge);
        let from = g.cell(Coord::new(1, 0)).unwrap();
        assert_eq!(q.get(from, 0), src.get(CellId(1), 0) - 300.0);
        let free = g.cell(Coord::new(1, 1)).unwrap();
        assert_eq!(q.get(free, 0), src.get(CellId(5), 0));
    }

    #[test]
    fn map_update_penalty_hits_only_moves_into_the_new_obstacle() {
        let mut g = open(3, 3);
        let mid = g.cell(Coord::new(1, 1)).unwrap();
        g.set_blocked(mid, true);
        let mut q = QTable::new(9, 4);
        penalize_moves_into(&g, &mut q, &[mid], -300.0);
        let left = g.cell(Coord::new(0, 1)).unwrap();
        assert_eq!(q.get(left, 0), -300.0);
        assert_eq!(q.get(left, 1), 0.0);
        assert_eq!(q.get(mid, 0), 0.0);
    }
}
