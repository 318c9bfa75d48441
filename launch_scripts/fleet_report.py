#!/usr/bin/env python3
"""The fleet demo's stations and report (`demo.sh --fleet N`).

  fleet_report.py stations MAP --robots N --goals G [--stations K] [--seed S]
      Prints one line per robot: its start station, then G stations to drive to (X,Y each), all
      drawn from K stations (free cells with 0.35 m of clearance, at least 2 m apart, reachable
      from one another), each goal another station than the robot is at.

  fleet_report.py report DIR --map MAP --cli TQL_PLANNER --robots N
      Reads each robot's navigator record (DIR/robotI.jsonl), prints a table per robot (goals
      reached, plans, the share planned from cached goal values, the planner's time per plan),
      and runs the same requests through a fresh tuned A* (`tql_planner bench` on the costmap the
      planner had, the costmap server's static and inflation layers) to put the planner's total
      time beside A*'s. Writes DIR/fleet_summary.json and DIR/fleet.png (the map and each
      robot's driven path). Exits 0 when every goal was reached and every plan cost the optimum.
"""
import argparse
import json
import math
import pathlib
import random
import re
import statistics
import subprocess
import sys

from ros_common import cell_of, centre_of, clear_cells, load_map_yaml, reachable

STATION_CLEARANCE_M = 0.35  # beyond the costmap's inscribed radius (0.105 m) and lethal band
STATION_SPACING_M = 2.0
# The costmap server's defaults (costmap_server.py): what the planner planned on.
COSTMAP_ARGS = ["--robot-radius", "0.105", "--inflation-radius", "0.7", "--cost-scaling-factor", "3.0"]
COSTMAP_OCCUPIED = 99  # the node's occupied_threshold on a costmap: inscribed and lethal


def stations(a):
    grid = load_map_yaml(a.map)
    rng = random.Random(a.seed)
    cells = clear_cells(grid, STATION_CLEARANCE_M)
    if not cells:
        sys.exit(f"fleet_report: {a.map} has no cell with {STATION_CLEARANCE_M} m of clearance")
    # One connected region: the largest reachable set from a few tries.
    region = max((reachable(grid, rng.choice(cells)) for _ in range(5)), key=len)
    cells = [c for c in cells if c in region]
    rng.shuffle(cells)
    picked = []
    for c in cells:
        p = centre_of(grid, *c)
        if all(math.dist(p, q) >= STATION_SPACING_M for q in picked):
            picked.append(p)
        if len(picked) == a.stations:
            break
    if len(picked) < max(a.robots, 2):
        sys.exit(f"fleet_report: only {len(picked)} stations {STATION_SPACING_M} m apart fit on {a.map}")
    for i in range(a.robots):
        at = i % len(picked)
        line = [picked[at]]
        for _ in range(a.goals):
            at = rng.choice([k for k in range(len(picked)) if k != at])
            line.append(picked[at])
        print(" ".join(f"{x:.3f},{y:.3f}" for x, y in line))


def read_record(path):
    goals, plans = [], []
    if not path.exists():
        return goals, plans
    for line in path.read_text().splitlines():
        e = json.loads(line)
        if e["event"] == "result":
            goals.append(e)
        elif e["event"] == "plan":
            plans.append(e)
    return goals, plans


LEARN_MS = re.compile(r", ([0-9.]+) ms$")
# The node's line for a goal's layer completed off the executor after a request (value_cache_complete).
COMPLETED_MS = re.compile(r"completed for the whole map \((\d+) cells, ([0-9.]+) ms\)")


def completions_ms(out):
    """The node's time completing cached goals' layers between requests, from its log."""
    log = out / "logs" / "node.log"
    if not log.exists():
        return 0.0, 0
    found = [float(m.group(2)) for m in COMPLETED_MS.finditer(log.read_text())]
    return sum(found), len(found)


def percentile(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, max(0, math.ceil(q * len(v)) - 1))] if v else float("nan")


