#!/usr/bin/env python3
"""Makes the replay tests' bags with rosbags: real rosbag2 bags (metadata, QoS, type
definitions) of what `ros2 bag record /map /tf /tf_static /initialpose /goal_pose` would hold
around a robot in the TurtleBot3 world:

  t=0.0  /tf_static map -> odom; /map (the bundled TurtleBot3 world, latched); /initialpose
  t=0.0- /tf odom -> base_link at 10 Hz: the robot waits at P0, is at G1 from 2.0 s, drives
         from G1 towards G2 from 3.0 s and is at G2 from 4.5 s
  t=1.0  /goal_pose G1 (from P0)
  t=3.0  /goal_pose G2 (from G1, straight along one row of cells: the only shortest path)
  t=3.5  /map again with a wall across that row, under the held goal G2 (a transfer replan)
  t=5.0  /goal_pose G3 (from G2)
  t=6.0  /goal_pose inside a pillar (rejected)

  make_bags.py OUT_DIR   ->  OUT_DIR/tb3_mcap/ (MCAP) and OUT_DIR/tb3_sqlite3/ (sqlite3)
  make_bags.py --faults OUT_DIR  ->  also OUT_DIR/wrong_type/ (/map recorded as
                         std_msgs/msg/String) and OUT_DIR/bad_message/ (the MCAP bag plus a
                         /goal_pose whose bytes do not decode)

Everything is fixed (times from T0), so the bags are the same on every run.
"""
import math
import pathlib
import sys

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "launch_scripts"))
from ros_common import cell_of, is_free, load_map_yaml, reachable  # noqa: E402

T0 = 1_700_000_000 * 10**9
P0 = (-1.975, 0.475)
G1 = (-1.575, -0.525)
G2 = (1.575, -0.525)
G3 = (-0.525, 1.675)
IN_PILLAR = (0.0, 0.0)
WALL_X = 0.575  # between the pillars at x = 0 and x = 1.1
WALL_HALF = 5  # cells above and below the row

ts = get_typestore(Stores.ROS2_KILTED)
T = ts.types


def qos(latched):
    forever = QosTime(sec=0x7FFFFFFF, nsec=0xFFFFFFFF)
    return Qos(history=QosHistory.KEEP_LAST, depth=1 if latched else 10, reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               deadline=forever, lifespan=forever, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=forever, avoid_ros_namespace_conventions=False)


def stamp(ns):
    return T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def header(ns, frame):
    return T["std_msgs/msg/Header"](stamp=stamp(ns), frame_id=frame)


def pose(x, y, yaw=0.0):
    P = T["geometry_msgs/msg/Pose"]
    return P(position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
             orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))


def occupancy(grid, ns):
    ox, oy, _ = grid["origin"]
    info = T["nav_msgs/msg/MapMetaData"](map_load_time=stamp(ns), resolution=grid["resolution"],
                                         width=grid["width"], height=grid["height"], origin=pose(ox, oy))
    return T["nav_msgs/msg/OccupancyGrid"](header=header(ns, "map"), info=info,
                                           data=np.array(grid["data"], dtype=np.int8))


def transform(ns, parent, child, x, y):
    tr = T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
                                          rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    return T["tf2_msgs/msg/TFMessage"](transforms=[
        T["geometry_msgs/msg/TransformStamped"](header=header(ns, parent), child_frame_id=child, transform=tr)])


def robot_at(t):
    if t < 2.0:
        return P0
    if t < 3.0:
        return G1
    if t < 4.5:
        f = (t - 3.0) / 1.5
        return G1[0] + f * (G2[0] - G1[0]), G1[1] + f * (G2[1] - G1[1])
    return G2


