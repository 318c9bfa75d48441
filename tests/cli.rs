//! The `tql_planner` command line: JSON shape, exit codes and messages for bad input.

mod common;

use common::{cli, cli_json, default_grid, map_path};
use tql_planner::core::cell::{CellId, Coord};
use tql_planner::core::path::Path;

fn s(p: std::path::PathBuf) -> String {
    p.display().to_string()
}

#[test]
fn plan_json_has_every_documented_key_and_a_valid_path() {
    let map = s(map_path("random-32-32-10.map"));
    let scen = s(map_path("random-32-32-10.map.scen"));
    let (code, v) = cli_json(&[
        "plan", "--map", &map, "--scen", &scen, "--query", "3", "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    for key in [
        "status",
        "method",
        "start",
        "goal",
        "path",
        "path_length",
        "path_cost",
        "path_distance",
        "optimal_length",
        "optimal_cost",
        "optimal",
        "converged",
        "converged_at_episode",
        "episodes",
        "episode_lengths",
        "learn_ms",
        "astar_ms",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["status"], "ok");
    assert_eq!(v["method"], "tql_rwkt");
    let g = default_grid("random-32-32-10.map");
    let cells: Vec<CellId> = v["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            g.cell(Coord::new(p[0].as_i64().unwrap(), p[1].as_i64().unwrap()))
                .unwrap()
        })
        .collect();
    let start = *cells.first().unwrap();
    let goal = *cells.last().unwrap();
    Path::new(cells.clone()).validate(&g, start, goal).unwrap();
    assert_eq!(v["path_length"].as_u64().unwrap() as usize, cells.len() - 1);
    let cost = Path::new(cells.clone()).cost(&g);
    assert!((v["path_cost"].as_f64().unwrap() - cost).abs() < 1e-9);
    assert!(cost >= v["optimal_cost"].as_f64().unwrap() - 1e-9);
    assert_eq!(
        v["episode_lengths"].as_array().unwrap().len() as u64,
        v["episodes"].as_u64().unwrap()
    );
}

#[test]
fn same_seed_same_plan_on_a_ros_map() {
    let map = s(map_path("turtlebot3_world.yaml"));
    let args = [
        "plan", "--map", &map, "--start", "170,180", "--goal", "215,200", "--seed", "9", "--json",
    ];
    let (c1, a) = cli_json(&args);
    let (c2, b) = cli_json(&args);
    assert_eq!((c1, c2), (0, 0), "{a}");
    assert_eq!(a["path"], b["path"]);
    assert_eq!(a["episode_lengths"], b["episode_lengths"]);
}

#[test]
fn bad_queries_get_codes_messages_and_exit_statuses() {
    let map = s(map_path("random-32-32-10.map"));
    let plan = |start: &str, goal: &str| {
        cli_json(&[
            "plan", "--map", &map, "--start", start, "--goal", goal, "--json",
        ])
    };
    let (code, v) = plan("40,0", "1,1");
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (5, Some("start_outside_map"))
    );
    // (7,0) is '@' in the first row of the file.
    let (code, v) = plan("0,0", "7,0");
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (6, Some("goal_occupied"))
    );
    assert!(v["error"]["message"].as_str().unwrap().contains("7,0"));
    let (code, v) = plan("0,0", "x");
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (2, Some("invalid_arguments"))
    );
}

#[test]
fn an_enclosed_goal_is_unreachable_before_any_learning() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("walled.map");
    std::fs::write(
        &m,
        "type octile\nheight 3\nwidth 5\nmap\n..@..\n..@..\n..@..\n",
    )
    .unwrap();
    let (code, v) = cli_json(&[
        "plan",
        "--map",
        &s(m),
        "--start",
        "0,0",
        "--goal",
        "4,2",
        "--json",
    ]);
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (7, Some("goal_unreachable"))
    );
}

