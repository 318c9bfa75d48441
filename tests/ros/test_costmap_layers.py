"""The managed demo's costmap and laser (launch_scripts/obstacle_layer.py, sim_world.py,
costmap_server.py): the obstacle layer marks, clears and inflates as nav2_costmap_2d does, and
the costmap server's clear_entirely_global_costmap forgets the marks."""
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import types

import numpy as np
from rclpy.qos import qos_profile_sensor_data

from conftest import CLI_BIN, LATCHED, MAPS, ROOT

sys.path.insert(0, str(ROOT / "launch_scripts"))
from costmap_server import inflate  # noqa: E402
from obstacle_layer import LETHAL, ObstacleLayer, combine, raytrace_cells  # noqa: E402
from ros_common import load_map_yaml  # noqa: E402
from sim_world import World  # noqa: E402

BURGER = types.SimpleNamespace(robot_radius=0.105, inflation_radius=0.7, cost_scaling_factor=3.0)
BEAMS = np.arange(360) * (2 * math.pi / 360)


def turtlebot3_world():
    g = load_map_yaml(MAPS / "turtlebot3_world.yaml")
    work = pathlib.Path(tempfile.mkdtemp())
    static = np.array(inflate(str(CLI_BIN), g, work, BURGER), dtype=np.int8).reshape(g["height"], g["width"])
    layer = ObstacleLayer(g["width"], g["height"], g["resolution"], g["origin"][:2], BURGER.robot_radius,
                          BURGER.inflation_radius, BURGER.cost_scaling_factor)
    layer.set_static(static)
    return g, static, layer, work


def nav2_raytrace(x0, y0, x1, y1, max_length):
    """raytraceLine + bresenham2D of nav2_costmap_2d (costmap_2d.hpp), step by step."""
    dx, dy = x1 - x0, y1 - y0
    dist = math.hypot(dx, dy)
    scale = 1.0 if dist == 0 else min(1.0, max_length / dist)
    (da, db, sa, sb) = (abs(dx), abs(dy), (int(math.copysign(1, dx)) if dx else 0, 0),
                        (0, int(math.copysign(1, dy)) if dy else 0))
    if abs(dx) < abs(dy):
        (da, db, sa, sb) = (abs(dy), abs(dx), sb, sa)
    error, at, cells = da // 2, [x0, y0], []
    for _ in range(min(int(scale * da), da)):
        cells.append(tuple(at))
        at = [at[0] + sa[0], at[1] + sa[1]]
        error += db
        if error >= da:
            at = [at[0] + sb[0], at[1] + sb[1]]
            error -= da
    cells.append(tuple(at))
    return cells


def test_raytrace_visits_the_cells_nav2s_bresenham_does():
    rng = np.random.default_rng(3)
    ends = rng.integers(-80, 81, size=(300, 2))
    for max_length in (60, 1000):
        xs, ys = raytrace_cells(5, -7, ends[:, 0] + 5, ends[:, 1] - 7, max_length)
        want = [c for x1, y1 in ends for c in nav2_raytrace(5, -7, int(x1) + 5, int(y1) - 7, max_length)]
        assert list(zip(xs.tolist(), ys.tolist())) == want


def test_the_layers_combined_are_the_inflation_of_the_map_with_the_marks_and_updates_are_incremental():
    g, static, layer, work = turtlebot3_world()
    world = World(g, people=3, seed=2, avoid=[(-2.0, -0.5)])
    for i in range(25):
        for _ in range(4):
            world.step(0.05, (-2.0 + 0.05 * i, -0.5), None)
        pose = (-2.0 + 0.05 * i, -0.5, 0.3)
        layer.update(pose[:2], pose[:2], pose[2] + BEAMS, world.scan(pose), 0.12, 3.5)
    people = (layer.marks == LETHAL) & (static < 100)
    assert people.sum() > 5  # the people were seen
    # The map with every mark an obstacle, inflated by the CLI (the core's costmap).
    marked = np.array(g["data"]).reshape(g["height"], g["width"])
    marked[layer.marks == LETHAL] = 100
    want = np.array(inflate(str(CLI_BIN), dict(g, data=marked.ravel().tolist()), work, BURGER),
                    dtype=np.int8).reshape(g["height"], g["width"])
    assert (combine(static, layer.cost) == want).all()
    incremental = layer.cost.copy()
    layer.reinflate(np.ones(layer.marks.shape, dtype=bool))
    assert (layer.cost == incremental).all()


