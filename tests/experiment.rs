//! `experiment` and `bench` on small maps: output files of the right shape, sane figures.

mod common;

use common::{cli_json, map_path};
use std::path::Path;

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn is_png(p: &Path) -> bool {
    std::fs::read(p).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG"))
}

#[test]
fn learning_curves_have_one_row_per_method_run_and_episode() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_path("paper_env.map");
    let (code, v) = cli_json(&[
        "experiment",
        "--map",
        &s(&map),
        "--start",
        "0,19",
        "--goal",
        "19,0",
        "--episodes",
        "30",
        "--runs",
        "2",
        "--out",
        &s(dir.path()),
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    let csv = std::fs::read_to_string(dir.path().join("curves.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("method,run,episode,steps"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // The paper's four methods and the planner's defaults beside them.
    assert_eq!(rows.len(), 5 * 2 * 30);
    let optimal = v["optimal_length"].as_u64().unwrap();
    // The paper's grid by default: 4-connected unit moves (23 moves under octile moves).
    assert_eq!(v["connectivity"], 4);
    assert_eq!(optimal, 38);
    // An episode that reaches the goal takes at least the optimal number of moves.
    assert!(rows.iter().all(|r| r[3].parse::<u64>().unwrap() >= optimal));
    for m in ["q_boltzmann", "q_egreedy", "tql", "tql_rwkt", "default"] {
        let per = &v["methods"][m];
        let finals = per["final_path_length"]["per_run"].as_array().unwrap();
        assert_eq!(finals.len(), 2);
        for f in finals.iter().filter(|f| !f.is_null()) {
            assert!(f.as_u64().unwrap() >= optimal, "{m}: {f}");
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["methods"], v["methods"]);
    assert!(is_png(&dir.path().join("curves.png")));
    assert!(is_png(&dir.path().join("mean_curves.png")));
}

#[test]
fn experiments_run_on_the_grid_settings_the_user_gives() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_path("paper_env.map");
    let (code, v) = cli_json(&[
        "experiment",
        "--map",
        &s(&map),
        "--start",
        "0,19",
        "--goal",
        "19,0",
        "--episodes",
        "5",
        "--runs",
        "1",
        "--methods",
        "tql",
        "--set",
        "connectivity=8",
        "--out",
        &s(dir.path()),
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["connectivity"], 8);
    assert_eq!(v["optimal_length"], 23);
}

#[test]
fn random_goals_compare_transfer_against_plain_tql() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_path("paper_env.map");
    let (code, v) = cli_json(&[
        "experiment",
        "--map",
        &s(&map),
        "--start",
        "0,19",
        "--random-goals",
        "4",
        "--episodes",
        "300",
        "--out",
        &s(dir.path()),
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["goals"].as_array().unwrap().len(), 4);
    let csv = std::fs::read_to_string(dir.path().join("random_goals.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 2);
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if let (Ok(len), Ok(opt)) = (f[5].parse::<u64>(), f[6].parse::<u64>()) {
            assert!(len >= opt, "{line}");
        }
    }
    let c = &v["comparison"];
    let total: u64 = ["fewer", "equal", "more"]
        .iter()
        .map(|k| c[k].as_u64().unwrap())
        .sum();
    assert_eq!(total, 4);
    assert!(is_png(&dir.path().join("random_goals.png")));
}

#[test]
fn bench_reports_every_method_against_astar() {
    let map = map_path("random-32-32-10.map");
    let scen = map_path("random-32-32-10.map.scen");
    let (code, v) = cli_json(&[
        "bench",
        "--map",
        &s(&map),
        "--scen",
        &s(&scen),
        "--queries",
        "4",
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["astar_ms"]["per_query"].as_array().unwrap().len(), 4);
    for m in ["q_boltzmann", "q_egreedy", "tql", "tql_rwkt"] {
        let r = &v[m];
        assert_eq!(r["queries"], 4, "{m}");
        for q in r["per_query"].as_array().unwrap() {
            let (cost, optimal) = (
                q["path_cost"].as_f64().unwrap(),
                q["optimal_cost"].as_f64().unwrap(),
            );
            assert!(cost >= optimal - 1e-9, "{m}: {cost} < {optimal}");
        }
        assert!(r["mean_cost_ratio"].as_f64().unwrap() >= 1.0 - 1e-12);
        assert!(r["max_cost_ratio"].as_f64() >= r["mean_cost_ratio"].as_f64());
        assert!(r["p95_learn_ms"].as_f64() >= r["median_learn_ms"].as_f64());
        // Pages of the table are allocated as learning writes them: never more than 8 actions of
        // f64, a state value (8), a remembered row best (16) and formula 5's counts (a byte a
        // move, 8) a cell, plus the four page indices and three bits (written row, exact, next
        // to exact; a zero table: 8 f32 and the row best, 36).
        let bytes = r["q_table_bytes_per_cell"].as_f64().unwrap();
        assert!(
            bytes > 0.0 && bytes <= 64.0 + 8.0 + 16.0 + 8.0 + 4.0 * 16.0 / 256.0 + 3.0 / 8.0,
            "{m}: {bytes}"
        );
    }
}

#[test]
fn bench_samples_random_pairs_on_a_ros_map() {
    let map = map_path("turtlebot3_world.yaml");
    let (code, v) = cli_json(&[
        "bench",
        "--map",
        &s(&map),
        "--queries",
        "2",
        "--methods",
        "tql",
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["queries"].as_array().unwrap().len(), 2);
    assert_eq!(v["tql"]["found_share"], 1.0);
}
