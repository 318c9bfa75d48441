//! A watching monitor (what the live view uses) sees every episode as it ends: the table growing,
//! the cells the deep tests expanded, the greedy path; and watching changes nothing learned.
#![cfg(feature = "live")]

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tql_planner::core::cell::Coord;
use tql_planner::core::episodes::{EpisodeView, Monitor};
use tql_planner::core::planner::{plan, Query};
use tql_planner::live::held_cells;
use tql_planner::settings::Settings;

#[derive(Default)]
struct Recorder {
    episodes: Vec<u32>,
    held: Vec<usize>,
    tested: Vec<usize>,
    greedy: Vec<Option<usize>>,
}

impl Monitor for Recorder {
    fn watches(&self) -> bool {
        true
    }
    fn episode_seen(&mut self, v: &EpisodeView<'_>) {
        self.episodes.push(v.report.episode);
        self.held.push(held_cells(v.grid, v.q).len());
        self.tested.push(v.tested.len());
        self.greedy.push(v.greedy.map(|p| p.moves()));
        assert_eq!(v.greedy.map(|p| p.moves()), v.report.greedy_length);
        assert!(v.tested.iter().all(|c| c.index() < v.grid.len()));
    }
}

fn query() -> Query {
    let s = &tql_planner::io::load_scen(&common::map_path("random-32-32-10.map.scen")).unwrap()[5];
    Query {
        start: Coord::new(s.start_x, s.start_y),
        goal: Coord::new(s.goal_x, s.goal_y),
    }
}

#[test]
fn a_watched_default_run_shows_each_episode_its_tests_and_learns_what_an_unwatched_one_does() {
    let settings = Settings::default();
    let grid = common::default_grid("random-32-32-10.map");
    let mut seen = Recorder::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let watched = plan(&grid, query(), &settings.learning, &mut rng, &mut seen).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let plain = plan(
        &grid,
        query(),
        &settings.learning,
        &mut rng,
        &mut tql_planner::core::episodes::Unmonitored,
    )
    .unwrap();
    assert_eq!(watched.learning.path, plain.learning.path);
    assert_eq!(
        watched.learning.episode_lengths,
        plain.learning.episode_lengths
    );
    assert_eq!(
        seen.episodes,
        (1..=watched.learning.episodes).collect::<Vec<_>>()
    );
    // The default profile's deep tests expand cells; the per-episode lists add up to the total.
    assert!(seen.tested.iter().all(|&n| n > 0), "{:?}", seen.tested);
    assert_eq!(
        seen.tested.iter().sum::<usize>() as u64,
        watched.learning.lookahead_tested
    );
    assert!(
        seen.held.windows(2).all(|w| w[0] <= w[1]),
        "{:?}",
        seen.held
    );
    assert!(*seen.held.last().unwrap() > 0);
}

#[test]
fn a_watched_paper_run_holds_more_cells_as_episodes_go_and_has_no_deep_tests() {
    let settings = Settings {
        learning: tql_planner::core::params::LearningParams::paper(),
        ..Settings::default()
    };
    let grid = common::grid("random-32-32-10.map");
    let mut seen = Recorder::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let out = plan(&grid, query(), &settings.learning, &mut rng, &mut seen).unwrap();
    assert_eq!(seen.episodes.len() as u32, out.learning.episodes);
    assert!(seen.tested.iter().all(|&n| n == 0));
    assert!(seen.held.windows(2).all(|w| w[0] <= w[1]));
    assert!(seen.held.first() < seen.held.last(), "{:?}", seen.held);
}
