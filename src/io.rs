//! Reading maps and scenario files from disk, by file type.

use crate::core::maps::{image, map_server, movingai, MapError, OccupancyMap};
use std::path::{Path, PathBuf};

/// Why a file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid map or scenario.
    #[error("{path}: {source}")]
    Map {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: MapError,
    },
    /// The file's type cannot be told from its name.
    #[error("{0}: unknown map type (expected .yaml/.yml for map_server or .map for Moving AI)")]
    UnknownType(PathBuf),
}

fn read(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn text(path: &Path) -> Result<String, LoadError> {
    String::from_utf8(read(path)?).map_err(|_| LoadError::Map {
        path: path.to_path_buf(),
        source: MapError::Yaml("the file is not UTF-8 text".into()),
    })
}

/// Whether `path` names a Moving AI map (by extension).
pub fn is_moving_ai(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "map")
}

/// Loads a map_server YAML map or a Moving AI `.map` file.
pub fn load_map(path: &Path) -> Result<OccupancyMap, LoadError> {
    let map_err = |source| LoadError::Map {
        path: path.to_path_buf(),
        source,
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some("map") => movingai::parse_map(&text(path)?).map_err(map_err),
        Some("yaml") | Some("yml") => {
            let yaml = map_server::parse_yaml(&text(path)?).map_err(map_err)?;
            let image_path = path.parent().unwrap_or(Path::new(".")).join(&yaml.image);
            let bytes = read(&image_path)?;
            let img = image::decode(&bytes).map_err(|source| LoadError::Map {
                path: image_path.clone(),
                source,
            })?;
            Ok(map_server::to_occupancy(&yaml, &img))
        }
        _ => Err(LoadError::UnknownType(path.to_path_buf())),
    }
}

/// Loads a Moving AI `.scen` file.
pub fn load_scen(path: &Path) -> Result<Vec<movingai::ScenQuery>, LoadError> {
    movingai::parse_scen(&text(path)?).map_err(|source| LoadError::Map {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `map` as a map_server map in `mode: raw` (each pixel the cell's value 0..=100, 255 for
/// unknown, top row first) to `yaml_path` and a PGM beside it with the same stem.
pub fn write_raw_map(map: &OccupancyMap, yaml_path: &Path) -> Result<(), LoadError> {
    let io_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| LoadError::Io { path, source }
    };
    let stem = yaml_path
        .file_stem()
        .map_or_else(|| "costmap".into(), |s| s.to_string_lossy().into_owned());
    let image_name = format!("{stem}.pgm");
    let image_path = yaml_path.with_file_name(&image_name);
    let mut pgm = format!("P5\n{} {}\n255\n", map.width, map.height).into_bytes();
    let w = map.width as usize;
    for row in (0..map.height as usize).rev() {
        pgm.extend(
            map.data[row * w..(row + 1) * w]
                .iter()
                .map(|&v| if v < 0 { 255 } else { v as u8 }),
        );
    }
    std::fs::write(&image_path, pgm).map_err(io_err(&image_path))?;
    let yaml = format!(
        "image: {image_name}\nmode: raw\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n",
        map.resolution, map.origin[0], map.origin[1], map.origin[2]
    );
    std::fs::write(yaml_path, yaml).map_err(io_err(yaml_path))
}
