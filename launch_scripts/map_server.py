#!/usr/bin/env python3
"""A map server like Nav2's: loads a map_server YAML and publishes it once on `map`, latched
(reliable, transient local, depth 1), so nodes that start later still get it.

  map_server.py MAP_YAML [--topic map] [--frame map]
"""
import argparse
import sys
import threading

import rclpy
from nav_msgs.msg import OccupancyGrid

from ros_common import LATCHED, MapFileError, load_map_yaml, set_yaw, stop_on_signals


def occupancy_grid(grid, frame, stamp):
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    msg.info.map_load_time = stamp
    msg.info.resolution = float(grid["resolution"])
    msg.info.width, msg.info.height = grid["width"], grid["height"]
    ox, oy, oyaw = grid["origin"]
    msg.info.origin.position.x, msg.info.origin.position.y = ox, oy
    set_yaw(msg.info.origin.orientation, oyaw)
    msg.data = grid["data"]
    return msg


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map_yaml")
    ap.add_argument("--topic", default="map")
    ap.add_argument("--frame", default="map")
    a = ap.parse_args()
    try:
        grid = load_map_yaml(a.map_yaml)
    except MapFileError as e:
        sys.exit(f"map_server: {e}")
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("map_server")
    pub = node.create_publisher(OccupancyGrid, a.topic, LATCHED)
    pub.publish(occupancy_grid(grid, a.frame, node.get_clock().now().to_msg()))
    node.get_logger().info(
        f"published {a.map_yaml} on {pub.topic_name}: {grid['width']}x{grid['height']} cells, "
        f"{grid['resolution']} m/cell")
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.2)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
