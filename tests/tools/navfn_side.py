#!/usr/bin/env python3
"""Cold requests beside Nav2's NavFn: the learner, the tuned A* and NavFn on the same queries.

For each map, `tql_planner bench --methods tql_rwkt --jobs 1 --json --export-grid G` plans the
queries (the learner and the tuned A* timed in one process, each the mean of warm repeats to at
least a millisecond) and writes the grid it planned on; then `navfn_ref G QUERIES REPS` (Nav2's
NavFn built standalone from its own source, one whole request from scratch per run, the median
of REPS runs) and `navfn_ref ... astar` time the same queries. NavFn runs in its own process, so
its ratios are across processes: read them as a side-by-side, not to a few per cent.

NavFn's costs are not the crate's (it adds a neutral cost of 50 per cell and scales the costmap
value by 0.8), so its paths are not the same optimum; only its time is compared. NavFn makes the
map's outermost rows and columns obstacles: a query it cannot plan there is counted, not timed.

With --day, each map's warehouse day instead (`bench --day --json --export-grid G`, a static
map): every request of the day as the cached learner planned it (`ms`, caches flushed before
it) beside NavFn planning the same request from scratch, over the day and after the first
request to each station.

Usage: navfn_side.py --navfn-ref DIR [--bin target/release/tql_planner] [--queries 20]
                     [--reps 5] [--day [--stations 20] [--requests 200]] MAP[::EXTRA ARGS] ...
e.g.   navfn_side.py --navfn-ref NAVFN_REF_DIR config/maps/nav2_depot.yaml \\
           "costmap.yaml::--set occupied_threshold=99"
Prints JSON: per map the median and p95 (nearest rank) of each planner's ms, and of the
learner's ms over NavFn's (Dijkstra, Nav2's default, and with use_astar) per query.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile


def pct(values, p):
    if not values:
        return None
    v = sorted(values)
    return v[max(0, min(len(v) - 1, math.ceil(p * len(v)) - 1))]


def build_navfn(src, out_dir):
    out = os.path.join(out_dir, "navfn_ref")
    env = dict(os.environ, OUT=out)
    subprocess.run(["sh", os.path.join(src, "build.sh")], check=True, env=env,
                   stdout=subprocess.DEVNULL)
    return out


def run_navfn(navfn, grid, queries, reps, astar):
    cmd = [navfn, grid, queries, str(reps)] + (["astar"] if astar else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 5:
            continue
        rows.append({"ms": float(parts[0]), "found": parts[3] == "1"})
    return rows


def side_by_side(args, navfn, spec, tmp):
    map_path, _, extra = spec.partition("::")
    grid = os.path.join(tmp, "grid")
    cmd = [args.bin, "bench", "--map", map_path, "--methods", "tql_rwkt", "--jobs", "1",
           "--queries", str(args.queries), "--seed", "1", "--json", "--export-grid", grid]
    cmd += shlex.split(extra)
    bench = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    per_query = bench["tql_rwkt"]["per_query"]
    queries = os.path.join(tmp, "queries")
    with open(queries, "w") as f:
        for q in per_query:
            f.write("%d %d %d %d\n" % (*q["start"], *q["goal"]))
    dijkstra = run_navfn(navfn, grid, queries, args.reps, astar=False)
    astar = run_navfn(navfn, grid, queries, args.reps, astar=True)
    learn = [q["learn_ms"] for q in per_query]
    tuned = [q["astar_ms"] for q in per_query]
    row = {
        "map": spec,
        "queries": len(per_query),
        "optimal_share": bench["tql_rwkt"]["optimal_share"],
        "navfn_found": sum(r["found"] for r in dijkstra),
        "learner_ms": {"median": pct(learn, 0.5), "p95": pct(learn, 0.95)},
        "tuned_astar_ms": {"median": pct(tuned, 0.5), "p95": pct(tuned, 0.95)},
    }
    for name, runs in (("navfn", dijkstra), ("navfn_astar", astar)):
        found = [(q, r) for q, r in zip(per_query, runs) if r["found"]]
        ms = [r["ms"] for _, r in found]
        over = [q["learn_ms"] / max(r["ms"], 1e-9) for q, r in found]
        row[name + "_ms"] = {"median": pct(ms, 0.5), "p95": pct(ms, 0.95)}
        row["learner_over_" + name] = {"median": pct(over, 0.5), "p95": pct(over, 0.95)}
    return row


def day_side_by_side(args, navfn, spec, tmp):
    map_path, _, extra = spec.partition("::")
    grid = os.path.join(tmp, "grid")
    cmd = [args.bin, "bench", "--map", map_path, "--day", "--stations", str(args.stations),
           "--requests", str(args.requests), "--seed", "1", "--json", "--export-grid", grid]
    cmd += shlex.split(extra)
    day = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    reqs = day["per_request"]
    queries = os.path.join(tmp, "queries")
    with open(queries, "w") as f:
        for q in reqs:
            f.write("%d %d %d %d\n" % (*q["start"], *q["goal"]))
    row = {"map": spec, "requests": len(reqs),
           "optimal_share": sum(q["optimal"] for q in reqs) / max(1, len(reqs)),
           "learner_ms": {"median": pct([q["ms"] for q in reqs], 0.5),
                          "p95": pct([q["ms"] for q in reqs], 0.95),
                          "total": sum(q["ms"] for q in reqs)}}
    for name, astar in (("navfn", False), ("navfn_astar", True)):
        runs = run_navfn(navfn, grid, queries, args.reps, astar=astar)
        found = [(q, r) for q, r in zip(reqs, runs) if r["found"]]
        ms = [r["ms"] for _, r in found]
        row[name + "_found"] = len(found)
        row[name + "_ms"] = {"median": pct(ms, 0.5), "p95": pct(ms, 0.95), "total": sum(ms)}
        for part, keep in (("", lambda q: True), ("_after_first", lambda q: not q["cold"])):
            over = [q["ms"] / max(r["ms"], 1e-9) for q, r in found if keep(q)]
            row["learner_over_" + name + part] = {"median": pct(over, 0.5), "p95": pct(over, 0.95)}
        total = max(sum(r["ms"] for _, r in found), 1e-9)
        whole = len(found) == len(reqs)
        row["learner_total_over_" + name] = row["learner_ms"]["total"] / total if whole else None
        # With the goals' completions between requests (`idle_ms`): the planner's CPU.
        busy = sum(q["ms"] + q["idle_ms"] for q in reqs)
        row["planner_time_over_" + name] = busy / total if whole else None
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--navfn-ref", required=True, help="navfn_ref's source directory")
    ap.add_argument("--bin", default="target/release/tql_planner")
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--day", action="store_true", help="each map's warehouse day (bench --day)")
    ap.add_argument("--stations", type=int, default=20)
    ap.add_argument("--requests", type=int, default=200)
    ap.add_argument("maps", nargs="+")
    args = ap.parse_args()
    if not os.path.isfile(os.path.join(args.navfn_ref, "build.sh")):
        sys.exit("navfn_side.py: %s has no build.sh (navfn_ref's source directory)" % args.navfn_ref)
    with tempfile.TemporaryDirectory() as tmp:
        navfn = build_navfn(os.path.abspath(args.navfn_ref), tmp)
        run = day_side_by_side if args.day else side_by_side
        rows = [run(args, navfn, spec, tmp) for spec in args.maps]
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
