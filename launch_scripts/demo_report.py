#!/usr/bin/env python3
"""The demo's report: reads what the stack left in DIR (the navigator's record.jsonl, the
injector's obstacle.json and injected_map.yaml, the recorded bag DIR/bag) and writes
DIR/summary.json, DIR/run.png (map, paths driven, Q-value heat map, injected obstacle) and
DIR/learning.png (learning curves per goal), then prints a table. For comparison it runs the
offline planner (`tql_planner plan`, same settings as the node) on the same queries: a fresh
learner on the changed map (`cold_episodes`) and both profiles' learning curves.

Under Nav2's way with people (the costmap server's DIR/costmap.npz and costmap_updates.jsonl),
each goal's replans (every plan after its first, from where the robot then was) are summed up
by the median and p95 of their planning time, beside fresh plans (`tql_planner plan`) on the
costmap the planner had at up to FRESH_SAMPLES of those replans, from the same cells.

  demo_report.py DIR --map YAML --cli tql_planner --config PARAMS [--paper-config PARAMS]
                [--nav2-params YAML]

Exits 0 when every goal was reached on valid paths and every path after the obstacle avoids it.
A path ends on the goal, or, with --nav2-params, within its planner's tolerance when the goal
was blocked on the costmap the planner had (as Nav2's planner_server plans then).
"""
import argparse
import base64
import json
import math
import re
import pathlib
import subprocess
import sys
import tempfile

from ros_common import cell_of, centre_of, is_free, load_map_yaml


START_SLACK_M = 0.2
START_WINDOW_S = 1.0
FRESH_SAMPLES = 8  # replans per goal planned afresh offline (each a CLI run on the costmap)
# The node's occupied_threshold on a costmap input (unless set): inscribed (99) and lethal (100).
COSTMAP_OCCUPIED = 99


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


