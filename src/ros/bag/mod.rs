//! rosbag2 bags without ROS: a bag directory (`metadata.yaml` and its storage files) or a single
//! storage file, MCAP (`.mcap`, the `mcap` crate) or sqlite3 (`.db3`). Messages stay CDR bytes;
//! [`decode`] reads them with the node's own serde types, [`write_mcap_bag`] writes a bag.

#[cfg(feature = "bags")]
mod mcap_storage;
mod metadata;
#[cfg(feature = "bags")]
mod sqlite_storage;
#[cfg(not(feature = "bags"))]
mod unbuilt;
#[cfg(not(feature = "bags"))]
use unbuilt as mcap_storage;
#[cfg(not(feature = "bags"))]
use unbuilt as sqlite_storage;

pub use mcap_storage::write_mcap_bag;

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// One recorded message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagMessage {
    /// Topic name as recorded (e.g. `/map`).
    pub topic: String,
    /// ROS type name (e.g. `nav_msgs/msg/OccupancyGrid`).
    pub msgtype: String,
    /// Log (receive) time, nanoseconds since the epoch.
    pub log_time_ns: u64,
    /// The CDR bytes, with their 4-byte encapsulation header.
    pub data: Vec<u8>,
}

/// The storage a bag uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// MCAP files.
    Mcap,
    /// sqlite3 `.db3` files.
    Sqlite3,
}

/// A bag's messages, in log-time order (stable for equal times).
#[derive(Debug)]
pub struct Bag {
    /// Its storage.
    pub storage: Storage,
    /// Its messages.
    pub messages: Vec<BagMessage>,
}

/// Why a bag cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// Nothing at the path.
    #[error("no bag at {0}")]
    Missing(PathBuf),
    /// `metadata.yaml` is unreadable or lacks what a rosbag2 bag has.
    #[error("{path}: bad metadata.yaml: {reason}")]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A storage other than MCAP and sqlite3, or a file of neither kind.
    #[error("{path}: unknown storage '{storage}' (known: mcap, sqlite3)")]
    UnknownStorage {
        /// The bag or file.
        path: PathBuf,
        /// The storage identifier or file extension.
        storage: String,
    },
    /// A storage file that is cut short or damaged.
    #[error("{path}: truncated or corrupt: {reason}")]
    Corrupt {
        /// The storage file.
        path: PathBuf,
        /// What the reader found.
        reason: String,
    },
    /// This build reads and writes no storage: it was built without the `bags` feature.
    #[error("{0}: this build has no bag storage (built without the `bags` feature, which is on by default: `cargo build --release`)")]
    NotBuilt(PathBuf),
    /// Reading or writing failed.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's message.
        reason: String,
    },
}

impl BagError {
    /// A stable machine-readable code for JSON output.
    pub fn code(&self) -> &'static str {
        match self {
            BagError::Missing(_) => "missing_bag",
            BagError::Metadata { .. } => "bad_metadata",
            BagError::UnknownStorage { .. } => "unknown_storage",
            BagError::Corrupt { .. } => "corrupt_bag",
            BagError::NotBuilt(_) => "no_bag_storage",
            BagError::Io { .. } => "io_error",
        }
    }
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> BagError {
    BagError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Reads a bag directory or a single `.mcap` / `.db3` file.
pub fn read(path: &Path) -> Result<Bag, BagError> {
    if !path.exists() {
        return Err(BagError::Missing(path.to_path_buf()));
    }
    let (storage, files) = if path.is_dir() {
        let meta = path.join("metadata.yaml");
        if meta.exists() {
            let m = metadata::read(&meta)?;
            let storage =
                storage_named(&m.storage_identifier).ok_or_else(|| BagError::UnknownStorage {
                    path: path.to_path_buf(),
                    storage: m.storage_identifier.clone(),
                })?;
            let files: Vec<PathBuf> = m.relative_file_paths.iter().map(|f| path.join(f)).collect();
            (storage, files)
        } else {
            storage_files(path)?
        }
    } else {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or_default()
            .to_string();
        let storage = match ext.as_str() {
            "mcap" => Storage::Mcap,
            "db3" => Storage::Sqlite3,
            _ => {
                return Err(BagError::UnknownStorage {
                    path: path.to_path_buf(),
                    storage: ext,
                })
            }
        };
        (storage, vec![path.to_path_buf()])
    };
    let mut messages = Vec::new();
    for f in &files {
        if !f.exists() {
            return Err(BagError::Missing(f.clone()));
        }
        match storage {
            Storage::Mcap => mcap_storage::read(f, &mut messages)?,
            Storage::Sqlite3 => sqlite_storage::read(f, &mut messages)?,
        }
    }
    messages.sort_by_key(|m| m.log_time_ns);
    Ok(Bag { storage, messages })
}

fn storage_named(id: &str) -> Option<Storage> {
    match id {
        "mcap" => Some(Storage::Mcap),
        "sqlite3" => Some(Storage::Sqlite3),
        _ => None,
    }
}

/// A directory without metadata.yaml: its `.mcap` or `.db3` files, in name order.
fn storage_files(dir: &Path) -> Result<(Storage, Vec<PathBuf>), BagError> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io_error(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("mcap" | "db3")))
        .collect();
    found.sort();
    let Some(first) = found.first() else {
        return Err(BagError::Metadata {
            path: dir.join("metadata.yaml"),
            reason: "missing, and no .mcap or .db3 file in the directory".into(),
        });
    };
    let storage = if first.extension().is_some_and(|e| e == "mcap") {
        Storage::Mcap
    } else {
        Storage::Sqlite3
    };
    let ext = if storage == Storage::Mcap {
        "mcap"
    } else {
        "db3"
    };
    found.retain(|p| p.extension().is_some_and(|e| e == ext));
    Ok((storage, found))
}

