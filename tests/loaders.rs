//! Map loaders against independently derived figures.
//!
//! The expected counts come from `tests/tools/map_counts.py`, which decodes the images with its own
//! PGM/PNG code and applies the map_server formulas (the test command also runs it live).

mod common;

use common::{grid, load, map_path};
use tql_planner::core::cell::Coord;
use tql_planner::core::maps::image;

/// (file, width, height, free, occupied, unknown)
const EXPECTED: &[(&str, u32, u32, usize, usize, usize)] = &[
    ("aws_small_warehouse_005.yaml", 286, 423, 93698, 3673, 23607),
    ("nav2_depot.yaml", 604, 307, 179481, 5947, 0),
    ("turtlebot3_world.yaml", 384, 384, 7939, 795, 138722),
    ("arena2.map", 281, 209, 24311, 34418, 0),
    ("random-32-32-10.map", 32, 32, 922, 102, 0),
    ("rmtst01.map", 182, 50, 5623, 3477, 0),
];

#[test]
fn cell_counts_match_the_independent_derivation() {
    for &(file, w, h, free, occupied, unknown) in EXPECTED {
        let m = load(file);
        assert_eq!((m.width, m.height), (w, h), "{file}");
        let c = m.counts(65);
        assert_eq!(
            (c.free, c.occupied, c.unknown),
            (free, occupied, unknown),
            "{file}"
        );
    }
}

#[test]
fn map_server_rows_are_flipped_so_row_0_is_the_bottom() {
    let m = load("turtlebot3_world.yaml");
    let img = image::decode(&std::fs::read(map_path("turtlebot3_world.pgm")).unwrap()).unwrap();
    let (w, h) = (m.width, m.height);
    // Every bottom-row pixel of the image lands in data row 0, every top-row pixel in the last row.
    for x in 0..w {
        let bottom = img.pixel(x, h - 1)[0];
        let top = img.pixel(x, 0)[0];
        let expect = |shade: f64| {
            let occ = 1.0 - shade;
            if occ > 0.65 {
                100
            } else if occ < 0.196 {
                0
            } else {
                -1
            }
        };
        assert_eq!(m.data[x as usize], expect(bottom));
        assert_eq!(m.data[((h - 1) * w + x) as usize], expect(top));
    }
    assert_eq!(m.origin, [-10.0, -10.0, 0.0]);
    assert_eq!(m.resolution, 0.05);
}

#[test]
fn moving_ai_coordinates_follow_the_scen_convention() {
    // Every query endpoint of the scenario file must be a free cell: a transposed or flipped
    // reading would put many of them in obstacles.
    let g = grid("random-32-32-10.map");
    let queries = tql_planner::io::load_scen(&map_path("random-32-32-10.map.scen")).unwrap();
    assert!(queries.len() > 400);
    for q in &queries {
        for c in [
            Coord::new(q.start_x, q.start_y),
            Coord::new(q.goal_x, q.goal_y),
        ] {
            let cell = g.cell(c).expect("in the map");
            assert!(!g.is_blocked(cell), "{c} is blocked");
        }
    }
}

#[test]
fn broken_files_are_reported_not_panicked_on() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("m.yaml");
    std::fs::write(&yaml, "image: missing.pgm\nresolution: 0.05\norigin: [0,0,0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n").unwrap();
    let e = tql_planner::io::load_map(&yaml).unwrap_err();
    assert!(e.to_string().contains("missing.pgm"), "{e}");
    std::fs::write(dir.path().join("bad.pgm"), b"P5\n10 10\n255\n\x00\x00").unwrap();
    std::fs::write(&yaml, "image: bad.pgm\nresolution: 0.05\norigin: [0,0,0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n").unwrap();
    assert!(tql_planner::io::load_map(&yaml).is_err());
    let txt = dir.path().join("m.txt");
    std::fs::write(&txt, "x").unwrap();
    assert!(tql_planner::io::load_map(&txt).is_err());
}
