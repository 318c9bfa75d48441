//! rosbag2's MCAP storage: channels name the topic, their schema the ROS type; plus a writer
//! for bags of one topic (`tql_planner replay --out`).

use super::{io_error, BagError, BagMessage};
use std::collections::BTreeMap;
use std::path::Path;

pub(super) fn read(path: &Path, out: &mut Vec<BagMessage>) -> Result<(), BagError> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    let corrupt = |e: mcap::McapError| BagError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let stream = mcap::MessageStream::new(&bytes).map_err(corrupt)?;
    for m in stream {
        let m = m.map_err(corrupt)?;
        let msgtype = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        out.push(BagMessage {
            topic: m.channel.topic.clone(),
            msgtype,
            log_time_ns: m.log_time,
            data: m.data.into_owned(),
        });
    }
    Ok(())
}

/// `nav_msgs/msg/Path` with its dependencies, as rosbag2 stores message definitions.
const PATH_DEFINITION: &str = "std_msgs/Header header
geometry_msgs/PoseStamped[] poses
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/PoseStamped
std_msgs/Header header
Pose pose
================================================================================
MSG: geometry_msgs/Pose
Point position
Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
";

/// The QoS `plan` is published with (reliable, transient local, depth 1), in rosbag2's
/// serialisation: a YAML list, stored in the bag's metadata and in the MCAP channel's.
const LATCHED_QOS: &str = "- history: keep_last
  depth: 1
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 2147483647
    nsec: 4294967295
  lifespan:
    sec: 2147483647
    nsec: 4294967295
  liveliness: automatic
  liveliness_lease_duration:
    sec: 2147483647
    nsec: 4294967295
  avoid_ros_namespace_conventions: false";

/// Writes `messages` (log time in ns, CDR bytes) of `nav_msgs/msg/Path` on `topic` as a rosbag2
/// bag directory `dir` (MCAP storage, `metadata.yaml`), latched as the node publishes `plan`.
pub fn write_mcap_bag(
    dir: &Path,
    topic: &str,
    messages: &[(u64, Vec<u8>)],
) -> Result<(), BagError> {
    if dir.exists() {
        return Err(BagError::Io {
            path: dir.to_path_buf(),
            reason: "already exists".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("plans")
        .to_string();
    let file_name = format!("{name}_0.mcap");
    let file_path = dir.join(&file_name);
    let write_err = |e: mcap::McapError| io_error(&file_path, e);
    let file = std::fs::File::create(&file_path).map_err(|e| io_error(&file_path, e))?;
    // No chunks (a few messages in time order): every MCAP reader takes them, where readers
    // differ on compressed chunks and on this writer's chunk message indexes.
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .use_chunks(false)
        .create(std::io::BufWriter::new(file))
        .map_err(write_err)?;
    let schema = w
        .add_schema("nav_msgs/msg/Path", "ros2msg", PATH_DEFINITION.as_bytes())
        .map_err(write_err)?;
    // Channel ids from 1, as rosbag2 numbers its topics (some readers match them to topics).
    let channel_metadata =
        BTreeMap::from([("offered_qos_profiles".to_string(), LATCHED_QOS.to_string())]);
    let channel = w
        .add_channel_with_id(1, schema, topic, "cdr", &channel_metadata)
        .map_err(write_err)?;
    for (seq, (t, data)) in messages.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: seq as u32,
            log_time: *t,
            publish_time: *t,
        };
        w.write_to_known_channel(&header, data).map_err(write_err)?;
    }
    w.finish().map_err(write_err)?;
    let start = messages.first().map_or(0, |m| m.0);
    let duration = messages.last().map_or(0, |m| m.0) - start;
    let qos: String = LATCHED_QOS
        .lines()
        .map(|l| format!("      {l}\n"))
        .collect::<String>()
        .trim_end()
        .to_string();
    let metadata = format!(
        "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: {duration}
  starting_time:
    nanoseconds_since_epoch: {start}
  message_count: {count}
  topics_with_message_count:
  - message_count: {count}
    topic_metadata:
      name: {topic}
      type: nav_msgs/msg/Path
      serialization_format: cdr
      offered_qos_profiles:
{qos}
      type_description_hash: ''
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - {file_name}
  files:
  - path: {file_name}
    starting_time:
      nanoseconds_since_epoch: {start}
    duration:
      nanoseconds: {duration}
    message_count: {count}
  custom_data: {{}}
  ros_distro: ''
",
        count = messages.len()
    );
    let meta_path = dir.join("metadata.yaml");
    std::fs::write(&meta_path, metadata).map_err(|e| io_error(&meta_path, e))
}
