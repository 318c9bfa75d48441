#!/usr/bin/env python3
"""The demo's report: reads what the stack left in DIR (the navigator's record.jsonl, the
injector's obstacle.json and injected_map.yaml, the recorded bag DIR/bag) and writes
DIR/summary.json, DIR/run.png (map, paths driven, Q-value heat map, injected obstacle) and
DIR/learning.png (learning curves per goal), then prints a table. For comparison it runs the
offline planner (`tql_planner plan`, same settings as the node) on the same queries: a fresh
learner on the changed map (`cold_episodes`) and both profiles' learning curves.

  demo_report.py DIR --map YAML --cli tql_planner --config PARAMS [--paper-config PARAMS]

Exits 0 when every goal was reached on valid paths and every path after the obstacle avoids it.
"""
import argparse
import json
import math
import re
import pathlib
import subprocess
import sys

from ros_common import cell_of, is_free, load_map_yaml


START_SLACK_M = 0.2
START_WINDOW_S = 1.0


def read_record(path):
    goals = {}
    for line in pathlib.Path(path).read_text().splitlines():
        e = json.loads(line)
        g = goals.setdefault(e["goal_index"], dict(plans=[], result=None, goal=None, t=None))
        if e["event"] == "goal":
            g["goal"], g["t"] = e["goal"], e["t"]
        elif e["event"] == "plan":
            g["plans"].append(e)
        elif e["event"] == "result":
            g["result"] = e
    return [goals[k] for k in sorted(goals)]


def offline(cli, map_yaml, config, start, goal):
    """`tql_planner plan --json` for cells `start` -> `goal`; the parsed JSON."""
    out = subprocess.run([cli, "plan", "--map", str(map_yaml), "--config", str(config),
                          "--start", f"{start[0]},{start[1]}", "--goal", f"{goal[0]},{goal[1]}", "--json"],
                         capture_output=True, text=True)
    try:
        return json.loads(out.stdout.splitlines()[0])
    except (IndexError, json.JSONDecodeError):
        return {"status": "error", "error": {"message": out.stderr.strip()}}