#[test]
fn bad_maps_and_parameters_are_named() {
    let (code, v) = cli_json(&[
        "plan",
        "--map",
        "nowhere.yaml",
        "--start",
        "0,0",
        "--goal",
        "1,1",
        "--json",
    ]);
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (3, Some("map_load_failed"))
    );
    let map = s(map_path("random-32-32-10.map"));
    let (code, v) = cli_json(&[
        "plan", "--map", &map, "--start", "0,0", "--goal", "1,1", "--set", "alpha=2", "--json",
    ]);
    assert_eq!(
        (code, v["error"]["code"].as_str()),
        (4, Some("invalid_parameters"))
    );
    assert!(v["error"]["message"].as_str().unwrap().contains("alpha"));
    let (code, _) = cli_json(&[
        "plan", "--map", &map, "--start", "0,0", "--goal", "1,1", "--method", "sarsa", "--json",
    ]);
    assert_eq!(code, 4);
    // Without --json the message goes to stderr, readable, and nothing panics.
    let out = cli(&[
        "plan",
        "--map",
        &map,
        "--start",
        "0,0",
        "--goal",
        "1,1",
        "--set",
        "gamma=1.5",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4));
    assert!(err.contains("gamma") && !err.contains("panicked"), "{err}");
}

#[test]
fn config_files_in_ros_format_set_the_learner() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("p.yaml");
    std::fs::write(
        &cfg,
        "tql_planner:\n  ros__parameters:\n    method: q_egreedy\n    max_episodes: 30\n",
    )
    .unwrap();
    let map = s(map_path("random-32-32-10.map"));
    let (code, v) = cli_json(&[
        "plan",
        "--map",
        &map,
        "--start",
        "0,0",
        "--goal",
        "5,5",
        "--config",
        &s(cfg),
        "--json",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["method"], "q_egreedy");
    assert!(v["episodes"].as_u64().unwrap() <= 30);
}

#[test]
fn map_info_reports_size_origin_and_counts() {
    let (code, v) = cli_json(&[
        "map-info",
        "--map",
        &s(map_path("nav2_depot.yaml")),
        "--json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(604), Some(307))
    );
    assert_eq!(v["resolution"].as_f64(), Some(0.05));
    assert_eq!(v["origin"], serde_json::json!([0.0, 0.0, 0.0]));
    let total = ["free", "occupied", "unknown"]
        .iter()
        .map(|k| v[k].as_u64().unwrap())
        .sum::<u64>();
    assert!(total <= 604 * 307);
}

#[test]
fn coordinates_in_every_spelling_and_argument_errors_under_json_get_the_json_error_object() {
    let map = s(map_path("random-32-32-10.map"));
    // Negative coordinates are coordinates, with or without `=`: outside the map, exit 5.
    for start in [&["--start", "-1,3"][..], &["--start=-1,3"][..]] {
        let mut args = vec!["plan", "--map", &map];
        args.extend_from_slice(start);
        args.extend_from_slice(&["--goal", "5,5", "--json"]);
        let (code, v) = cli_json(&args);
        assert_eq!(
            (code, v["error"]["code"].as_str()),
            (5, Some("start_outside_map")),
            "{v}"
        );
    }
    // Malformed coordinates and clap's own refusals: the JSON error object and exit 2.
    for bad in [
        vec!["--start", "1,", "--goal", "5,5"],
        vec!["--start", "a,b", "--goal", "5,5"],
        vec!["--start", "1e99,2", "--goal", "5,5"],
        vec!["--start", "1,1", "--goal", "5,5", "--bogus"],
        vec!["--start", "1,1"],
    ] {
        let mut args = vec!["plan", "--map", map.as_str()];
        args.extend_from_slice(&bad);
        args.push("--json");
        let (code, v) = cli_json(&args);
        assert_eq!(code, 2, "{bad:?}: {v}");
        assert_eq!(v["status"], "error");
        assert_eq!(v["error"]["code"], "invalid_arguments", "{bad:?}");
        assert!(!v["error"]["message"].as_str().unwrap().is_empty());
    }
}
