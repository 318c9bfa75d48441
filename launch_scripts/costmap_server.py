#!/usr/bin/env python3
"""A global costmap server like nav2_costmap_2d's, with nav2_bringup's layers: static, obstacle
and inflation.

- **Static layer**: reads `map` (latched, as map_server publishes it) and inflates it with
  `tql_planner costmap` (the static and inflation layers and Nav2's cost translation, the core's
  numbers). A later map of the same geometry (the obstacle injector's) goes out at once as a
  patch of the cells that changed.
- **Obstacle layer** (obstacle_layer.py): marks and clears by raytrace, as Nav2's ObstacleLayer
  does, what `scan` (sensor_msgs/LaserScan, placed by /tf at its stamp) sees, inflated with the
  same inflation and combined as the larger of the two layers. Up to --update-rate times a second
  the newest scan is taken and the box of cells whose value changed goes out as a patch.
- **Publishing**: the whole costmap on `global_costmap/costmap` (reliable, transient local) every
  --period seconds, and after a map; the patches on `global_costmap/costmap_updates`
  (map_msgs/OccupancyGridUpdate).
- **Clearing**: serves `global_costmap/clear_entirely_global_costmap`
  (nav2_msgs/srv/ClearEntireCostmap), which Nav2's recovery tree calls when a plan fails: the
  obstacle layer forgets every mark (the static map stays).

  costmap_server.py --cli TQL_PLANNER [--robot-radius 0.105] [--inflation-radius 0.7]
                    [--cost-scaling-factor 3.0] [--period 1.0] [--topic global_costmap/costmap]
                    [--scan-topic scan] [--update-rate 5.0] [--obstacle-max-range 2.5]
                    [--raytrace-max-range 3.0] [--save DIR]

With --save DIR, DIR/costmap.npz holds the first whole costmap and each patch (time, box, what
made it: map, scan or clear, and its values) is appended to DIR/costmap_updates.jsonl, so that the
demo's report can judge plans against, and plan afresh on, the costmap the planner had.

--robot-radius defaults to TurtleBot3 burger's 0.105 m (turtlebot3_navigation2's burger.yaml).
"""
import argparse
import array
import base64
import json
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import rclpy
from map_msgs.msg import OccupancyGridUpdate
from nav2_msgs.srv import ClearEntireCostmap
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

from obstacle_layer import ObstacleLayer, combine, union
from ros_common import LATCHED, RELIABLE, Tf2d, grid_of, save_map_yaml, stop_on_signals

TF_HISTORY = 200  # /tf samples kept per frame: 10 s of the simulated robot's 20 Hz
SCAN_MAX_AGE_S = 1.0  # a scan with no transform by then is dropped, as a tf message filter does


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


def changed_box(old, new):
    """The box (x0, y0, x1, y1), end exclusive, of the cells where two grids differ, or None."""
    ys, xs = np.nonzero(old != new)
    if not len(xs):
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