def astar_times(a, out, grid, queries):
    """A fresh tuned A*'s time (ms, the bench's warm mean) for each (start, goal) cell pair, on
    the costmap the planner had, in one process."""
    costmap = out / "fleet_costmap.yaml"
    run = subprocess.run([a.cli, "costmap", a.map, "--out", str(costmap), *COSTMAP_ARGS],
                         capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"fleet_report: tql_planner costmap failed: {run.stderr.strip()}")
    scen = out / "fleet.scen"
    rows = [f"0\tfleet\t{grid['width']}\t{grid['height']}\t{s[0]}\t{s[1]}\t{g[0]}\t{g[1]}\t0" for s, g in queries]
    scen.write_text("version 1\n" + "\n".join(rows) + "\n")
    run = subprocess.run([a.cli, "bench", "--map", str(costmap), "--scen", str(scen), "--queries", str(len(queries)),
                          "--methods", "tql_rwkt", "--jobs", "1", "--json",
                          "--set", f"occupied_threshold={COSTMAP_OCCUPIED}"], capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"fleet_report: tql_planner bench failed: {run.stderr.strip()}")
    bench = json.loads(run.stdout)
    # The bench plans the queries in the file's order, sorted: map each back by its cells.
    by_query = {}
    for (s, g), ms in zip(bench["queries"], bench["astar_ms"]["per_query"]):
        by_query[(tuple(s), tuple(g))] = ms
    return by_query


def report(a):
    out = pathlib.Path(a.dir)
    grid = load_map_yaml(a.map)
    robots = []
    all_plans = []
    for i in range(1, a.robots + 1):
        goals, plans = read_record(out / f"robot{i}.jsonl")
        robots.append((f"robot{i}", goals, plans))
        all_plans += [(f"robot{i}", p) for p in plans]
    queries = []
    for _, p in all_plans:
        s = cell_of(grid, *p["start"])
        g = cell_of(grid, *p["path"][-1]) if p["path"] else None
        p["cells"] = (s, g)
        if s and g and p["status"]:
            queries.append((s, g))
    astar = astar_times(a, out, grid, sorted(set(queries))) if queries else {}

    rows, summary, ok = [], {"robots": {}}, True
    planner_total = astar_total = 0.0
    for name, goals, plans in robots:
        served = [p for p in plans if p["status"]]
        learn = [float(m.group(1)) for p in served if (m := LEARN_MS.search(p["status"]["message"]))]
        cached = sum(1 for p in served if p["status"].get("goal_cached"))
        # A goal's first plan from the cache: another robot's (or this one's) earlier trip there.
        firsts = [p for p in served if p["reason"] == "new goal"]
        first_cached = sum(1 for p in firsts if p["status"].get("goal_cached"))
        optimal = all(abs(p["status"]["path_cost"] - p["status"]["optimal_cost"])
                      <= 1e-6 * max(1.0, p["status"]["optimal_cost"]) for p in served)
        fresh = [astar[p["cells"]] for p in served if p["cells"] in astar]
        reached = sum(1 for g in goals if g["arrived"])
        ok &= reached == len(goals) and len(goals) > 0 and optimal
        planner_total += sum(learn)
        astar_total += sum(fresh)
        summary["robots"][name] = dict(
            goals=len(goals), reached=reached, plans=len(plans), served=len(served), cached=cached,
            new_goal_plans=len(firsts), new_goal_plans_cached=first_cached,
            all_optimal=optimal, median_plan_ms=statistics.median(learn) if learn else None,
            p95_plan_ms=percentile(learn, 0.95) if learn else None,
            planner_ms=sum(learn), fresh_astar_ms=sum(fresh))
        rows.append((name, f"{reached}/{len(goals)}", len(plans), f"{cached}/{len(served)}",
                     f"{first_cached}/{len(firsts)}",
                     f"{statistics.median(learn):.2f}" if learn else "-",
                     f"{percentile(learn, 0.95):.2f}" if learn else "-",
                     f"{sum(learn):.1f}", f"{sum(fresh):.1f}", "yes" if optimal else "NO"))
    served_all = sum(r["served"] for r in summary["robots"].values())
    cached_all = sum(r["cached"] for r in summary["robots"].values())
    completed_ms, completions = completions_ms(out)
    summary.update(cache_hit_rate=cached_all / served_all if served_all else None,
                   planner_ms=planner_total, fresh_astar_ms=astar_total,
                   planner_over_fresh_astar=planner_total / astar_total if astar_total else None,
                   completions=completions, completions_ms=completed_ms,
                   planner_with_completions_over_fresh_astar=(planner_total + completed_ms) / astar_total
                   if astar_total else None,
                   note="planner_ms: the node's learning time per plan (its log line), in the node's "
                        "process with the robots' requests in parallel; fresh_astar_ms: a fresh tuned A* "
                        "on the same requests, one after another in one bench process")
    head = ("robot", "reached", "plans", "cached", "new goal cached", "median ms", "p95 ms", "planner ms", "fresh A* ms", "optimal")
    widths = [max(len(str(r[k])) for r in rows + [head]) for k in range(len(head))]
    for r in [head] + rows:
        print("  ".join(str(v).rjust(w) for v, w in zip(r, widths)))
    rate = summary["cache_hit_rate"]
    firsts_all = sum(r["new_goal_plans"] for r in summary["robots"].values())
    first_cached_all = sum(r["new_goal_plans_cached"] for r in summary["robots"].values())
    summary.update(new_goal_plans=firsts_all, new_goal_plans_cached=first_cached_all)
    if rate is not None:
        print(f"cache hits: {cached_all} of {served_all} plans ({100 * rate:.0f}%); a goal's first plan "
              f"(the navigator's 'new goal') from the cache: {first_cached_all} of {firsts_all}")
    else:
        print("no plans")
    if astar_total:
        print(f"planner time {planner_total:.1f} ms against a fresh A*'s {astar_total:.1f} ms on the same "
              f"requests ({planner_total / astar_total:.2f}x); with the {completions} goals' layers completed "
              f"between requests ({completed_ms:.1f} ms), {(planner_total + completed_ms) / astar_total:.2f}x")
    (out / "fleet_summary.json").write_text(json.dumps(summary, indent=1))
    plot(out, grid, robots)
    return 0 if ok else 1


