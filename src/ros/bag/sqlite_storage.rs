//! rosbag2's sqlite3 storage: tables `topics` (id, name, type, ...) and `messages` (topic_id,
//! timestamp, data).

use super::{BagError, BagMessage};
use rusqlite::{Connection, OpenFlags};
use std::collections::HashMap;
use std::path::Path;

pub(super) fn read(path: &Path, out: &mut Vec<BagMessage>) -> Result<(), BagError> {
    let corrupt = |e: rusqlite::Error| BagError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let db = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(corrupt)?;
    let mut topics = HashMap::new();
    let mut q = db
        .prepare("SELECT id, name, type FROM topics")
        .map_err(corrupt)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
            ))
        })
        .map_err(corrupt)?;
    for row in rows {
        let (id, name, ty) = row.map_err(corrupt)?;
        topics.insert(id, (name, ty));
    }
    let mut q = db
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(corrupt)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, i64>(1)?,
                r.get::<_, Vec<u8>>(2)?,
            ))
        })
        .map_err(corrupt)?;
    for row in rows {
        let (topic_id, t, data) = row.map_err(corrupt)?;
        let Some((topic, msgtype)) = topics.get(&topic_id) else {
            return Err(BagError::Corrupt {
                path: path.to_path_buf(),
                reason: format!("a message of unknown topic id {topic_id}"),
            });
        };
        out.push(BagMessage {
            topic: topic.clone(),
            msgtype: msgtype.clone(),
            log_time_ns: t.max(0) as u64,
            data,
        });
    }
    Ok(())
}
