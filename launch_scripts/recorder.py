#!/usr/bin/env python3
"""Records topics into a rosbag2 bag (MCAP or sqlite3), like `ros2 bag record`: each message's
CDR bytes as received, with the log time, the type's definition and the QoS it was offered with
(latched topics are recorded as transient local, so a replay serves them to late joiners).

  recorder.py OUT_BAG [--storage mcap|sqlite3] [TOPIC[:TYPE] ...]

TOPIC defaults to the node's outputs (plan, planner_status, q_value_markers); TYPE
(e.g. nav_msgs/msg/Path) may be left out for those and for map, goal_pose, initialpose, /tf,
/tf_static, cmd_path and odom. Stops and closes the bag on SIGINT or SIGTERM.
"""
import argparse
import pathlib
import sys
import threading
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ros_common import message_class, stop_on_signals

ROOT = pathlib.Path(__file__).resolve().parents[1]
KNOWN = {
    "plan": "nav_msgs/msg/Path",
    "planner_status": "tql_planner/msg/PlannerStatus",
    "q_value_markers": "visualization_msgs/msg/MarkerArray",
    "map": "nav_msgs/msg/OccupancyGrid",
    "goal_pose": "geometry_msgs/msg/PoseStamped",
    "initialpose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "tf": "tf2_msgs/msg/TFMessage",
    "tf_static": "tf2_msgs/msg/TFMessage",
    "cmd_path": "nav_msgs/msg/Path",
    "odom": "nav_msgs/msg/Odometry",
}
LATCHED = {"plan", "q_value_markers", "map", "tf_static"}


def typestore():
    """ROS 2 Kilted's types plus this package's messages (msg/*.msg)."""
    ts = get_typestore(Stores.ROS2_KILTED)
    for f in sorted((ROOT / "msg").glob("*.msg")):
        ts.register(get_types_from_msg(f.read_text(), f"tql_planner/msg/{f.stem}"))
    return ts


def bag_qos(latched):
    forever = QosTime(sec=0x7FFFFFFF, nsec=0xFFFFFFFF)
    return Qos(history=QosHistory.KEEP_LAST, depth=1 if latched else 10,
               reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               deadline=forever, lifespan=forever, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=forever, avoid_ros_namespace_conventions=False)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("topics", nargs="*", default=["plan", "planner_status", "q_value_markers"])
    ap.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap")
    a = ap.parse_intermixed_args()
    specs = []
    for t in a.topics:
        name, _, msgtype = t.partition(":")
        base = name.rsplit("/", 1)[-1]
        msgtype = msgtype or KNOWN.get(base)
        if not msgtype:
            ap.error(f"give the type of '{name}' as {name}:pkg/msg/Type")
        specs.append((name, msgtype, base in LATCHED))
    if pathlib.Path(a.out).exists():
        sys.exit(f"recorder: {a.out} exists")
    store = typestore()
    writer = Writer(a.out, version=9, storage_plugin=StoragePlugin.MCAP if a.storage == "mcap" else StoragePlugin.SQLITE3)
    writer.open()
    lock = threading.Lock()
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("recorder")
    counts = {}
    for name, msgtype, latched in specs:
        conn = writer.add_connection(name if name.startswith("/") else "/" + name, msgtype, typestore=store,
                                     offered_qos_profiles=[bag_qos(latched)])
        qos = QoSProfile(depth=1 if latched else 100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

        def on_msg(data, conn=conn, name=name):
            with lock:
                if not stop.is_set():
                    writer.write(conn, time.time_ns(), bytes(data))
                    counts[name] = counts.get(name, 0) + 1

        node.create_subscription(message_class(msgtype), name, on_msg, qos, raw=True)
    node.get_logger().info(f"recording {', '.join(s[0] for s in specs)} into {a.out}")
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.1)
    with lock:
        writer.close()
    node.get_logger().info("closed " + a.out + ": " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
