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

/// Each kind of bad map_server file is an error naming the problem; a 16-bit PNG is not bad:
/// it is read at its full depth and thresholded like an 8-bit one, as map_server does.
#[test]
fn bad_map_files_name_the_problem_and_16_bit_pngs_are_read_at_full_depth() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let meta = "resolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    std::fs::write(dir.path().join("magic.pgm"), b"P7\n4 3\n255\n000000000000").unwrap();
    std::fs::write(dir.path().join("short.pgm"), b"P5\n4 3\n255\n\x00\x00\x00").unwrap();
    std::fs::write(
        dir.path().join("ok.pgm"),
        b"P5\n4 3\n255\n\x00\x00\x00\x00\xfe\xfe\xfe\xfe\xcd\xcd\xcd\xcd",
    )
    .unwrap();
    let cases = [
        (yaml("a.yaml", &format!("image: magic.pgm\n{meta}")), "unsupported image format"),
        (yaml("b.yaml", &format!("image: short.pgm\n{meta}")), "shorter than width*height"),
        (yaml("c.yaml", &format!("image: nothere.pgm\n{meta}")), "nothere.pgm"),
        (yaml("d.yaml", meta), "missing key 'image'"),
        (yaml("e.yaml", "image: ok.pgm\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"), "missing key 'resolution'"),
        (yaml("f.yaml", "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.2\n"), "missing key 'occupied_thresh'"),
        (yaml("g.yaml", "image: ok.pgm\nresolution: fast\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"), "'resolution' must be a number"),
        (yaml("h.yaml", "image: ok.pgm\nresolution: 0.05\norigin: 5\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"), "'origin' must be a list"),
        (yaml("i.yaml", "[not, a, mapping"), "map YAML"),
    ];
    for (path, why) in &cases {
        let e = tql_planner::io::load_map(path).unwrap_err().to_string();
        assert!(e.contains(why), "{}: {e}", path.display());
    }
    // 16-bit grey: 0 (black), 30000, 50000 and 65535 (white) read as occupied, unknown, unknown
    // and free with thresholds 0.65 / 0.196, exactly as 8-bit 0, 117, 195, 255 would.
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, 4, 1);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        let px: Vec<u8> = [0u16, 30000, 50000, 65535]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        w.write_image_data(&px).unwrap();
    }
    std::fs::write(dir.path().join("deep.png"), &png_bytes).unwrap();
    let map =
        tql_planner::io::load_map(&yaml("deep.yaml", &format!("image: deep.png\n{meta}"))).unwrap();
    assert_eq!(map.data, vec![100, -1, -1, 0]);
}
