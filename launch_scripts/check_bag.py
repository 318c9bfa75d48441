#!/usr/bin/env python3
"""Checks the plans in a rosbag2 bag (nav_msgs/Path on */plan) against the map in force at
their time (the last */map before them): every pose on a free cell of the map, every move to a
neighbour (4- or 8-connected), the last cell on the goal of the last */goal_pose (logged up to
0.2 s after the plan, as a recorder may log the answer before the question), the first
cell on a cell the robot was on between that goal's time (or the map's time when the map in
force came after the goal: a replan from where the robot is) and the plan's (TF map ->
base_link, else the last */initialpose),
and the length against A* on the same map. Works on any bag holding maps and plans; checks
that need goals or TF are reported as not checked when the bag has none.

  check_bag.py BAG [--connectivity 4|8] [--occupied-threshold 65] [--allow-unknown]
               [--require-optimal] [--json]

Exits 0 when every plan is valid (and optimal with --require-optimal), 1 otherwise, 2 when the
bag cannot be read.
"""
import argparse
import heapq
import json
import math
import pathlib
import sys

from rosbags.highlevel import AnyReader

from ros_common import cell_of, compose, grid_of, yaw_of


# A recorder takes each topic over its own connection, so a message can be logged up to this
# long after another that followed it: a plan before the goal it answers, or the TF the planner
# read for its start after the plan.
GOAL_SLACK_NS = 200_000_000
# The robot's cells between a goal (or map) and its plan are read at this step.
WINDOW_STEP_NS = 10_000_000


def base(topic):
    return topic.rsplit("/", 1)[-1]


def free(grid, c, a):
    if c is None or not (0 <= c[0] < grid["width"] and 0 <= c[1] < grid["height"]):
        return False
    v = grid["data"][c[1] * grid["width"] + c[0]]
    return (v == -1 and a.allow_unknown) or 0 <= v < a.occupied_threshold


def astar(grid, start, goal, a):
    """Moves of a cheapest path (octile lengths when 8-connected, never cutting a corner, as the
    planner moves on a map without costs), None if none. Octile costs a + b*sqrt(2) with other
    counts never tie, so the cheapest paths all have the same number of moves."""
    if not (free(grid, start, a) and free(grid, goal, a)):
        return None
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if a.connectivity == 8:
        steps += [(1, 1), (1, -1), (-1, 1), (-1, -1)]

    def h(c):
        dx, dy = abs(c[0] - goal[0]), abs(c[1] - goal[1])
        return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy) if a.connectivity == 8 else dx + dy
    best = {start: 0.0}
    todo = [(h(start), 0.0, 0, start)]
    while todo:
        _, g, moves, c = heapq.heappop(todo)
        if c == goal:
            return moves
        if g > best.get(c, math.inf):
            continue
        for dx, dy in steps:
            n = (c[0] + dx, c[1] + dy)
            if dx and dy and not (free(grid, (c[0] + dx, c[1]), a) and free(grid, (c[0], c[1] + dy), a)):
                continue
            step = math.sqrt(2) if dx and dy else 1.0
            if free(grid, n, a) and g + step < best.get(n, math.inf) - 1e-9:
                best[n] = g + step
                heapq.heappush(todo, (g + step + h(n), g + step, moves + 1, n))
    return None


class Tf:
    """Planar TF from the bag, looked up at a time (latest at or before it)."""

    def __init__(self):
        self.links = {}  # child -> [(t, parent, (x, y, yaw))]
        self.static = {}

    def add(self, msg, t, static):
        for tr in msg.transforms:
            p = (tr.transform.translation.x, tr.transform.translation.y, yaw_of(tr.transform.rotation))
            if static:
                self.static[tr.child_frame_id] = (tr.header.frame_id, p)
            else:
                self.links.setdefault(tr.child_frame_id, []).append((t, tr.header.frame_id, p))

    def lookup(self, target, source, t):
        pose, frame = (0.0, 0.0, 0.0), source
        for _ in range(32):
            if frame == target:
                return pose
            if frame in self.static:
                frame, p = self.static[frame]
            else:
                hist = [h for h in self.links.get(frame, []) if h[0] <= t]
                if not hist:
                    return None
                _, frame, p = hist[-1]
            pose = compose(p, pose)
        return None


def check(path, a):
    maps, goals, inits, plans, tf = [], [], [], [], Tf()
    try:
        with AnyReader([pathlib.Path(path)]) as reader:
            read_all(reader, maps, goals, inits, plans, tf)
    except Exception as e:  # rosbags raises several kinds for unreadable bags
        raise SystemExit(print_error(a, f"cannot read {path}: {e}"))
    return judge(path, a, maps, goals, inits, plans, tf)


def read_all(reader, maps, goals, inits, plans, tf):
    for conn, t, raw in reader.messages():
        b = base(conn.topic)
        if conn.msgtype == "nav_msgs/msg/OccupancyGrid" and b == "map":
            maps.append((t, grid_of(reader.deserialize(raw, conn.msgtype))))
        elif conn.msgtype == "nav_msgs/msg/Path" and b == "plan":
            plans.append((t, reader.deserialize(raw, conn.msgtype)))
        elif conn.msgtype == "geometry_msgs/msg/PoseStamped" and b == "goal_pose":
            goals.append((t, reader.deserialize(raw, conn.msgtype)))
        elif conn.msgtype == "geometry_msgs/msg/PoseWithCovarianceStamped" and b == "initialpose":
            inits.append((t, reader.deserialize(raw, conn.msgtype)))
        elif conn.msgtype == "tf2_msgs/msg/TFMessage" and b in ("tf", "tf_static"):
            tf.add(reader.deserialize(raw, conn.msgtype), t, b == "tf_static")


