#!/usr/bin/env python3
"""Goal-to-path latency through DDS against the planning time alone, on the TurtleBot3 world map.

Samples N reachable queries with `tql_planner bench` (which also times the learning alone, in
process), then starts tql_planner_node on the same map and, for each query, publishes the start on
initialpose and the goal on goal_pose from rclpy and times until the plan arrives.
Usage: latency.py [N] -> JSON on stdout. Run with the project's venv and RMW_IMPLEMENTATION set.
"""
import json
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "ros"))
from conftest import CLI_BIN, MAPS, NodeProcess, Peer, initial_pose, pose_stamped  # noqa: E402
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from conftest import LATCHED  # noqa: E402


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    yaml = str(MAPS / "turtlebot3_world.yaml")
    bench = json.loads(subprocess.run([str(CLI_BIN), "bench", "--map", yaml, "--queries", str(n), "--methods",
                                       "tql_rwkt", "--json"], capture_output=True, text=True, check=True).stdout)
    world = lambda c: (-10.0 + (c[0] + 0.5) * 0.05, -10.0 + (c[1] + 0.5) * 0.05)
    domain = 90
    node = NodeProcess(["--ros-args", "-p", f"map_yaml:={yaml}"], domain)
    node.wait_for("ready", 20)
    peer = Peer(domain)
    plans = peer.collect(Path, "/plan", LATCHED)
    goal_pub = peer.publisher(PoseStamped, "/goal_pose")
    peer.spin_until(lambda: goal_pub.get_subscription_count() > 0, 10)
    latencies, node_ms = [], []
    for (start, goal) in bench["queries"]:
        peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*world(start)), "initial pose")
        seen, mark = len(plans), node.mark()
        t0 = time.perf_counter()
        goal_pub.publish(pose_stamped(*world(goal)))
        if not peer.spin_until(lambda: len(plans) > seen, 30):
            raise SystemExit("no plan for " + repr((start, goal)))
        latencies.append(1e3 * (time.perf_counter() - t0))
        line = node.wait_for(r"plan: .* ms", 5, since=mark)
        node_ms.append(float(line.rsplit(",", 1)[1].strip().split()[0]))
    node.stop()
    peer.close()
    learn = [q["learn_ms"] for q in bench["tql_rwkt"]["per_query"]]
    print(json.dumps({
        "queries": len(latencies),
        "goal_to_path_ms": {"median": statistics.median(latencies), "max": max(latencies)},
        "learning_in_node_ms": {"median": statistics.median(node_ms), "max": max(node_ms)},
        "learning_in_cli_ms": {"median": statistics.median(learn), "max": max(learn)},
        "astar_ms_median": bench["astar_ms"]["median"],
        "overhead_ms_median": statistics.median(l - m for l, m in zip(latencies, node_ms)),
    }, indent=1))


if __name__ == "__main__":
    main()
