#!/usr/bin/env python3
"""Sends a goal to tql_planner_node like `ros2 topic pub --once /goal_pose ...` (and RViz's
"2D Goal Pose"), optionally an initial pose first, then waits for the plan and prints it.

  send_goal.py X Y [--yaw RAD] [--frame map] [--start X Y] [--ns /robot1] [--timeout S]
"""
import argparse
import math
import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("x", type=float)
    ap.add_argument("y", type=float)
    ap.add_argument("--yaw", type=float, default=0.0)
    ap.add_argument("--frame", default="map")
    ap.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="publish this on initialpose first")
    ap.add_argument("--ns", default="", help="the node's namespace, e.g. /robot1")
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("tql_send_goal")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    plans = []
    node.create_subscription(Path, f"{a.ns}/plan", plans.append, latched)
    ns = a.ns

    def wait_matched(pub):
        deadline = time.time() + 10
        while pub.get_subscription_count() == 0 and time.time() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if pub.get_subscription_count() == 0:
            sys.exit(f"no subscriber on {pub.topic_name}: is tql_planner_node running?")
        rclpy.spin_once(node, timeout_sec=0.5)  # let the other side match this writer too

    if a.start:
        init = node.create_publisher(PoseWithCovarianceStamped, f"{ns}/initialpose", 10)
        wait_matched(init)
        p = PoseWithCovarianceStamped()
        p.header.frame_id = a.frame
        p.pose.pose.position.x, p.pose.pose.position.y = a.start
        p.pose.pose.orientation.w = 1.0
        init.publish(p)
        rclpy.spin_once(node, timeout_sec=0.5)
    goal = node.create_publisher(PoseStamped, f"{ns}/goal_pose", 10)
    wait_matched(goal)
    msg = PoseStamped()
    msg.header.frame_id = a.frame
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.pose.position.x, msg.pose.position.y = a.x, a.y
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(a.yaw / 2), math.cos(a.yaw / 2)
    seen = len(plans)
    t0 = time.time()
    goal.publish(msg)
    while len(plans) <= seen and time.time() - t0 < a.timeout:
        rclpy.spin_once(node, timeout_sec=0.05)
    if len(plans) <= seen:
        sys.exit("no plan received (see the node's planner_status and log for why)")
    path = plans[-1]
    first, last = path.poses[0].pose.position, path.poses[-1].pose.position
    print(f"plan: {len(path.poses)} poses in '{path.header.frame_id}' from ({first.x:.2f}, {first.y:.2f}) "
          f"to ({last.x:.2f}, {last.y:.2f}), received {1e3 * (time.time() - t0):.0f} ms after the goal")
    return 0


if __name__ == "__main__":
    sys.exit(main())