def judge(path, a, maps, goals, inits, plans, tf):
    results = []
    for t, plan in plans:
        r = dict(time_ns=t, poses=len(plan.poses), problems=[], not_checked=[])
        results.append(r)
        if not plan.poses:
            r["problems"].append("empty path")
            continue
        in_force = [g for mt, g in maps if mt <= t]
        map_time = max((mt for mt, _ in maps if mt <= t), default=None)
        if not in_force:
            r["problems"].append("no map before this plan")
            continue
        grid = in_force[-1]
        cells = [cell_of(grid, p.pose.position.x, p.pose.position.y) for p in plan.poses]
        r["start_cell"], r["goal_cell"] = cells[0], cells[-1]
        for i, c in enumerate(cells):
            if not free(grid, c, a):
                r["problems"].append(f"pose {i} is on {'no cell' if c is None else 'occupied cell ' + str(c)}")
                break
        for i, (p, q) in enumerate(zip(cells, cells[1:])):
            if p is None or q is None:
                break
            dx, dy = abs(p[0] - q[0]), abs(p[1] - q[1])
            if (dx, dy) == (0, 0) or max(dx, dy) > 1 or (a.connectivity == 4 and dx + dy > 1):
                r["problems"].append(f"move {i} {p} -> {q} is not to a {a.connectivity}-neighbour")
                break
            if dx and dy and not (free(grid, (q[0], p[1]), a) and free(grid, (p[0], q[1]), a)):
                r["problems"].append(f"move {i} {p} -> {q} cuts a corner")
                break
        # A recorder gets each topic over its own connection: the node's plan can be logged a
        # moment before the goal it answers.
        earlier = [(gt, g) for gt, g in goals if gt <= t + GOAL_SLACK_NS]
        if earlier:
            gt, g = earlier[-1]
            want = cell_of(grid, g.pose.position.x, g.pose.position.y)
            if want != cells[-1]:
                r["problems"].append(f"ends at {cells[-1]}, the goal is {want}")
            # A map after the goal means a replan, from where the robot was when the map came.
            # The planner reads the robot's pose once it takes the goal (or map) up, some moment
            # before it answers: any cell the robot was on from then until the plan (as logged,
            # give or take the recorder's slack) will do.
            at = max(gt, map_time) if map_time is not None else gt
            frame = g.header.frame_id or "map"
            robot = tf.lookup(frame, "base_link", at)
            source = "TF"
            if robot is None:
                prior = [(it, ip) for it, ip in inits if it <= at]
                robot = (prior[-1][1].pose.pose.position.x, prior[-1][1].pose.pose.position.y) if prior else None
                source = "initialpose"
                seen = {cell_of(grid, robot[0], robot[1])} if robot else set()
            else:
                seen = {cell_of(grid, robot[0], robot[1])}
                for when in range(at, max(at, t + GOAL_SLACK_NS) + 1, WINDOW_STEP_NS):
                    p = tf.lookup(frame, "base_link", when)
                    if p is not None:
                        seen.add(cell_of(grid, p[0], p[1]))
            if robot is None:
                r["not_checked"].append("start (no TF and no initialpose)")
            elif cells[0] not in seen:
                r["problems"].append(f"starts at {cells[0]}, the robot ({source}) was at "
                                     f"{cell_of(grid, robot[0], robot[1])} then")
        else:
            r["not_checked"].append("goal and start (no goal_pose in the bag)")
        r["length"] = len(cells) - 1
        r["astar"] = astar(grid, cells[0], cells[-1], a) if None not in cells else None
        if r["astar"] is not None and r["length"] < r["astar"]:
            r["problems"].append(f"{r['length']} moves is shorter than A* ({r['astar']}): not a valid path")
        if a.require_optimal and r["astar"] is not None and r["length"] > r["astar"]:
            r["problems"].append(f"{r['length']} moves, A* {r['astar']}")
    return dict(bag=str(path), plans=results, maps=len(maps), goals=len(goals),
                valid=all(not r["problems"] for r in results))


def print_error(a, message):
    if a.json:
        print(json.dumps(dict(status="error", error=message)))
    print(f"check_bag.py: {message}", file=sys.stderr)
    return 2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag")
    ap.add_argument("--connectivity", type=int, choices=[4, 8], default=8)
    ap.add_argument("--occupied-threshold", type=int, default=65)
    ap.add_argument("--allow-unknown", action="store_true")
    ap.add_argument("--require-optimal", action="store_true")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    report = check(a.bag, a)
    if a.json:
        print(json.dumps(report))
    else:
        print(f"{report['bag']}: {len(report['plans'])} plans, {report['maps']} maps, {report['goals']} goals")
        for i, r in enumerate(report["plans"], 1):
            verdict = "ok" if not r["problems"] else "INVALID: " + "; ".join(r["problems"])
            extra = f", not checked: {', '.join(r['not_checked'])}" if r["not_checked"] else ""
            length = f"{r.get('length')} moves (A* {r.get('astar')})" if "length" in r else ""
            print(f"{i:>3}  t={r['time_ns'] / 1e9:.3f} s  {length}  {verdict}{extra}")
        print("all plans valid" if report["valid"] else "some plans are INVALID")
    return 0 if report["valid"] else 1


if __name__ == "__main__":
    sys.exit(main())