class CostmapServer:
    def __init__(self, node, a):
        self.node, self.a, self.log = node, a, node.get_logger()
        self.full_pub = node.create_publisher(OccupancyGrid, a.topic, LATCHED)
        self.update_pub = node.create_publisher(OccupancyGridUpdate, a.topic + "_updates", RELIABLE)
        self.work = pathlib.Path(tempfile.mkdtemp(prefix="costmap_server_"))
        self.save = pathlib.Path(a.save) if a.save else None
        self.msg = None  # the whole costmap as last published
        self.static = None  # the static layer's values (rows from the map's bottom)
        self.master = None  # the values the planner has
        self.layer = None
        self.scan = None  # the newest scan not yet taken
        self.scans = 0
        self.tf = Tf2d(node, history=TF_HISTORY)
        node.create_subscription(OccupancyGrid, "map", self.on_map, LATCHED)
        if a.scan_topic:
            node.create_subscription(LaserScan, a.scan_topic, self.on_scan, qos_profile_sensor_data)
            node.create_timer(1.0 / a.update_rate, self.update_from_scan)
        namespace = a.topic.rsplit("/", 1)[0] if "/" in a.topic else ""
        service = (namespace + "/" if namespace else "") + f"clear_entirely_{namespace or 'global_costmap'}"
        node.create_service(ClearEntireCostmap, service, self.on_clear)
        node.create_timer(a.period, self.publish_full)

    def on_map(self, msg):
        grid = grid_of(msg)
        try:
            static = np.array(inflate(self.a.cli, grid, self.work, self.a), dtype=np.int8).reshape(
                msg.info.height, msg.info.width)
        except (RuntimeError, OSError) as e:
            self.log.error(f"map not inflated: {e}")
            return
        info = msg.info
        same = self.layer is not None and self.layer.fits(
            info.width, info.height, info.resolution, (info.origin.position.x, info.origin.position.y))
        self.static = static
        if not same:
            # A new geometry: the obstacle layer starts afresh on it, as on a resized costmap.
            self.layer = ObstacleLayer(info.width, info.height, info.resolution,
                                       (info.origin.position.x, info.origin.position.y), self.a.robot_radius,
                                       self.a.inflation_radius, self.a.cost_scaling_factor,
                                       self.a.obstacle_max_range, self.a.raytrace_max_range)
        self.layer.set_static(static)
        master = combine(static, self.layer.cost)
        if same:
            self.publish_patch(changed_box(self.master, master), master, "map")
        else:
            self.master = master
            out = OccupancyGrid()
            out.header.frame_id = msg.header.frame_id
            out.info = info
            self.msg = out
            self.log.info(f"costmap {info.width}x{info.height} "
                          f"({int((master == 100).sum())} lethal, {int((master == 99).sum())} inscribed)")
            if self.save:
                np.savez_compressed(self.save / "costmap.npz", values=master, resolution=info.resolution,
                                    origin=(info.origin.position.x, info.origin.position.y), t=time.time())
        # The whole costmap follows at once (after a patch too), as the next update would.
        self.publish_full()

    def on_scan(self, msg):
        self.scan = msg

    def update_from_scan(self):
        """Takes the newest scan into the obstacle layer (Nav2's observation_persistence 0) and
        sends the values it changed."""
        msg = self.scan
        if msg is None or self.layer is None:
            return
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        frame = self.msg.header.frame_id or "map"
        sensor = self.tf.lookup(frame, msg.header.frame_id, stamp)
        robot = self.tf.lookup(frame, self.a.robot_base_frame, stamp)
        if sensor is None:
            if time.time() - stamp > SCAN_MAX_AGE_S:
                self.scan = None
            return
        self.scan = None
        ranges = np.asarray(msg.ranges, dtype=np.float64)
        angles = sensor[2] + msg.angle_min + np.arange(len(ranges)) * msg.angle_increment
        changed = self.layer.update(sensor[:2], robot and robot[:2], angles, ranges, msg.range_min, msg.range_max)
        if self.scans == 0:
            self.log.info(f"obstacle layer: first scan from '{msg.header.frame_id}', {len(ranges)} beams")
        self.scans += 1
        self.apply(changed, "scan")

    def apply(self, box, source):
        """Recombines the layers over `box` (the obstacle layer's changed costs) and sends the
        values that changed as a patch."""
        if box is None:
            return
        x0, y0, x1, y1 = box
        master = self.master.copy()
        master[y0:y1, x0:x1] = combine(self.static[y0:y1, x0:x1], self.layer.cost[y0:y1, x0:x1])
        self.publish_patch(changed_box(self.master[y0:y1, x0:x1], master[y0:y1, x0:x1]), master, source,
                           at=(x0, y0))

    def publish_patch(self, box, master, source, at=(0, 0)):
        self.master = master
        if box is None:
            return
        x0, y0, x1, y1 = box[0] + at[0], box[1] + at[1], box[2] + at[0], box[3] + at[1]
        values = np.ascontiguousarray(master[y0:y1, x0:x1])
        u = OccupancyGridUpdate()
        u.header.frame_id = self.msg.header.frame_id
        u.header.stamp = self.node.get_clock().now().to_msg()
        u.x, u.y, u.width, u.height = x0, y0, x1 - x0, y1 - y0
        u.data = array.array("b", values.tobytes())
        self.update_pub.publish(u)
        # A scan's patch goes out up to 5 times a second: the first and then one in 50 are logged.
        if source != "scan" or self.scans == 1 or self.scans % 50 == 0:
            self.log.info(f"costmap update: {u.width}x{u.height} cells at ({x0}, {y0}), from the {source}")
        if self.save:
            with open(self.save / "costmap_updates.jsonl", "a") as f:
                f.write(json.dumps(dict(t=time.time(), x=x0, y=y0, width=u.width, height=u.height, source=source,
                                        data=base64.b64encode(values.tobytes()).decode())) + "\n")

    def on_clear(self, request, response):
        if self.layer is not None:
            self.apply(self.layer.clear(), "clear")
        self.log.info("clear_entirely: the obstacle layer is cleared")
        return response

    def publish_full(self):
        if self.msg is not None:
            self.msg.header.stamp = self.node.get_clock().now().to_msg()
            self.msg.data = array.array("b", self.master.tobytes())
            self.full_pub.publish(self.msg)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", required=True, help="the tql_planner binary")
    ap.add_argument("--robot-radius", type=float, default=0.105)
    ap.add_argument("--inflation-radius", type=float, default=0.7)
    ap.add_argument("--cost-scaling-factor", type=float, default=3.0)
    ap.add_argument("--period", type=float, default=1.0, help="s between whole costmaps")
    ap.add_argument("--topic", default="global_costmap/costmap")
    ap.add_argument("--scan-topic", default="scan", help="the obstacle layer's laser ('' for none)")
    ap.add_argument("--update-rate", type=float, default=5.0, help="Hz of scan patches at most")
    ap.add_argument("--obstacle-max-range", type=float, default=2.5, help="m (Nav2's default)")
    ap.add_argument("--raytrace-max-range", type=float, default=3.0, help="m (Nav2's default)")
    ap.add_argument("--robot-base-frame", default="base_link")
    ap.add_argument("--save", help="directory for costmap.npz and costmap_updates.jsonl")
    a = ap.parse_args()
    if a.period <= 0 or a.update_rate <= 0:
        sys.exit("costmap_server: --period and --update-rate must be positive")
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("global_costmap")
    CostmapServer(node, a)
    try:
        while not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