def plot(out, grid, robots):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    w, h, res = grid["width"], grid["height"], grid["resolution"]
    ox, oy, _ = grid["origin"]
    img = np.array(grid["data"], dtype=float).reshape(h, w)
    fig, ax = plt.subplots(figsize=(6, 6 * h / w + 0.5))
    ax.imshow(np.where(img < 0, 0.5, img / 100.0), cmap="Greys", origin="lower",
              extent=(ox, ox + w * res, oy, oy + h * res))
    for (name, goals, _), colour in zip(robots, ["tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple"] * 4):
        for k, g in enumerate(goals):
            xs = [p[0] for p in g["trajectory"]]
            ys = [p[1] for p in g["trajectory"]]
            ax.plot(xs, ys, color=colour, lw=1.2, label=name if k == 0 else None)
            if xs:
                ax.plot(xs[-1], ys[-1], "o", color=colour, ms=4)
    ax.set_title("fleet: each robot's driven paths (dots: goals reached)")
    if any(goals for _, goals, _ in robots):
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fleet.png", dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    st = sub.add_parser("stations")
    st.add_argument("map")
    st.add_argument("--robots", type=int, required=True)
    st.add_argument("--goals", type=int, required=True)
    st.add_argument("--stations", type=int, default=6)
    st.add_argument("--seed", type=int, default=1)
    rp = sub.add_parser("report")
    rp.add_argument("dir")
    rp.add_argument("--map", required=True)
    rp.add_argument("--cli", required=True)
    rp.add_argument("--robots", type=int, required=True)
    a = ap.parse_args()
    if a.command == "stations":
        if a.robots < 1 or a.goals < 1 or a.stations < 2:
            ap.error("--robots and --goals must be >= 1, --stations >= 2")
        stations(a)
        return 0
    return report(a)


if __name__ == "__main__":
    sys.exit(main())