def test_a_person_who_walked_away_is_cleared_by_the_beams_through_them_and_clear_forgets_all():
    g, static, layer, _ = turtlebot3_world()
    world = World(g, people=0)
    # 0.7 m from the robot towards the arena's wall, which the beams past the person reach.
    world.people = [[-2.2, -0.5, 0.0]]
    pose = (-1.5, -0.5, 0.0)
    assert layer.update(pose[:2], pose[:2], BEAMS, world.scan(pose), 0.12, 3.5) is not None
    seen = (layer.marks == LETHAL) & (static < 100)
    assert seen.any() and (combine(static, layer.cost) != static).any()
    world.people = [[1.5, 1.5, 0.0]]  # gone (3.6 m off: too far to be marked)
    layer.update(pose[:2], pose[:2], BEAMS, world.scan(pose), 0.12, 3.5)
    assert not ((layer.marks == LETHAL) & (static < 100)).any()
    assert (combine(static, layer.cost) == static).all()
    # A beam that returns nothing (inf: inf_is_valid is false) clears nothing: Nav2 keeps such
    # marks until a beam with a return crosses them, or the costmap is cleared.
    world.people = [[-0.8, -0.5, 0.0]]
    layer.update(pose[:2], pose[:2], BEAMS, world.scan(pose), 0.12, 3.5)
    world.people = []
    layer.update(pose[:2], pose[:2], BEAMS, world.scan(pose), 0.12, 3.5)
    assert ((layer.marks == LETHAL) & (static < 100)).any()
    layer.update(pose[:2], pose[:2], BEAMS, world.scan(pose), 0.12, 3.5)
    box = layer.clear()
    assert box is not None and (layer.cost == 0).all() and (combine(static, layer.cost) == static).all()


def test_people_walk_on_free_space_away_from_the_robot_and_the_goal():
    g = load_map_yaml(MAPS / "turtlebot3_world.yaml")
    robot, goal = (-2.0, -0.5), (0.5, 0.5)
    world = World(g, people=5, seed=4, avoid=[robot])
    start = [p[:2] for p in world.people]
    for _ in range(600):  # 30 s
        world.step(0.05, robot, goal)
        for x, y, _ in world.people:
            assert world.can_stand(x, y)
            assert math.dist((x, y), robot) >= 0.6 - 0.05 and math.dist((x, y), goal) >= 0.6 - 0.05
    assert all(math.dist(p[:2], s) > 0.3 for p, s in zip(world.people, start))  # they walk


def test_the_costmap_server_marks_a_scan_as_a_patch_and_clear_entirely_takes_it_back(peer, domain):
    from geometry_msgs.msg import TransformStamped
    from map_msgs.msg import OccupancyGridUpdate
    from nav_msgs.msg import OccupancyGrid
    from nav2_msgs.srv import ClearEntireCostmap
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    scripts = ROOT / "launch_scripts"
    procs = [subprocess.Popen([sys.executable, str(scripts / "map_server.py"), str(MAPS / "turtlebot3_world.yaml")],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT),
             subprocess.Popen([sys.executable, str(scripts / "costmap_server.py"), "--cli", str(CLI_BIN)],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)]
    try:
        patches = peer.collect(OccupancyGridUpdate, "global_costmap/costmap_updates")
        fulls = peer.collect(OccupancyGrid, "global_costmap/costmap", LATCHED)
        tf = peer.publisher(TFMessage, "/tf")
        scan_pub = peer.publisher(LaserScan, "scan", qos_profile_sensor_data)
        assert peer.spin_until(lambda: peer.matched(scan_pub) and fulls, 20)
        before = np.array(fulls[0].data, dtype=np.int8).reshape(fulls[0].info.height, fulls[0].info.width)
        stamp = peer.node.get_clock().now().to_msg()
        t = TransformStamped()
        t.header.frame_id, t.header.stamp, t.child_frame_id = "map", stamp, "base_scan"
        t.transform.translation.x, t.transform.translation.y, t.transform.rotation.w = -2.0, -0.5, 1.0
        scan = LaserScan()
        scan.header.frame_id, scan.header.stamp = "base_scan", stamp
        scan.angle_increment, scan.range_min, scan.range_max = 2 * math.pi / 360, 0.12, 3.5
        scan.ranges = [1.0] + [math.inf] * 359  # one return, 1 m straight ahead: (-1.0, -0.5)
        for _ in range(50):
            tf.publish(TFMessage(transforms=[t]))
            scan_pub.publish(scan)
            if peer.spin_until(lambda: patches, 0.3):
                break
        assert patches, "no patch for the scan"
        mark = patches[0]
        res = float(np.float32(0.05))  # MapMetaData's resolution is a float32
        cell = (math.floor((-1.0 + 10.0) / res), math.floor((-0.5 + 10.0) / res))
        k = (cell[1] - mark.y) * mark.width + (cell[0] - mark.x)
        assert mark.data[k] == 100  # the return's cell is lethal, its surroundings inflated
        peer.spin_for(0.5)  # a scan still on its way is taken (it changes nothing) before clearing
        n = len(patches)
        assert peer.call(ClearEntireCostmap, "global_costmap/clear_entirely_global_costmap",
                         ClearEntireCostmap.Request()) is not None
        assert peer.spin_until(lambda: len(patches) > n, 10), "no patch after clearing"
        back = patches[n]
        assert (back.x, back.y, back.width, back.height) == (mark.x, mark.y, mark.width, mark.height)
        # The static layer's values again.
        assert (np.array(back.data, dtype=np.int8).reshape(back.height, back.width)
                == before[back.y:back.y + back.height, back.x:back.x + back.width]).all()
        assert back.data[k] < 99
    finally:
        for p in procs:
            p.terminate()
            p.wait(10)
