#!/usr/bin/env python3
"""Whether Nav2's own client gets a path at the first try right after bring-up: BasicNavigator
(nav2_simple_commander, Kilted, vendored in tests/ros/vendor) calling getPath the moment
waitUntilNav2Active returns, over --starts fresh bring-ups.

One map server (launch_scripts/map_server.py) latches the test's 4 x 3 m map
(tests/ros/test_basic_navigator.py) for the whole run, before any node starts. Then, for each
start: a fresh rclpy context and BasicNavigator, and from just before the node is spawned (as
planner_server, lifecycle:=true, Nav2's parameter file, the node's own defaults otherwise) and
launch_scripts/lifecycle_manager.py beside it,
  wait_s         the time until waitUntilNav2Active(navigator='planner_server',
                 localizer='robot_localization') returned (Kilted's polls get_state every 2 s
                 and sleeps 2 s after the poll that sees 'active', so this is the node's
                 activation rounded up to that grid, plus 2 s),
  get_state_lost how many of its get_state requests had no answer within 5 s and were
                 cancelled so that it asked again (without that it spins forever; see
                 wait_until_nav2_active in tests/ros/test_basic_navigator.py),
  first_ok       whether the first getPath right after it returned a path (no retry is made),
  get_path_ms    that getPath's latency (wait_for_server, goal, result).
A start whose waitUntilNav2Active or getPath does not return within --timeout (60 s) counts as
failed.
Everything is stopped before the next start. Prints JSON: the counts (a clean start lost no
get_state reply and got its path at the first getPath), median and p95 (nearest rank) and max of
wait_s and get_path_ms, and each start's record; exits 1 unless every start was clean.

Usage: basic_navigator_first.py [--starts 20] [--node BIN] [--timeout 60] [--debug]  (default target/release/tql_planner_node)
Run with the project's venv, the interfaces' env.sh sourced and RMW_IMPLEMENTATION=rmw_fastrtps_cpp.
"""
import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "ros"))
import conftest  # noqa: E402
from conftest import NodeProcess, _take_domain  # noqa: E402
import test_basic_navigator as tb  # noqa: E402

TIMEOUT = 60.0


def summary(values):
    got = sorted(values)
    out = {"samples": len(got)}
    if got:
        out.update(median=round(statistics.median(got), 3), p95=round(got[math.ceil(0.95 * len(got)) - 1], 3),
                   max=round(got[-1], 3))
    return out


def one_start(domain, binary, debug=False, timeout=TIMEOUT):
    """The record of one bring-up."""
    from action_msgs.msg import GoalStatus
    conftest.NODE_BIN = binary  # NodeProcess starts conftest.NODE_BIN
    started = []

    def start(*args):
        n = NodeProcess(list(args), domain)
        started.append(n)
        return n
    rec = {}
    try:
        with tb.bring_up(domain, start, wait_timeout=timeout, debug=debug) as up:
            rec["wait_s"] = round(up.wait_s, 3)
            rec["get_state_lost"] = up.get_state_lost
            t = time.monotonic()
            try:
                path = tb.get_path(up.nav, tb.START, tb.xy(tb.GOAL), timeout=timeout)
            except AssertionError as e:
                path, rec["error"] = None, str(e)
            rec["get_path_ms"] = round((time.monotonic() - t) * 1e3, 1)
            rec["first_ok"] = path is not None and up.nav.status == GoalStatus.STATUS_SUCCEEDED
            if path is not None:
                rec["poses"] = len(path.poses)
            else:
                rec.setdefault("error", "error_code %d: %s" % up.nav.getTaskError())
    except AssertionError as e:
        rec.update(first_ok=False, error=str(e))
    finally:
        for n in started:
            if n.alive():
                try:
                    n.stop()
                except AssertionError as e:
                    rec["stop"] = str(e)
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--node", default=str(conftest.NODE_BIN), help="the node binary")
    ap.add_argument("--timeout", type=float, default=TIMEOUT,
                    help="seconds for waitUntilNav2Active and for getPath before a start counts as failed")
    ap.add_argument("--debug", action="store_true", help="BasicNavigator's debug log (its get_state polls) on stderr")
    args = ap.parse_args()
    domain, lock = _take_domain()
    records = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            server = tb.MapServer(domain, tb.map_yaml(tmp))
            try:
                for i in range(args.starts):
                    rec = one_start(domain, args.node, args.debug, args.timeout)
                    records.append(rec)
                    print(f"start {i + 1}: {json.dumps(rec)}", file=sys.stderr, flush=True)
            finally:
                server.stop()
    finally:
        lock.close()
    ok = [r for r in records if r.get("first_ok")]
    clean = [r for r in ok if r.get("get_state_lost") == 0]
    print(json.dumps({
        "starts": args.starts, "node": args.node, "domain": domain,
        "first_get_path_succeeded": len(ok), "first_get_path_failed": len(records) - len(ok),
        "wait_until_nav2_active_lost_a_get_state_reply": sum(1 for r in records if r.get("get_state_lost")),
        "clean_starts": len(clean),
        "wait_until_nav2_active_s": summary([r["wait_s"] for r in records if "wait_s" in r]),
        "first_get_path_ms": summary([r["get_path_ms"] for r in ok]),
        "records": records,
    }, indent=1))
    return 0 if len(clean) == len(records) else 1


if __name__ == "__main__":
    sys.exit(main())
