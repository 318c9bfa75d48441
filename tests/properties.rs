//! Properties of every learner on random small grids.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::actions::Connectivity;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::Unmonitored;
use tql_planner::core::grid::Grid;
use tql_planner::core::params::{Convergence, LearningParams, Method, ValuePrior};
use tql_planner::core::planner::{plan, PlanError, Query};
use tql_planner::core::reference;

/// Width, height, blocked mask, start, goal, method index, 8-connected, seed, extensions.
type Case = (
    u32,
    u32,
    Vec<bool>,
    (i64, i64),
    (i64, i64),
    usize,
    bool,
    u64,
    Extensions,
);

/// A combination of the extension settings: prior, look-ahead, convergence, ties, reverse
/// backups, gamma and alpha, each on or off.
#[derive(Clone, Copy, Debug)]
struct Extensions {
    prior: bool,
    lookahead: u32,
    residual: bool,
    random_ties: bool,
    reverse_backups: bool,
    undiscounted: bool,
    full_alpha: bool,
}

fn extensions() -> impl Strategy<Value = Extensions> {
    (
        any::<bool>(),
        prop_oneof![Just(0u32), Just(1), Just(4), Just(64)],
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(
                prior,
                lookahead,
                residual,
                random_ties,
                reverse_backups,
                undiscounted,
                full_alpha,
            )| {
                Extensions {
                    prior,
                    lookahead,
                    residual,
                    random_ties,
                    reverse_backups,
                    undiscounted,
                    full_alpha,
                }
            },
        )
}

fn case() -> impl Strategy<Value = Case> {
    (2u32..9, 2u32..9).prop_flat_map(|(w, h)| {
        let n = (w * h) as usize;
        (
            Just(w),
            Just(h),
            proptest::collection::vec(proptest::bool::weighted(0.25), n),
            (0..w as i64, 0..h as i64),
            (0..w as i64, 0..h as i64),
            0usize..4,
            any::<bool>(),
            any::<u64>(),
            extensions(),
        )
    })
}

fn params(method: usize, x: Extensions) -> LearningParams {
    LearningParams {
        method: Method::ALL[method],
        max_episodes: 60,
        value_prior: if x.prior {
            ValuePrior::ObstacleFree
        } else {
            ValuePrior::Zero
        },
        lookahead: x.lookahead,
        convergence: if x.residual {
            Convergence::BellmanResidual
        } else {
            Convergence::StablePath
        },
        random_ties: x.random_ties,
        reverse_backups: x.reverse_backups,
        gamma: if x.undiscounted { 1.0 } else { 0.8 },
        alpha: if x.full_alpha { 1.0 } else { 0.5 },
        ..LearningParams::paper()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Whatever the grid and the settings: a returned path is valid; "unreachable" is said
    /// exactly when A* finds nothing; occupied endpoints are named; the same seed gives the same
    /// result. Under an optimistic table (the obstacle-free prior, gamma 1) a path that converged
    /// on the Bellman residual is a shortest one.
    #[test]
    fn results_are_valid_and_reproducible((w, h, mut blocked, s, g, method, eight, seed, x) in case()) {
        let start = Coord::new(s.0, s.1);
        let goal = Coord::new(g.0, g.1);
        let conn = if eight { Connectivity::Eight } else { Connectivity::Four };
        // Keep the start free half the time, so both error and success paths get exercised.
        if seed % 2 == 0 {
            blocked[(s.1 * w as i64 + s.0) as usize] = false;
            blocked[(g.1 * w as i64 + g.0) as usize] = false;
        }
        let grid = Grid::from_blocked(w, h, blocked, conn).unwrap();
        let q = Query { start, goal };
        let p = params(method, x);
        let run = || plan(&grid, q, &p, &mut ChaCha8Rng::seed_from_u64(seed), &mut Unmonitored);
        let first = run();
        let sc = grid.cell(start).unwrap();
        let gc = grid.cell(goal).unwrap();
        match &first {
            Ok(plan) => {
                let path = plan.learning.path.as_ref().unwrap();
                prop_assert_eq!(path.validate(&grid, sc, gc), Ok(()));
                let optimal = reference::astar(&grid, sc, gc).unwrap().moves();
                prop_assert!(path.moves() >= optimal);
                if plan.learning.converged() && x.prior && x.residual && x.undiscounted {
                    prop_assert_eq!(path.moves(), optimal);
                }
                let again = run().unwrap();
                prop_assert_eq!(again.learning.path, plan.learning.path.clone());
                prop_assert_eq!(again.learning.episode_lengths, plan.learning.episode_lengths.clone());
            }
            Err(PlanError::StartOccupied(_)) => prop_assert!(grid.is_blocked(sc)),
            Err(PlanError::GoalOccupied(_)) => prop_assert!(grid.is_blocked(gc) && !grid.is_blocked(sc)),
            Err(PlanError::GoalUnreachable { .. }) => prop_assert!(reference::astar(&grid, sc, gc).is_none()),
            Err(PlanError::NoPathWithinBudget { .. }) => prop_assert!(reference::astar(&grid, sc, gc).is_some()),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

#[test]
fn cancellation_before_any_path_is_a_budget_error() {
    let grid = Grid::from_blocked(10, 10, vec![false; 100], Connectivity::Four).unwrap();
    let q = Query {
        start: Coord::new(0, 0),
        goal: Coord::new(9, 9),
    };
    let mut stop_now = || true;
    let e = plan(
        &grid,
        q,
        &LearningParams::default(),
        &mut ChaCha8Rng::seed_from_u64(0),
        &mut stop_now,
    )
    .unwrap_err();
    assert_eq!(e, PlanError::NoPathWithinBudget { episodes: 0 });
}

#[test]
fn invalid_parameters_are_refused_before_learning() {
    let grid = Grid::from_blocked(3, 3, vec![false; 9], Connectivity::Four).unwrap();
    let q = Query {
        start: Coord::new(0, 0),
        goal: Coord::new(2, 2),
    };
    let p = LearningParams {
        gamma: f64::NAN,
        ..LearningParams::default()
    };
    let e = plan(
        &grid,
        q,
        &p,
        &mut ChaCha8Rng::seed_from_u64(0),
        &mut Unmonitored,
    )
    .unwrap_err();
    assert_eq!(e.code(), "invalid_parameters");
}
