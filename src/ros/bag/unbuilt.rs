//! The storages of a build without the `bags` feature: every read and write says so.

use super::{BagError, BagMessage};
use std::path::Path;

pub(super) fn read(path: &Path, _out: &mut [BagMessage]) -> Result<(), BagError> {
    Err(BagError::NotBuilt(path.to_path_buf()))
}

/// Writes nothing: this build has no MCAP writer.
pub fn write_mcap_bag(
    dir: &Path,
    _topic: &str,
    _messages: &[(u64, Vec<u8>)],
) -> Result<(), BagError> {
    Err(BagError::NotBuilt(dir.to_path_buf()))
}
