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
