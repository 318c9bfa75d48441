#!/usr/bin/env python3
"""A global costmap server like nav2_costmap_2d's: reads `map` (latched, as map_server
publishes it), inflates it with `tql_planner costmap` (the static and inflation layers and Nav2's
cost translation, the core's numbers), publishes the whole costmap on `global_costmap/costmap`
(reliable, transient local) every --period seconds, and a later map of the same geometry (the
obstacle injector's) as a `global_costmap/costmap_updates` patch (map_msgs/OccupancyGridUpdate)
of the cells that changed, before the whole costmap carries it too.

  costmap_server.py --cli TQL_PLANNER [--robot-radius 0.105] [--inflation-radius 0.7]
                    [--cost-scaling-factor 3.0] [--period 1.0] [--topic global_costmap/costmap]
                    [--save DIR]

With --save DIR, each patch's time and box is appended to DIR/costmap_updates.jsonl (the demo's
report judges plans against the costmap the planner had).

--robot-radius defaults to TurtleBot3 burger's 0.105 m (turtlebot3_navigation2's burger.yaml).
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

import rclpy
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

from ros_common import LATCHED, RELIABLE, grid_of, save_map_yaml, stop_on_signals


def inflate(cli, grid, work, a):
    """The costmap's values (row-major, row 0 first, -1 unknown) of `grid`, as the CLI makes it."""
    from PIL import Image

    save_map_yaml(grid, work / "in")
    run = subprocess.run([cli, "costmap", str(work / "in.yaml"), "--out", str(work / "costmap.yaml"),
                          "--robot-radius", str(a.robot_radius), "--inflation-radius", str(a.inflation_radius),
                          "--cost-scaling-factor", str(a.cost_scaling_factor)],
                         capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"tql_planner costmap failed: {run.stderr.strip() or run.stdout.strip()}")
    img = Image.open(work / "costmap.pgm")
    w, h = img.size
    px = list(img.getdata())
    # The raw image's top row is the map's last row; 255 is unknown.
    return [(-1 if v == 255 else v) for row in range(h) for v in px[(h - 1 - row) * w:(h - row) * w]]


def changed_box(old, new, w):
    """The smallest (x, y, width, height) holding every changed cell, or None."""
    idx = [i for i, (a, b) in enumerate(zip(old, new)) if a != b]
    if not idx:
        return None
    xs = [i % w for i in idx]
    ys = [i // w for i in idx]
    return min(xs), min(ys), max(xs) - min(xs) + 1, max(ys) - min(ys) + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", required=True, help="the tql_planner binary")
    ap.add_argument("--robot-radius", type=float, default=0.105)
    ap.add_argument("--inflation-radius", type=float, default=0.7)
    ap.add_argument("--cost-scaling-factor", type=float, default=3.0)
    ap.add_argument("--period", type=float, default=1.0)
    ap.add_argument("--topic", default="global_costmap/costmap")
    ap.add_argument("--save", help="directory for costmap_updates.jsonl")
    a = ap.parse_args()
    if a.period <= 0:
        sys.exit("costmap_server: --period must be positive")
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("global_costmap")
    log = node.get_logger()
    full_pub = node.create_publisher(OccupancyGrid, a.topic, LATCHED)
    update_pub = node.create_publisher(OccupancyGridUpdate, a.topic + "_updates", RELIABLE)
    work = pathlib.Path(tempfile.mkdtemp(prefix="costmap_server_"))
    state = dict(msg=None)

    def on_map(msg):
        grid = grid_of(msg)
        try:
            data = inflate(a.cli, grid, work, a)
        except (RuntimeError, OSError) as e:
            log.error(f"map not inflated: {e}")
            return
        old = state["msg"]
        same = old is not None and (old.info.width, old.info.height, old.info.resolution,
                                    old.info.origin.position.x, old.info.origin.position.y) == \
            (msg.info.width, msg.info.height, msg.info.resolution,
             msg.info.origin.position.x, msg.info.origin.position.y)
        if same:
            box = changed_box(list(old.data), data, msg.info.width)
            if box is None:
                return
            x, y, w, h = box
            u = OccupancyGridUpdate()
            u.header.frame_id = msg.header.frame_id
            u.header.stamp = node.get_clock().now().to_msg()
            u.x, u.y, u.width, u.height = x, y, w, h
            u.data = [data[(y + r) * msg.info.width + x + c] for r in range(h) for c in range(w)]
            update_pub.publish(u)
            log.info(f"costmap update: {w}x{h} cells at ({x}, {y})")
            if a.save:
                with open(pathlib.Path(a.save) / "costmap_updates.jsonl", "a") as f:
                    f.write(json.dumps(dict(t=time.time(), x=x, y=y, width=w, height=h)) + "\n")
        out = OccupancyGrid()
        out.header.frame_id = msg.header.frame_id
        out.info = msg.info
        out.data = data
        state["msg"] = out
        if not same:
            log.info(f"costmap {msg.info.width}x{msg.info.height} "
                     f"({sum(1 for v in data if v == 100)} lethal, {sum(1 for v in data if v == 99)} inscribed)")
        # The whole costmap follows at once (after a patch too), as the next update would.
        publish_full()

    def publish_full():
        if state["msg"] is not None:
            state["msg"].header.stamp = node.get_clock().now().to_msg()
            full_pub.publish(state["msg"])

    node.create_subscription(OccupancyGrid, "map", on_map, LATCHED)
    node.create_timer(a.period, publish_full)
    try:
        while not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