def offline(cli, map_yaml, config, start, goal, settings=()):
    """`tql_planner plan --json` for cells `start` -> `goal` (with `--set` NAME=VALUE
    `settings`); the parsed JSON."""
    out = subprocess.run([cli, "plan", "--map", str(map_yaml), "--config", str(config),
                          "--start", f"{start[0]},{start[1]}", "--goal", f"{goal[0]},{goal[1]}", "--json",
                          *[a for kv in settings for a in ("--set", kv)]],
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


def path_check(grid, cells, start, track, goal, tolerance=0.0, smoothed=False):
    """Why `cells` is not a valid 8-connected path (no corner cutting) through free cells from
    near `start` or the robot's `track` around the request (cells, in time order) to goal (or
    within `tolerance` cells of it); None if it is. `smoothed`: the poses are not cell centres
    (see below)."""
    if not cells or None in cells:
        return "path leaves the map"
    # The node reads the robot's pose from its own TF a moment before or after the navigator
    # did, and the robot drives on: the path must start within START_SLACK_M of where the robot
    # was within START_WINDOW_S of the request. Where it was is the track's samples joined by
    # straight segments: under load the trajectory is sampled sparsely (0.18 s and 0.45 m apart
    # once in a stress run, the node's start between the two and 0.23 m from each).
    slack = START_SLACK_M / grid["resolution"]
    segments = [(c, c) for c in [start, *track] if c] + list(zip(track, track[1:]))
    if not any(segment_distance(cells[0], a, b) <= slack for a, b in segments) or \
            math.dist(cells[-1], goal) > tolerance:
        return f"path runs {cells[0]} -> {cells[-1]}, not from near {start} -> {goal}"
    # A smoothed path (the node's `smoother`) has its poses off the cell centres and may stand
    # twice in a cell or step two cells: its poses are checked for free cells and steps of at
    # most two cells; a path of cell centres move by move.
    if smoothed:
        for a, b in zip(cells, cells[1:]):
            if max(abs(b[0] - a[0]), abs(b[1] - a[1])) > 2:
                return f"step {a} -> {b} is longer than two cells"
    for a, b in zip(cells, cells[1:]) if not smoothed else ():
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
    ap.add_argument("--nav2-params", help="Nav2's parameters the planner ran with (its goal tolerance)")
    a = ap.parse_args()
    out = pathlib.Path(a.dir)
    base = load_map_yaml(a.map)
    obstacle = json.loads((out / "obstacle.json").read_text()) if (out / "obstacle.json").exists() else None
    changed = load_map_yaml(out / "injected_map.yaml") if obstacle else None
    wall = {tuple(c) for c in obstacle["cells"]} if obstacle else set()
    # Under Nav2's way (demo.sh --managed) the planner has the obstacle once the costmap server's
    # patch went out: plans are judged against the costmap the planner had.
    updates = out / "costmap_updates.jsonl"
    patches = [json.loads(line) for line in updates.read_text().splitlines() if line.strip()] \
        if updates.exists() else []
    if obstacle and patches:
        # The map's patch, not the obstacle layer's (a scan's patch can go out first).
        times = [p["t"] for p in patches if p.get("source", "map") == "map"]
        later = [t for t in times if t >= obstacle["t"]]
        if later:
            obstacle["t"] = later[0]
    goals = read_record(out / "record.jsonl")
    rows, problems, curves = [], [], []
    # With the obstacle layer's patches (people) every goal replans on map changes: the wall's
    # replan is then the first after its patch, on the goal it went in on. Without them it is the
    # one map-change replan (which can be sent before the injector has written its record).
    layered = any(p.get("source") == "scan" for p in patches)
    walled = obstacle and max((i for i, g in enumerate(goals, 1) if g["t"] is not None and g["t"] <= obstacle["t"]),
                              default=None)
    planner = nav2_planner(a.nav2_params)
    history = CostmapHistory(out) if (out / "costmap.npz").exists() else None
    # As the node planned on the costmap: the costmap's threshold, Nav2's allow_unknown.
    fresh = history and FreshPlanner(a.cli, a.config, CostmapHistory(out), [
        f"occupied_threshold={COSTMAP_OCCUPIED}", f"allow_unknown={str(planner.get('allow_unknown', False)).lower()}"])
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
            smoothed = any(c and math.dist(q, centre_of(grid, *c)) > 1e-6 for q, c in zip(p["path"], cells))
            why = path_check(grid, cells, cell_of(grid, *p["start"]), [c for c in track if c], gcell,
                             goal_tolerance(history, p["t"], gcell, planner, base), smoothed)
            if why:
                problems.append(f"goal {i}, {p['reason']} plan: {why}")
            if after and wall & set(cells):
                problems.append(f"goal {i}, {p['reason']} plan runs through the injected obstacle")
        replan = next((p for p in ok_plans if p["reason"] == "map changed" and (
            not layered or (i == walled and p["t"] >= obstacle["t"]))), None)
        st = (first or {}).get("status") or {}
        row = dict(goal=g["goal"], arrived=bool(g["result"] and g["result"]["arrived"]),
                   planning_ms=first and round(first["planning_ms"], 3), episodes=st.get("episode"),
                   path_length=st.get("path_length"), optimal_length=st.get("optimal_length"),
                   path_cost_m=metres(st.get("path_cost"), base), optimal_cost_m=metres(st.get("optimal_cost"), base),
                   cells_tested=st.get("cells_tested"), replanned=replan is not None,
                   replan_episodes=None, cold_episodes=None, replan_ms=None, fresh_ms=None, plans=len(g["plans"]),
                   driven_m=None)
        row.update(replan_stream(ok_plans[1:], gcell, base, fresh))
        traj = (g["result"] or {}).get("trajectory") or []
        row["driven_m"] = round(sum(math.dist(p[:2], q[:2]) for p, q in zip(traj, traj[1:])), 3)
        if not row["arrived"]:
            problems.append(f"goal {i} not reached: {(g['result'] or {}).get('error_msg', 'no result')}")
        if replan:
            rs = replan.get("status") or {}
            # From the cell the node planned from (its first cell), as a fresh learner would.
            start = cell_of(changed, *replan["path"][0])
            # On the costmap the planner had when it replanned, when it planned on one.
            cold = fresh.plan_json(replan["t"], start, gcell) if fresh else \
                offline(a.cli, out / "injected_map.yaml", a.config, start, gcell)
            if cold.get("status") != "ok":
                problems.append(f"goal {i}: the fresh learner on the changed map failed: {cold.get('error')}")
            row.update(replan_ms=learn_ms(replan), fresh_ms=cold.get("learn_ms") and round(cold["learn_ms"], 1),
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
    plot_run(out, base, goals, wall, last_markers(out / "bag", obstacle["t"] if obstacle else 0.0),
             read_people(out / "people.jsonl"))
    plot_learning(out, curves)
    print_table(rows)
    for p in problems:
        print("problem:", p)
    print(f"wrote {out / 'summary.json'}, {out / 'run.png'}, {out / 'learning.png'}")
    return 0 if summary["all_arrived"] and not problems else 1


def learn_ms(plan):
    """The learner's time the node reported for `plan` (its status message ends ', X ms')."""
    took = re.search(r", ([0-9.]+) ms$", (plan.get("status") or {}).get("message", ""))
    return took and float(took.group(1))


def percentile(values, q):
    """The nearest-rank q-th percentile of `values`, None when empty."""
    v = sorted(values)
    return v[max(0, math.ceil(q / 100 * len(v)) - 1)] if v else None


def replan_stream(replans, gcell, base, fresh):
    """A goal's replans (each a plan from where the robot then was to the same goal): how many,
    how many the node planned afresh, their planning time's median and p95, and, with the
    costmap server's record, fresh plans' on the costmap each of up to FRESH_SAMPLES of them had."""
    ms = [m for m in map(learn_ms, replans) if m is not None]
    row = dict(replans=len(replans), replans_fell_back=sum(bool((p.get("status") or {}).get("fell_back"))
                                                         for p in replans),
               replans_ms_median=percentile(ms, 50), replans_ms_p95=percentile(ms, 95),
               fresh_ms_median=None, fresh_ms_p95=None, fresh_samples=0)
    if fresh and replans:
        step = max(1, math.ceil(len(replans) / FRESH_SAMPLES))
        took = [fresh.plan(p["t"], cell_of(base, *p["path"][0]), gcell) for p in replans[::step]]
        took = [t for t in took if t is not None]
        row.update(fresh_ms_median=percentile(took, 50), fresh_ms_p95=percentile(took, 95), fresh_samples=len(took))
    return row


def nav2_planner(nav2_params):
    """The first planner plugin's parameters in Nav2's parameters file ({} without one)."""
    if not nav2_params:
        return {}
    import yaml

    server = yaml.safe_load(pathlib.Path(nav2_params).read_text())["planner_server"]["ros__parameters"]
    return server.get(server.get("planner_plugins", ["GridBased"])[0], {})


def goal_tolerance(history, t, goal, planner, grid):
    """Cells a plan at `t` may end from the goal: Nav2's planner `tolerance` when the goal cell
    was blocked on the costmap the planner had then (a person, or a mark of one no beam has
    cleared since, on or by it), else 0."""
    if history is None or history.at(t)[goal[1], goal[0]] < COSTMAP_OCCUPIED:
        return 0.0
    return float(planner.get("tolerance", 0.0)) / grid["resolution"]


class CostmapHistory:
    """The costmap the planner had at a moment: the costmap server's first whole costmap
    (costmap.npz) with every patch sent before then applied."""

    def __init__(self, out):
        import numpy as np

        z = np.load(out / "costmap.npz")
        self.first, self.res, self.origin = z["values"], float(z["resolution"]), tuple(z["origin"])
        lines = (out / "costmap_updates.jsonl").read_text().splitlines()
        self.patches = sorted((json.loads(l) for l in lines if l.strip()), key=lambda p: p["t"])
        self.restart()

    def restart(self):
        self.values, self.applied, self.t = self.first.copy(), 0, -math.inf

    def at(self, t):
        """The values (rows from the map's bottom) at `t`; cheapest asked in time order."""
        import numpy as np

        if t < self.t:
            self.restart()
        self.t = t
        while self.applied < len(self.patches) and self.patches[self.applied]["t"] < t:
            p = self.patches[self.applied]
            patch = np.frombuffer(base64.b64decode(p["data"]), dtype=np.int8).reshape(p["height"], p["width"])
            self.values[p["y"]:p["y"] + p["height"], p["x"]:p["x"] + p["width"]] = patch
            self.applied += 1
        return self.values


class FreshPlanner:
    """Fresh offline plans on the costmap the planner had at a moment (a CostmapHistory)."""

    def __init__(self, cli, config, history, settings):
        self.cli, self.config, self.history, self.settings = cli, config, history, settings
        self.res, self.origin = history.res, history.origin
        self.work = pathlib.Path(tempfile.mkdtemp(prefix="demo_report_"))

    def plan(self, t, start, goal):
        """A fresh plan's learner ms from cell `start` to `goal` on the costmap at `t`, or None."""
        res = self.plan_json(t, start, goal)
        return round(res["learn_ms"], 3) if res.get("status") == "ok" and res.get("learn_ms") is not None else None

    def plan_json(self, t, start, goal):
        """`tql_planner plan --json` from cell `start` to `goal` on the costmap at `t`."""
        import numpy as np

        values = self.history.at(t)
        h, w = values.shape
        # A raw map_server image as `tql_planner costmap` writes one: values as grey levels, 255
        # unknown, the top row the map's last.
        img = np.where(values < 0, 255, values).astype(np.uint8)[::-1]
        (self.work / "costmap.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + img.tobytes())
        (self.work / "costmap.yaml").write_text(
            f"image: costmap.pgm\nmode: raw\nresolution: {self.res}\norigin: [{self.origin[0]}, {self.origin[1]}, 0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n")
        return offline(self.cli, self.work / "costmap.yaml", self.config, start, goal, self.settings)


def metres(cost, grid):
    """A cost in cells (octile lengths times cost factors) in metres, None when unknown."""
    return None if cost is None or cost < 0 else round(cost * grid["resolution"], 3)


def print_table(rows):
    head = ["goal", "x, y", "arrived", "plan ms", "episodes", "moves", "cost m", "A* cost m", "replanned",
            "replan ms", "fresh ms", "replan ep.", "cold ep.", "tested replan/cold",
            "replans (fell back)", "replans ms med/p95", "fresh ms med/p95 (n)"]
    lines = []
    for i, r in enumerate(rows, 1):
        fmt = lambda v: "-" if v is None else str(v)
        lines.append([str(i), f"{r['goal'][0]:.2f}, {r['goal'][1]:.2f}", "yes" if r["arrived"] else "NO",
                      fmt(r["planning_ms"]), fmt(r["episodes"]), fmt(r["path_length"]), fmt(r["path_cost_m"]), fmt(r["optimal_cost_m"]),
                      "yes" if r["replanned"] else "no", fmt(r["replan_ms"]), fmt(r["fresh_ms"]),
                      fmt(r["replan_episodes"]), fmt(r["cold_episodes"]),
                      f"{r['replan_cells_tested']}/{r['cold_cells_tested']}" if r["replanned"] else "-",
                      f"{r['replans']} ({r['replans_fell_back']})",
                      f"{fmt(r['replans_ms_median'])}/{fmt(r['replans_ms_p95'])}",
                      f"{fmt(r['fresh_ms_median'])}/{fmt(r['fresh_ms_p95'])} ({r['fresh_samples']})"
                      if r["fresh_samples"] else "-"])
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


def read_people(path):
    """Each person's track [(x, y), ...] from the robot's people.jsonl, [] without one."""
    if not path.exists():
        return []
    rows = [json.loads(line)["people"] for line in path.read_text().splitlines() if line.strip()]
    return [[r[k] for r in rows if k < len(r)] for k in range(max((len(r) for r in rows), default=0))]


def plot_run(out, grid, goals, wall, markers, people=()):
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
    for k, track in enumerate(people):
        ax.plot([p[0] for p in track], [p[1] for p in track], color="tab:purple", lw=0.8, ls=":", alpha=0.7,
                label="people walking (the laser's)" if k == 0 else None)
        ax.add_patch(plt.Circle(track[-1], 0.3, color="tab:purple", alpha=0.3))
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