def segment_distance(p, a, b):
    """The distance from point `p` to the segment `a`-`b`."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = dx * dx + dy * dy
    t = 0.0 if n == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n))
    return math.dist(p, (a[0] + t * dx, a[1] + t * dy))


def path_check(grid, cells, start, track, goal):
    """Why `cells` is not a valid 8-connected path (no corner cutting) through free cells from
    near `start` or the robot's `track` around the request (cells, in time order) to goal; None
    if it is."""
    if not cells or None in cells:
        return "path leaves the map"
    # The node reads the robot's pose from its own TF a moment before or after the navigator
    # did, and the robot drives on: the path must start within START_SLACK_M of where the robot
    # was within START_WINDOW_S of the request. Where it was is the track's samples joined by
    # straight segments: under load the trajectory is sampled sparsely (0.18 s and 0.45 m apart
    # once in a stress run, the node's start between the two and 0.23 m from each).
    slack = START_SLACK_M / grid["resolution"]
    segments = [(c, c) for c in [start, *track] if c] + list(zip(track, track[1:]))
    if not any(segment_distance(cells[0], a, b) <= slack for a, b in segments) or cells[-1] != goal:
        return f"path runs {cells[0]} -> {cells[-1]}, not from near {start} -> {goal}"
    for a, b in zip(cells, cells[1:]):
        dx, dy = b[0] - a[0], b[1] - a[1]
        if (dx, dy) == (0, 0) or max(abs(dx), abs(dy)) != 1:
            return f"move {a} -> {b} is not to a neighbour"
        if dx and dy and not (is_free(grid, a[0] + dx, a[1]) and is_free(grid, a[0], a[1] + dy)):
            return f"move {a} -> {b} cuts a corner"
    for c in cells:
        if not is_free(grid, *c):
            return f"cell {c} is not free"
    return None


def last_markers(bag, after_t):
    """Points and colours of the first q_value_markers heat map logged after `after_t` (s)."""
    try:
        from rosbags.highlevel import AnyReader
        from recorder import typestore
    except ImportError:
        return None
    best = None
    try:
        with AnyReader([pathlib.Path(bag)], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if c.topic.endswith("q_value_markers")]
            for conn, t, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                cubes = [m for m in msg.markers if m.type == 6]  # CUBE_LIST
                if not cubes:
                    continue
                if best is None or (t / 1e9 >= after_t and best[0] / 1e9 < after_t):
                    best = (t, cubes[0])
                if t / 1e9 >= after_t:
                    break
    except Exception as e:  # a bag the recorder did not close is reported, not fatal
        print(f"demo_report: cannot read {bag}: {e}", file=sys.stderr)
        return None
    if best is None:
        return None
    m = best[1]
    return [(p.x, p.y) for p in m.points], [(c.r, c.g, c.b) for c in m.colors]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--map", required=True)
    ap.add_argument("--cli", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--paper-config")
    ap.add_argument("--seed", type=int)
    a = ap.parse_args()
    out = pathlib.Path(a.dir)
    base = load_map_yaml(a.map)
    obstacle = json.loads((out / "obstacle.json").read_text()) if (out / "obstacle.json").exists() else None
    changed = load_map_yaml(out / "injected_map.yaml") if obstacle else None
    wall = {tuple(c) for c in obstacle["cells"]} if obstacle else set()
    # Under Nav2's way (demo.sh --managed) the planner has the obstacle once the costmap server's
    # patch went out: plans are judged against the costmap the planner had.
    updates = out / "costmap_updates.jsonl"
    if obstacle and updates.exists():
        times = [json.loads(line)["t"] for line in updates.read_text().splitlines() if line.strip()]
        later = [t for t in times if t >= obstacle["t"]]
        if later:
            obstacle["t"] = later[0]
    goals = read_record(out / "record.jsonl")
    rows, problems, curves = [], [], []
    for i, g in enumerate(goals, 1):
        ok_plans = [p for p in g["plans"] if p["error_code"] == 0 and p["path"]]
        first = ok_plans[0] if ok_plans else None
        gcell = cell_of(base, *g["goal"])
        for p in ok_plans:
            after = obstacle is not None and p["t"] >= obstacle["t"]
            grid = changed if after else base
            cells = [cell_of(grid, x, y) for x, y in p["path"]]
            traj = (g["result"] or {}).get("trajectory") or []
            track = [cell_of(grid, q[0], q[1]) for q in traj if abs(q[2] - p["t"]) <= START_WINDOW_S]
            why = path_check(grid, cells, cell_of(grid, *p["start"]), [c for c in track if c], gcell)
            if why:
                problems.append(f"goal {i}, {p['reason']} plan: {why}")
            if after and wall & set(cells):
                problems.append(f"goal {i}, {p['reason']} plan runs through the injected obstacle")
        replan = next((p for p in ok_plans if p["reason"] == "map changed"), None)
        st = (first or {}).get("status") or {}
        row = dict(goal=g["goal"], arrived=bool(g["result"] and g["result"]["arrived"]),
                   planning_ms=first and round(first["planning_ms"], 3), episodes=st.get("episode"),
                   path_length=st.get("path_length"), optimal_length=st.get("optimal_length"),
                   path_cost_m=metres(st.get("path_cost"), base), optimal_cost_m=metres(st.get("optimal_cost"), base),
                   cells_tested=st.get("cells_tested"), replanned=replan is not None,
                   replan_episodes=None, cold_episodes=None, replan_ms=None, fresh_ms=None, plans=len(g["plans"]),
                   driven_m=None)
        traj = (g["result"] or {}).get("trajectory") or []
        row["driven_m"] = round(sum(math.dist(p[:2], q[:2]) for p, q in zip(traj, traj[1:])), 3)
        if not row["arrived"]:
            problems.append(f"goal {i} not reached: {(g['result'] or {}).get('error_msg', 'no result')}")
        if replan:
            rs = replan.get("status") or {}
            # From the cell the node planned from (its first cell), as a fresh learner would.
            start = cell_of(changed, *replan["path"][0])
            cold = offline(a.cli, out / "injected_map.yaml", a.config, start, gcell)
            if cold.get("status") != "ok":
                problems.append(f"goal {i}: the fresh learner on the changed map failed: {cold.get('error')}")
            took = re.search(r", ([0-9.]+) ms$", rs.get("message", ""))
            row.update(replan_ms=took and float(took.group(1)), fresh_ms=cold.get("learn_ms") and round(cold["learn_ms"], 1),
                       replan_episodes=rs.get("episode"), replan_cells_tested=rs.get("cells_tested"),
                       replan_path_length=rs.get("path_length"), replan_optimal_length=rs.get("optimal_length"),
                       cold_episodes=cold.get("episodes"), cold_cells_tested=cold.get("lookahead_tested"),
                       cold_path_length=cold.get("path_length"))
        if first:
            start = cell_of(base, *first["path"][0])
            curve = dict(goal=i, default=offline(a.cli, a.map, a.config, start, gcell))
            if a.paper_config:
                curve["paper"] = offline(a.cli, a.map, a.paper_config, start, gcell)
            curves.append(curve)
        rows.append(row)
    summary = dict(map=str(a.map), seed=a.seed, goals=rows, obstacle=obstacle and dict(
        cells=obstacle["cells"], robot=obstacle["robot"]), problems=problems,
        all_arrived=bool(rows) and all(r["arrived"] for r in rows))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_run(out, base, goals, wall, last_markers(out / "bag", obstacle["t"] if obstacle else 0.0))
    plot_learning(out, curves)
    print_table(rows)
    for p in problems:
        print("problem:", p)
    print(f"wrote {out / 'summary.json'}, {out / 'run.png'}, {out / 'learning.png'}")
    return 0 if summary["all_arrived"] and not problems else 1


def metres(cost, grid):
    """A cost in cells (octile lengths times cost factors) in metres, None when unknown."""
    return None if cost is None or cost < 0 else round(cost * grid["resolution"], 3)


def print_table(rows):
    head = ["goal", "x, y", "arrived", "plan ms", "episodes", "moves", "cost m", "A* cost m", "replanned",
            "replan ms", "fresh ms", "replan ep.", "cold ep.", "tested replan/cold"]
    lines = []
    for i, r in enumerate(rows, 1):
        fmt = lambda v: "-" if v is None else str(v)
        lines.append([str(i), f"{r['goal'][0]:.2f}, {r['goal'][1]:.2f}", "yes" if r["arrived"] else "NO",
                      fmt(r["planning_ms"]), fmt(r["episodes"]), fmt(r["path_length"]), fmt(r["path_cost_m"]), fmt(r["optimal_cost_m"]),
                      "yes" if r["replanned"] else "no", fmt(r["replan_ms"]), fmt(r["fresh_ms"]),
                      fmt(r["replan_episodes"]), fmt(r["cold_episodes"]),
                      f"{r['replan_cells_tested']}/{r['cold_cells_tested']}" if r["replanned"] else "-"])
    widths = [max(len(h), *(len(l[k]) for l in lines)) for k, h in enumerate(head)]
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)))
    for l in lines:
        print("  ".join(v.ljust(w) for v, w in zip(l, widths)))


def crop(grid, margin=10):
    """The bounding box (in cells) of the map's known cells, with a margin."""
    w, h = grid["width"], grid["height"]
    known = [(k % w, k // w) for k, v in enumerate(grid["data"]) if v != -1]
    if not known:
        return 0, w, 0, h
    cs, rs = [c for c, _ in known], [r for _, r in known]
    return max(0, min(cs) - margin), min(w, max(cs) + margin), max(0, min(rs) - margin), min(h, max(rs) + margin)


def plot_run(out, grid, goals, wall, markers):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    w, h, res = grid["width"], grid["height"], grid["resolution"]
    ox, oy, _ = grid["origin"]
    img = np.array(grid["data"], dtype=float).reshape(h, w)
    shade = np.where(img < 0, 0.75, np.where(img >= 65, 0.1, 1.0))
    c0, c1, r0, r1 = crop(grid)
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower",
              extent=(ox, ox + w * res, oy, oy + h * res), interpolation="nearest")
    if markers:
        pts, cols = markers
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=cols, s=6, marker="s", alpha=0.6,
                       label="max Q (q_value_markers after the obstacle)")
    if wall:
        ax.scatter([ox + (c + 0.5) * res for c, _ in wall], [oy + (r + 0.5) * res for _, r in wall],
                   c="red", s=10, marker="s", label="injected obstacle")
    colours = plt.get_cmap("tab10")
    for i, g in enumerate(goals):
        traj = (g["result"] or {}).get("trajectory") or []
        if traj:
            ax.plot([p[0] for p in traj], [p[1] for p in traj], color=colours(i), lw=2, label=f"driven to goal {i + 1}")
        if g["goal"]:
            ax.plot(*g["goal"], marker="*", ms=14, color=colours(i), mec="black")
    ax.set_xlim(ox + c0 * res, ox + c1 * res)
    ax.set_ylim(oy + r0 * res, oy + r1 * res)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("tql_planner demo: paths driven")
    ax.legend(loc="best", fontsize=7, framealpha=0.7)
    fig.tight_layout()
    fig.savefig(out / "run.png", dpi=110)
    plt.close(fig)


def plot_learning(out, curves):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(curves))
    fig, axes = plt.subplots(1, n, figsize=(4 * n, 3.4), squeeze=False)
    for ax, c in zip(axes[0], curves):
        for key, colour, label in (("paper", "tab:orange", "paper profile"), ("default", "tab:blue", "default profile")):
            d = c.get(key)
            if d and d.get("status") == "ok":
                lengths = d["episode_lengths"]
                ax.plot(range(1, len(lengths) + 1), lengths, color=colour, marker="." if len(lengths) < 30 else None,
                        label=f"{label}: {d['episodes']} ep., {'converged' if d['converged'] else 'not converged'}")
        if c.get("default", {}).get("optimal_length"):
            ax.axhline(c["default"]["optimal_length"], color="black", ls="--", lw=1, label="A* length")
        ax.set_yscale("log")
        ax.set_xlabel("episode")
        ax.set_ylabel("moves in the episode")
        ax.set_title(f"goal {c['goal']}")
        ax.legend(fontsize=7)
    fig.suptitle("learning curves per goal (offline, same start, goal and seed as the node)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "learning.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
