#!/usr/bin/env python3
"""A kinematic differential-drive robot: drives along the last nav_msgs/Path it was given on
`cmd_path` (pure pursuit at a set speed, turning in place on sharp corners) and publishes its
pose on /tf (with tf2_msgs: map -> odom, as a localiser like AMCL publishes it, and odom ->
base_link, as odometry does) and on `odom`.
An empty path stops it.

It also carries a TurtleBot3's laser: `scan` (sensor_msgs/LaserScan, frame base_scan, its
transform from base_link on /tf_static) at --scan-rate, raycast through a world that is the
latest `map` plus --people people walking on it (sim_world.py), so that the costmap server's
obstacle layer sees what a robot among people sees. Each scan carries the stamp of the /tf
sample it was taken at.

  sim_robot.py [--x -2.0] [--y -0.5] [--yaw 0] [--speed 0.5] [--turn-rate 2.0] [--rate 20]
               [--people 0] [--seed 1] [--scan-rate 5] [--beams 360] [--range-max 3.5] [--save DIR]
               [--ns /robot1]

With --ns its topics (`cmd_path`, `odom`, `scan`) are under that namespace, as a fleet robot's
are; its frames are what --odom-frame and --base-frame name (robot1/odom, robot1/base_link).

With --save DIR, the people's places go to DIR/people.jsonl with each scan (the demo's plot).
"""
import argparse
import json
import math
import threading
import time

import rclpy
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from ros_common import LATCHED, RELIABLE, TF, compose, grid_of, set_yaw, stop_on_signals
from sim_world import World