/// Why a message's bytes are not the type they claim to be.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// Shorter than the encapsulation header.
    #[error("message of {0} bytes has no CDR header")]
    TooShort(usize),
    /// An encapsulation other than plain CDR.
    #[error("unsupported CDR encapsulation {0:#04x}{1:02x}")]
    Encapsulation(u8, u8),
    /// The body does not decode as the type.
    #[error("does not decode: {0}")]
    Body(String),
}

/// Decodes CDR bytes (with the encapsulation header) as `T`.
pub fn decode<T: DeserializeOwned>(data: &[u8]) -> Result<T, DecodeError> {
    use byteorder::{BigEndian, LittleEndian};
    if data.len() < 4 {
        return Err(DecodeError::TooShort(data.len()));
    }
    let body = &data[4..];
    let r = match (data[0], data[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, BigEndian>(body),
        (a, b) => return Err(DecodeError::Encapsulation(a, b)),
    };
    r.map(|(v, _)| v)
        .map_err(|e| DecodeError::Body(e.to_string()))
}

/// Encodes `value` as little-endian CDR with its encapsulation header.
pub fn encode<T: serde::Serialize>(value: &T) -> Result<Vec<u8>, DecodeError> {
    let body = cdr_encoding::to_vec::<T, byteorder::LittleEndian>(value)
        .map_err(|e| DecodeError::Body(e.to_string()))?;
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend_from_slice(&body);
    Ok(out)
}

#[cfg(all(test, feature = "bags"))]
mod tests {
    use super::*;
    use crate::ros::msgs::nav_msgs::Path as PathMsg;
    use crate::ros::msgs::std_msgs::Header;

    fn path_msg(frame: &str) -> PathMsg {
        PathMsg {
            header: Header {
                stamp: Default::default(),
                frame_id: frame.into(),
            },
            poses: Vec::new(),
        }
    }

    #[test]
    fn a_written_bag_reads_back_message_for_message() {
        let dir = tempfile::tempdir().unwrap();
        let bag_dir = dir.path().join("plans");
        let msgs: Vec<(u64, Vec<u8>)> = (0..3)
            .map(|i| (10 + i, encode(&path_msg(&format!("f{i}"))).unwrap()))
            .collect();
        write_mcap_bag(&bag_dir, "/plan", &msgs).unwrap();
        let bag = read(&bag_dir).unwrap();
        assert_eq!(bag.storage, Storage::Mcap);
        assert_eq!(bag.messages.len(), 3);
        for (m, (t, data)) in bag.messages.iter().zip(&msgs) {
            assert_eq!(
                (m.topic.as_str(), m.msgtype.as_str()),
                ("/plan", "nav_msgs/msg/Path")
            );
            assert_eq!((m.log_time_ns, &m.data), (*t, data));
        }
        let back: PathMsg = decode(&bag.messages[2].data).unwrap();
        assert_eq!(back.header.frame_id, "f2");
        // Writing over an existing bag is refused.
        assert!(matches!(
            write_mcap_bag(&bag_dir, "/plan", &msgs),
            Err(BagError::Io { .. })
        ));
    }

    #[test]
    fn damaged_files_and_bytes_are_errors_not_panics() {
        let dir = tempfile::tempdir().unwrap();
        let bag_dir = dir.path().join("b");
        let msgs = vec![(1, encode(&path_msg("map")).unwrap())];
        write_mcap_bag(&bag_dir, "/plan", &msgs).unwrap();
        let file = bag_dir.join("b_0.mcap");
        let bytes = std::fs::read(&file).unwrap();
        for cut in [0, 8, bytes.len() / 2, bytes.len() - 1] {
            std::fs::write(&file, &bytes[..cut]).unwrap();
            assert!(
                matches!(read(&bag_dir), Err(BagError::Corrupt { .. })),
                "cut at {cut}"
            );
        }
        let other = dir.path().join("x.bag");
        std::fs::write(&other, b"#ROSBAG V2.0").unwrap();
        assert!(matches!(read(&other), Err(BagError::UnknownStorage { .. })));
        assert!(matches!(
            read(&dir.path().join("none")),
            Err(BagError::Missing(_))
        ));
        assert!(matches!(
            decode::<PathMsg>(&[0, 1]),
            Err(DecodeError::TooShort(2))
        ));
        assert!(matches!(
            decode::<PathMsg>(&[0, 9, 0, 0]),
            Err(DecodeError::Encapsulation(0, 9))
        ));
        assert!(matches!(
            decode::<PathMsg>(&[0, 1, 0, 0, 200]),
            Err(DecodeError::Body(_))
        ));
    }
}
