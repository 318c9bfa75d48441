rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 200000000
  files:
  - duration:
      nanoseconds: 200000000
    message_count: 4
    path: bag_mcap.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 4
  relative_file_paths:
  - bag_mcap.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /map
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/OccupancyGrid
      type_description_hash: 
        RIHS01_8d348150c12913a31ee0ec170fbf25089e4745d17035792a1ba94d6f0bc0cfc7
  - message_count: 1
    topic_metadata:
      name: /tf
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /goal_pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  version: 9