def with_wall(grid):
    """The map with a wall across G1 -> G2's row at WALL_X; checked to leave G2 reachable."""
    changed = dict(grid, data=list(grid["data"]))
    c, r = cell_of(grid, WALL_X, G2[1])
    wall = {(c, r + k) for k in range(-WALL_HALF, WALL_HALF + 1)} | {(c + 1, r + k) for k in range(-WALL_HALF, WALL_HALF + 1)}
    for wc, wr in wall:
        changed["data"][wr * grid["width"] + wc] = 100
    assert cell_of(grid, *G2) in reachable(changed, cell_of(grid, *G1)), "the wall must not cut G2 off"
    return changed


def events(grid):
    """(time s, topic, msgtype, message) in order."""
    for name, p in (("P0", P0), ("G1", G1), ("G2", G2), ("G3", G3)):
        assert is_free(grid, *cell_of(grid, *p)), f"{name} {p} must be a free cell"
    assert not is_free(grid, *cell_of(grid, *IN_PILLAR))
    ev = [(0.0, "/tf_static", "tf2_msgs/msg/TFMessage", transform(T0, "map", "odom", 0.0, 0.0)),
          (0.0, "/map", "nav_msgs/msg/OccupancyGrid", occupancy(grid, T0))]
    init = T["geometry_msgs/msg/PoseWithCovarianceStamped"](
        header=header(T0, "map"), pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(*P0), covariance=np.zeros(36)))
    ev.append((0.05, "/initialpose", "geometry_msgs/msg/PoseWithCovarianceStamped", init))
    for k in range(0, 70):
        t = k / 10
        x, y = robot_at(t)
        ev.append((t + 0.001, "/tf", "tf2_msgs/msg/TFMessage", transform(T0 + round((t + 0.001) * 1e9), "odom", "base_link", x, y)))
    for t, g in ((1.0, G1), (3.0, G2), (5.0, G3), (6.0, IN_PILLAR)):
        ns = T0 + round(t * 1e9)
        ev.append((t, "/goal_pose", "geometry_msgs/msg/PoseStamped",
                   T["geometry_msgs/msg/PoseStamped"](header=header(ns, "map"), pose=pose(*g))))
    ev.append((3.5, "/map", "nav_msgs/msg/OccupancyGrid", occupancy(with_wall(grid), T0 + 3_500_000_000)))
    ev.sort(key=lambda e: e[0])
    return ev


def write(path, storage, ev, after=None):
    """The events as a bag; `after(writer, connections, t, topic)` may add raw messages."""
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns = {}
        for _, topic, msgtype, _ in ev:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts,
                                                offered_qos_profiles=[qos(topic in ("/map", "/tf_static"))])
        for t, topic, msgtype, msg in ev:
            w.write(conns[topic], T0 + round(t * 1e9), ts.serialize_cdr(msg, msgtype))
            if after:
                after(w, conns, t, topic)


def write_faults(out, ev):
    with Writer(out / "wrong_type", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/map", "std_msgs/msg/String", typestore=ts)
        w.write(c, T0, ts.serialize_cdr(T["std_msgs/msg/String"](data="not a map"), "std_msgs/msg/String"))

    def cut_goal(w, conns, t, topic):
        if t == 1.0 and topic == "/goal_pose":  # a goal cut short, after the first
            w.write(conns[topic], T0 + round(1.5e9), b"\x00\x01\x00\x00\x07")

    write(out / "bad_message", StoragePlugin.MCAP, ev, cut_goal)


def main():
    faults = "--faults" in sys.argv[1:]
    args = [x for x in sys.argv[1:] if x != "--faults"]
    if len(args) != 1:
        sys.exit(__doc__)
    out = pathlib.Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    grid = load_map_yaml(ROOT / "config" / "maps" / "turtlebot3_world.yaml")
    ev = events(grid)
    for name, storage in (("tb3_mcap", StoragePlugin.MCAP), ("tb3_sqlite3", StoragePlugin.SQLITE3)):
        if (out / name).exists():
            sys.exit(f"make_bags.py: {out / name} exists")
        write(out / name, storage, ev)
        print(out / name)
    if faults:
        write_faults(out, ev)
        print(out / "wrong_type")
        print(out / "bad_message")


if __name__ == "__main__":
    main()