LOOKAHEAD_M = 0.08  # pure pursuit: aim this far along the path
TURN_IN_PLACE = 0.6  # rad of heading error beyond which the robot turns on the spot
ARRIVED_M = 0.02
# TurtleBot3 burger's base_link -> base_scan (turtlebot3_description), and its LDS-01's nearest range.
LASER_OFFSET = (-0.032, 0.0, 0.0)
RANGE_MIN = 0.12


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class Robot:
    def __init__(self, node, a):
        self.node = node
        self.a = a
        self.start = (a.x, a.y, a.yaw)
        self.odom_pose = (0.0, 0.0, 0.0)  # base_link in odom
        self.path = []
        self.index = 0
        self.lock = threading.Lock()
        node.create_subscription(Path, "cmd_path", self.on_path, RELIABLE)
        self.tf_pub = node.create_publisher(TFMessage, "/tf", TF)
        self.odom_pub = node.create_publisher(Odometry, "odom", RELIABLE)
        self.world = None
        self.steps = 0
        # Every so many control steps a scan (5 Hz at 20 Hz of control by default).
        self.scan_every = max(1, round(a.rate / a.scan_rate)) if a.scan_rate > 0 else 0
        if self.scan_every:
            node.create_subscription(OccupancyGrid, a.map_topic, self.on_map, LATCHED)
            self.scan_pub = node.create_publisher(LaserScan, a.scan_topic, qos_profile_sensor_data)
            static = node.create_publisher(TFMessage, "/tf_static", LATCHED)
            static.publish(TFMessage(transforms=[self.transform(
                a.base_frame, a.laser_frame, LASER_OFFSET, node.get_clock().now().to_msg())]))

    def on_map(self, msg):
        grid = grid_of(msg)
        with self.lock:
            if self.world is None:
                self.world = World(grid, people=self.a.people, seed=self.a.seed,
                                   avoid=[self.map_pose()[:2]])
                self.node.get_logger().info(
                    "people at " + ", ".join(f"({x:.2f}, {y:.2f})" for x, y, _ in self.world.people))
            else:
                self.world.set_map(grid)

    def transform(self, parent, child, pose, stamp):
        t = TransformStamped()
        t.header.frame_id, t.header.stamp, t.child_frame_id = parent, stamp, child
        t.transform.translation.x, t.transform.translation.y = pose[0], pose[1]
        set_yaw(t.transform.rotation, pose[2])
        return t

    def on_path(self, msg):
        with self.lock:
            self.path = [(p.pose.position.x, p.pose.position.y) for p in msg.poses]
            self.index = 0

    def map_pose(self):
        return compose(self.start, self.odom_pose)

    def step(self, dt):
        """One control and integration step: (v, w) towards the lookahead point."""
        x, y, th = self.map_pose()
        v = w = 0.0
        with self.lock:
            path = self.path
            if path:
                # The nearest point from the current index on, then the point LOOKAHEAD_M beyond.
                best = min(range(self.index, len(path)),
                           key=lambda i: (path[i][0] - x) ** 2 + (path[i][1] - y) ** 2)
                self.index = best
                target = path[-1]
                for px, py in path[best:]:
                    if math.hypot(px - x, py - y) >= LOOKAHEAD_M:
                        target = (px, py)
                        break
                dist_end = math.hypot(path[-1][0] - x, path[-1][1] - y)
                if dist_end < ARRIVED_M:
                    self.path = []
                else:
                    err = wrap(math.atan2(target[1] - y, target[0] - x) - th)
                    if abs(err) > TURN_IN_PLACE:
                        w = math.copysign(self.a.turn_rate, err)
                    else:
                        v = min(self.a.speed, dist_end / dt)
                        w = max(-self.a.turn_rate, min(self.a.turn_rate, 3.0 * err))
        ox, oy, ot = self.odom_pose
        ot2 = ot + w * dt
        mid = ot + 0.5 * w * dt
        self.odom_pose = (ox + v * dt * math.cos(mid), oy + v * dt * math.sin(mid), wrap(ot2))
        stamp = self.node.get_clock().now().to_msg()
        self.steps += 1
        self.tf_pub.publish(TFMessage(transforms=[
            self.transform(self.a.frame, self.a.odom_frame, self.start, stamp),
            self.transform(self.a.odom_frame, self.a.base_frame, self.odom_pose, stamp)]))
        o = Odometry()
        o.header.frame_id, o.header.stamp, o.child_frame_id = self.a.odom_frame, stamp, self.a.base_frame
        o.pose.pose.position.x, o.pose.pose.position.y = self.odom_pose[0], self.odom_pose[1]
        set_yaw(o.pose.pose.orientation, self.odom_pose[2])
        o.twist.twist.linear.x, o.twist.twist.angular.z = v, w
        self.odom_pub.publish(o)
        # After the transform it was taken at, so a listener can place the scan when it comes.
        if self.scan_every and self.world is not None:
            self.sense(dt, stamp)

    def sense(self, dt, stamp):
        """Walks the people one control step, and every `scan_every` steps publishes a scan taken
        where the robot is at `stamp`."""
        with self.lock:
            goal = self.path[-1] if self.path else None
            self.world.step(dt, self.map_pose()[:2], goal)
        if self.steps % self.scan_every:
            return
        sensor = compose(self.map_pose(), LASER_OFFSET)
        ranges = self.world.scan(sensor, beams=self.a.beams, range_min=RANGE_MIN, range_max=self.a.range_max)
        m = LaserScan()
        m.header.frame_id, m.header.stamp = self.a.laser_frame, stamp
        m.angle_min, m.angle_increment = 0.0, 2.0 * math.pi / self.a.beams
        m.angle_max = m.angle_increment * (self.a.beams - 1)
        m.scan_time = 1.0 / self.a.scan_rate
        m.range_min, m.range_max = RANGE_MIN, self.a.range_max
        m.ranges = ranges.astype("float32").tolist()
        self.scan_pub.publish(m)
        if self.a.save:
            with open(f"{self.a.save}/people.jsonl", "a") as f:
                f.write(json.dumps(dict(t=time.time(), people=[[round(x, 3), round(y, 3)]
                                                              for x, y, _ in self.world.people])) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--x", type=float, default=-2.0)
    ap.add_argument("--y", type=float, default=-0.5)
    ap.add_argument("--yaw", type=float, default=0.0)
    ap.add_argument("--speed", type=float, default=0.5, help="m/s")
    ap.add_argument("--turn-rate", type=float, default=2.0, help="rad/s")
    ap.add_argument("--rate", type=float, default=20.0, help="Hz of control and TF")
    ap.add_argument("--frame", default="map")
    ap.add_argument("--odom-frame", default="odom")
    ap.add_argument("--base-frame", default="base_link")
    ap.add_argument("--laser-frame", default="base_scan")
    ap.add_argument("--people", type=int, default=0, help="people walking in the laser's world")
    ap.add_argument("--seed", type=int, default=1, help="of the people's places and walks")
    ap.add_argument("--scan-rate", type=float, default=5.0, help="Hz of `scan` (0: no laser)")
    ap.add_argument("--scan-topic", default="scan")
    ap.add_argument("--beams", type=int, default=360)
    ap.add_argument("--range-max", type=float, default=3.5, help="m")
    ap.add_argument("--map-topic", default="map", help="the static map the laser's world is made of")
    ap.add_argument("--save", help="directory for people.jsonl")
    ap.add_argument("--ns", default="", help="the robot's namespace, e.g. /robot1 (a fleet robot)")
    a = ap.parse_args()
    if not (a.speed > 0 and a.turn_rate > 0 and a.rate > 0):
        ap.error("--speed, --turn-rate and --rate must be positive")
    if a.people < 0 or a.scan_rate < 0 or a.beams < 1 or not a.range_max > RANGE_MIN:
        ap.error("--people and --scan-rate must be >= 0, --beams >= 1, --range-max > 0.12")
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("sim_robot", namespace=a.ns or None)
    robot = Robot(node, a)
    node.get_logger().info(f"robot at ({a.x:.2f}, {a.y:.2f}), {a.speed} m/s")
    dt = 1.0 / a.rate
    next_t = time.monotonic()
    while not stop.is_set():
        robot.step(dt)
        next_t += dt
        rclpy.spin_once(node, timeout_sec=max(0.0, next_t - time.monotonic()))
        if time.monotonic() < next_t:
            time.sleep(max(0.0, next_t - time.monotonic()))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
