#!/usr/bin/env python3
"""Puts a new obstacle across the robot's path mid-run: waits until the robot (TF map ->
base_link) has covered --fraction of the planner's current `plan` towards its --goal-index-th
distinct goal, then republishes `map` (latched, as map_server does) with a wall across the path
--ahead metres in front of the robot. The wall never covers the robot or the goal and always
leaves the goal reachable (4-connected through free cells). With --save DIR it writes the
changed map as DIR/injected_map.yaml/.pgm and the wall as DIR/obstacle.json.

  obstacle_injector.py [--goal-index 1] [--fraction 0.3] [--ahead 0.4] [--half-width 0.3] [--save DIR]
"""
import argparse
import json
import math
import pathlib
import threading
import time

import rclpy
from nav_msgs.msg import OccupancyGrid, Path

from ros_common import (LATCHED, Tf2d, cell_of, grid_of, reachable, save_map_yaml,
                        stop_on_signals)


def wall_across(grid, path_cells, robot_cell, goal_cell, from_index, ahead_cells, half_width):
    """Cells of a wall two cells thick across the path at `ahead_cells` beyond `from_index`,
    trying nearer and narrower walls until one leaves the goal reachable; None if none does."""
    for ahead in range(ahead_cells, 1, -1):
        i = from_index + ahead
        if i + 1 >= len(path_cells) - 2:
            continue
        (c0, r0), (c1, r1) = path_cells[i], path_cells[i + 1]
        dc, dr = c1 - c0, r1 - r0  # the path's direction there; the wall runs across it
        for hw in range(half_width, 0, -1):
            wall = set()
            for t in range(-hw, hw + 1):
                for k in (0, 1):
                    cell = (c0 - dr * t + dc * k, r0 + dc * t + dr * k)
                    if 0 <= cell[0] < grid["width"] and 0 <= cell[1] < grid["height"]:
                        wall.add(cell)
            if robot_cell in wall or goal_cell in wall:
                continue
            if goal_cell in reachable(grid, robot_cell, frozenset(wall)):
                return sorted(wall)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--goal-index", type=int, default=1, help="inject on the path to this goal (1: the first)")
    ap.add_argument("--fraction", type=float, default=0.3, help="of the path covered before injecting")
    ap.add_argument("--ahead", type=float, default=0.4, help="m along the path in front of the robot")
    ap.add_argument("--half-width", type=float, default=0.3, help="m of wall on each side of the path")
    ap.add_argument("--frame", default="map")
    ap.add_argument("--base-frame", default="base_link")
    ap.add_argument("--save", help="directory for the changed map and obstacle.json")
    a = ap.parse_args()
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("obstacle_injector")
    tf = Tf2d(node)
    state = dict(map=None, plan=None, goal_plans=0, last_goal=None, injected=False)

    def on_map(msg):
        if not state["injected"]:
            state["map"] = msg

    def on_plan(msg):
        if not msg.poses:
            return
        end = msg.poses[-1].pose.position
        goal = (round(end.x, 3), round(end.y, 3))
        if goal != state["last_goal"]:
            state["last_goal"] = goal
            state["goal_plans"] += 1
        state["plan"] = msg

    node.create_subscription(OccupancyGrid, "map", on_map, LATCHED)
    node.create_subscription(Path, "plan", on_plan, LATCHED)
    pub = node.create_publisher(OccupancyGrid, "map", LATCHED)
    log = node.get_logger()
    log.info(f"waiting for goal {a.goal_index} and {a.fraction:.0%} of its path")
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
        if state["injected"] or state["map"] is None or state["plan"] is None:
            continue
        if state["goal_plans"] != a.goal_index:
            continue
        pose = tf.lookup(a.frame, a.base_frame)
        if pose is None:
            continue
        grid = grid_of(state["map"])
        cells = [cell_of(grid, p.pose.position.x, p.pose.position.y) for p in state["plan"].poses]
        if None in cells or len(cells) < 8:
            continue
        robot = cell_of(grid, pose[0], pose[1])
        goal = cells[-1]
        # Progress towards this goal: how far along the path the robot's nearest cell is.
        nearest = min(range(len(cells)), key=lambda i: (cells[i][0] - robot[0]) ** 2 + (cells[i][1] - robot[1]) ** 2)
        start = state.get("goal_start")
        if start is None or state.get("goal_start_for") != state["last_goal"]:
            state["goal_start"], state["goal_start_for"] = len(cells), state["last_goal"]
            continue
        covered = 1.0 - (len(cells) - nearest) / max(1, start)
        if covered < a.fraction:
            continue
        res = grid["resolution"]
        wall = wall_across(grid, cells, robot, goal, nearest, max(2, round(a.ahead / res)),
                           max(1, round(a.half_width / res)))
        if wall is None:
            log.warn("no wall fits across this path without cutting the goal off; not injecting")
            state["injected"] = True
            continue
        msg = state["map"]
        data = list(msg.data)
        for c, r in wall:
            data[r * grid["width"] + c] = 100
        msg.data = data
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)
        state["injected"] = True
        log.info(f"injected a wall of {len(wall)} cells across the path at cell {wall[len(wall) // 2]}")
        if a.save:
            out = pathlib.Path(a.save)
            out.mkdir(parents=True, exist_ok=True)
            grid["data"] = data
            save_map_yaml(grid, out / "injected_map")
            (out / "obstacle.json").write_text(json.dumps(dict(
                t=time.time(), cells=[list(c) for c in wall], robot=list(pose[:2]),
                robot_cell=list(robot), goal_cell=list(goal))))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
