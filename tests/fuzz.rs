//! Fuzzing, proptest-style, in the suite: each target mutates the seed inputs of
//! `tests/fuzz_corpus` (byte edits, cuts, insertions, splices) or feeds arbitrary input, and
//! pins that the reader returns a value or a typed error: never a panic, a hang or an abort.
//! `PROPTEST_CASES=N cargo test --release --test fuzz` runs longer campaigns.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use tql_planner::core::maps::{image, map_server, movingai};

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_corpus")
        .join(name)
}

fn seed(name: &str) -> Vec<u8> {
    std::fs::read(corpus(name)).unwrap()
}

/// One edit of a byte string.
#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Insert(usize, Vec<u8>),
    Remove(usize, usize),
    Cut(usize),
    /// Copies a run of the input elsewhere (keeps structure that random bytes would not).
    Splice(usize, usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        2 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..9)).prop_map(|(i, v)| Edit::Insert(i, v)),
        2 => (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Remove(i, n)),
        1 => any::<usize>().prop_map(Edit::Cut),
        1 => (any::<usize>(), any::<usize>(), 1usize..32).prop_map(|(a, b, n)| Edit::Splice(a, b, n)),
    ]
}

fn mutate(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let len = bytes.len().max(1);
        match e {
            Edit::Set(i, b) => {
                if !bytes.is_empty() {
                    bytes[i % len] = *b;
                }
            }
            Edit::Insert(i, v) => {
                let at = i % (bytes.len() + 1);
                bytes.splice(at..at, v.iter().copied());
            }
            Edit::Remove(i, n) => {
                let at = i % len;
                let end = (at + n).min(bytes.len());
                if at < end {
                    bytes.drain(at..end);
                }
            }
            Edit::Cut(n) => bytes.truncate(n % (bytes.len() + 1)),
            Edit::Splice(a, b, n) => {
                if !bytes.is_empty() {
                    let from = a % bytes.len();
                    let run: Vec<u8> = bytes[from..(from + n).min(bytes.len())].to_vec();
                    let at = b % (bytes.len() + 1);
                    bytes.splice(at..at, run);
                }
            }
        }
    }
    bytes
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 0..6)
}

proptest! {
    /// map_server images (PGM and PNG) and YAML: decode, parse and threshold mutated seeds.
    #[test]
    fn map_server_loader_never_panics(which in 0..2usize, e in edits(), y in edits()) {
        let img = mutate(seed(["tiny.pgm", "tiny.png"][which]), &e);
        let decoded = image::decode(&img);
        let yaml_text = String::from_utf8_lossy(&mutate(seed("tiny.yaml"), &y)).into_owned();
        let yaml = map_server::parse_yaml(&yaml_text);
        if let (Ok(i), Ok(yml)) = (&decoded, &yaml) {
            let map = map_server::to_occupancy(yml, i);
            prop_assert_eq!(map.data.len() as u64, map.width as u64 * map.height as u64);
        }
    }

    /// Arbitrary bytes as an image and arbitrary text as a map_server YAML.
    #[test]
    fn map_server_loader_takes_arbitrary_input(bytes in prop::collection::vec(any::<u8>(), 0..256), text in ".{0,200}") {
        let _ = image::decode(&bytes);
        let _ = map_server::parse_yaml(&text);
    }

    /// Moving AI maps and scenarios.
    #[test]
    fn moving_ai_loader_never_panics(m in edits(), s in edits()) {
        let text = String::from_utf8_lossy(&mutate(seed("tiny.map"), &m)).into_owned();
        if let Ok(map) = movingai::parse_map(&text) {
            prop_assert_eq!(map.data.len() as u64, map.width as u64 * map.height as u64);
        }
        let scen = String::from_utf8_lossy(&mutate(seed("tiny.map.scen"), &s)).into_owned();
        let _ = movingai::parse_scen(&scen);
    }

    /// Parameter files, as the CLI's `--config` and the node's `--params-file` read them.
    #[test]
    fn parameter_file_parser_never_panics(e in edits(), text in ".{0,120}") {
        let mutated = String::from_utf8_lossy(&mutate(seed("params.yaml"), &e)).into_owned();
        for t in [&mutated, &text] {
            let mut s = tql_planner::settings::Settings::default();
            let _ = s.apply_params_file(t, "tql_planner");
            #[cfg(feature = "ros")]
            {
                let mut p = tql_planner::ros::params::NodeParams::default();
                let _ = p.apply_params_file(t, "tql_planner");
            }
        }
    }

    /// `--ros-args` command lines built from the parser's own vocabulary and arbitrary words.
    #[cfg(feature = "ros")]
    #[test]
    fn ros_args_parser_never_panics(words in prop::collection::vec(prop_oneof![
        Just("--ros-args".to_string()), Just("--".to_string()), Just("-r".to_string()),
        Just("--remap".to_string()), Just("-p".to_string()), Just("--param".to_string()),
        Just("--params-file".to_string()), Just("--log-level".to_string()), Just("-e".to_string()),
        Just("__ns:=/a".to_string()), Just("__node:=n".to_string()), Just("a:=b".to_string()),
        Just(":=".to_string()), Just("x:=".to_string()), Just("info".to_string()),
        ".{0,12}",
    ], 0..10)) {
        let _ = tql_planner::ros::args::parse(words);
    }

    /// rosbag2 bags (MCAP and sqlite3): mutated storage files are read and, when they read,
    /// replayed through the node's handlers.
    #[cfg(feature = "bags")]
    #[test]
    fn bag_reader_and_replay_never_panic(which in 0..2usize, e in edits()) {
        let (dir, file) = [("bag_mcap", "bag_mcap.mcap"), ("bag_sqlite3", "bag_sqlite3.db3")][which];
        let bytes = mutate(std::fs::read(corpus(dir).join(file)).unwrap(), &e);
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join(file);
        std::fs::write(&path, bytes).unwrap();
        if let Ok(bag) = tql_planner::ros::bag::read(&path) {
            let mut params = tql_planner::ros::params::NodeParams::default();
            params.settings.learning.max_episodes = 50;
            let _ = tql_planner::ros::node::replay::replay(&bag, params);
        }
    }
}
