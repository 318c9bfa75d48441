#!/usr/bin/env python3
"""Plays a rosbag2 bag (MCAP or sqlite3, read with rosbags) into a running ROS 2 graph, like
`ros2 bag play`: each message's recorded bytes on its topic, with the recorded timing (or
--rate times faster), with the QoS the bag's metadata records (a latched `/map` reaches a node
that joins late), and with --clock a rosgraph_msgs/Clock on `/clock` from the bag's time, for
nodes with use_sim_time.

  replay.py BAG [--rate 1.0] [--clock] [--wait-for TOPIC] [--linger 2.0]
"""
import argparse
import pathlib
import sys
import threading
import time

import rclpy
from rosgraph_msgs.msg import Clock
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability

from ros_common import message_class, stop_on_signals

CLOCK_PERIOD_S = 0.01


def qos_of(connection):
    """The QoS the recording publisher offered (rosbag2 metadata), else reliable depth 10."""
    offered = getattr(connection.ext, "offered_qos_profiles", None) or []
    if not offered or isinstance(offered, str):
        return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    q = offered[0]
    latched = q.durability == QosDurability.TRANSIENT_LOCAL
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, q.depth or 1),
                      reliability=ReliabilityPolicy.BEST_EFFORT if q.reliability == QosReliability.BEST_EFFORT
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def unmatched(node, pubs, recorded):
    """The played topics the recorder records where it is not yet listed, or where our writer has
    not matched every reader the graph lists."""
    left = []
    for topic, pub in sorted(pubs.items()):
        if topic not in recorded:
            continue
        readers = node.get_subscriptions_info_by_topic(topic)
        if not any(i.node_name == "recorder" for i in readers) or pub.get_subscription_count() < len(readers):
            left.append(topic)
    return left


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag")
    ap.add_argument("--rate", type=float, default=1.0, help="play this many times faster")
    ap.add_argument("--clock", action="store_true", help="publish /clock from the bag's time")
    ap.add_argument("--wait-for", default="/goal_pose",
                    help="wait (10 s at most) for a subscriber on this topic before playing")
    ap.add_argument("--linger", type=float, default=2.0, help="s to stay up after the last message")
    ap.add_argument("--recorder-topics", default="",
                    help="comma-separated topics a node named 'recorder' records: play only once it "
                         "subscribes to each of them the bag holds (10 s at most, else exit 3 naming them)")
    a = ap.parse_args()
    if not a.rate > 0:
        ap.error("--rate must be positive")
    try:
        reader = AnyReader([pathlib.Path(a.bag)])
        reader.open()
    except Exception as e:  # rosbags raises several kinds for unreadable bags
        sys.exit(f"replay.py: cannot read {a.bag}: {e}")
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("rosbag2_player")
    pubs = {}
    for c in reader.connections:
        if c.topic not in pubs:
            try:
                pubs[c.topic] = node.create_publisher(message_class(c.msgtype), c.topic, qos_of(c))
            except (ImportError, AttributeError, ValueError) as e:
                node.get_logger().warn(f"not playing {c.topic}: type {c.msgtype} is not available ({e})")
    clock_pub = node.create_publisher(Clock, "/clock", 10) if a.clock else None
    # Wait for the subscribers (the node, a recorder) to match: until --wait-for has one and the
    # subscriptions to all our topics have not changed for a second, or 10 s.
    waited = pubs.get(a.wait_for)
    deadline = time.time() + 10.0
    count, since = -1, time.time()
    while waited is not None and time.time() < deadline and not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
        n = sum(p.get_subscription_count() for p in pubs.values())
        if n != count:
            count, since = n, time.time()
        elif waited.get_subscription_count() > 0 and time.time() - since >= 1.0:
            break
    # A volatile sample is delivered only to readers our writer has matched, and the graph may list
    # a reader before the writer has matched it: wait until the recorder is listed on every topic it
    # records and each of our writers has matched every reader listed on its topic.
    recorded = {t if t.startswith("/") else "/" + t for t in a.recorder_topics.split(",") if t}
    deadline = time.time() + 10.0
    missing = unmatched(node, pubs, recorded)
    while missing and time.time() < deadline and not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
        missing = unmatched(node, pubs, recorded)
    if missing:
        sys.exit(f"replay.py: the recorder never matched the player on {', '.join(missing)}; nothing played")

    def publish_clock(bag_ns):
        m = Clock()
        m.clock.sec, m.clock.nanosec = bag_ns // 10**9, bag_ns % 10**9
        clock_pub.publish(m)

    messages = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages() if c.topic in pubs]
    reader.close()
    if not messages:
        node.get_logger().warn("the bag has no message to play")
    first = messages[0][1] if messages else 0
    start = time.monotonic()
    played = 0
    last_clock = 0.0
    t0 = time.time()
    while played < len(messages) and not stop.is_set():
        bag_now = first + int((time.monotonic() - start) * a.rate * 1e9)
        if clock_pub and time.monotonic() - last_clock >= CLOCK_PERIOD_S:
            publish_clock(min(bag_now, messages[-1][1]))
            last_clock = time.monotonic()
        while played < len(messages) and messages[played][1] <= bag_now:
            topic, t, raw = messages[played]
            if clock_pub:
                publish_clock(t)
            pubs[topic].publish(raw)
            played += 1
        rclpy.spin_once(node, timeout_sec=0.002)
    node.get_logger().info(f"played {played} messages in {time.time() - t0:.2f} s")
    end = time.monotonic() + a.linger
    while time.monotonic() < end and not stop.is_set():
        if clock_pub:
            publish_clock(messages[-1][1] + int((time.monotonic() - (end - a.linger)) * a.rate * 1e9))
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
