//! `metadata.yaml` of a rosbag2 bag: the parts a reader needs.

use super::BagError;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
struct File {
    rosbag2_bagfile_information: Information,
}

/// What the reader takes from `metadata.yaml`.
#[derive(Deserialize)]
pub(super) struct Information {
    pub(super) storage_identifier: String,
    pub(super) relative_file_paths: Vec<String>,
}

pub(super) fn read(path: &Path) -> Result<Information, BagError> {
    let text = std::fs::read_to_string(path).map_err(|e| super::io_error(path, e))?;
    let f: File = serde_yaml::from_str(&text).map_err(|e| BagError::Metadata {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let info = f.rosbag2_bagfile_information;
    if info.relative_file_paths.is_empty() {
        return Err(BagError::Metadata {
            path: path.to_path_buf(),
            reason: "relative_file_paths is empty".into(),
        });
    }
    if info
        .relative_file_paths
        .iter()
        .any(|p| Path::new(p).is_absolute() || p.contains(".."))
    {
        return Err(BagError::Metadata {
            path: path.to_path_buf(),
            reason: "relative_file_paths must stay inside the bag directory".into(),
        });
    }
    Ok(info)
}
