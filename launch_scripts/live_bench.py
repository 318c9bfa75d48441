#!/usr/bin/env python3
"""What the live view costs: the node plans the same goals on a map twice, once with the live
view off and once on with a viewer subscribed to every channel, and this prints (JSON) the
viewer's bytes a second per channel and the node's CPU seconds in both runs.

    .venv/bin/python launch_scripts/live_bench.py --map config/maps/turtlebot3_world.yaml

Needs the built node and the venv with its typed interfaces (launch_scripts/ros_env.sh)."""
import argparse
import asyncio
import json
import os
import pathlib
import random
import socket
import subprocess
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "launch_scripts"))
sys.path.insert(0, str(ROOT / "tests" / "ros"))

import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped, TransformStamped  # noqa: E402
from ros_common import LATCHED, RELIABLE, TF, centre_of, load_map_yaml, reachable  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from live.foxglove_client import LiveClient  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_seconds(pid):
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run(args, goals, start, live_port, domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    node = subprocess.Popen(
        [str(ROOT / "target" / "release" / "tql_planner_node"), "--ros-args",
         "-p", f"map_yaml:={pathlib.Path(args.map).resolve()}", "-p", f"foxglove_port:={live_port}",
         "-p", "status_every_episodes:=1"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []
    ready = threading.Event()

    def read():
        for line in node.stderr:
            lines.append(line)
            if "ready:" in line:
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(120):
        node.kill()
        raise SystemExit("live_bench: the node never became ready:\n" + "".join(lines))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    peer = rclpy.create_node("live_bench", context=ctx)
    tf_pub = peer.create_publisher(TFMessage, "/tf", TF)
    goal_pub = peer.create_publisher(PoseStamped, "/goal_pose", RELIABLE)
    client_box = {}

    async def viewer(stop):
        client = await LiveClient.connect(live_port)
        await client.until(lambda c: len(c.channels) >= 8, 10)
        await client.subscribe(*client.channels)
        client.bytes = {}
        orig = client._handle

        async def counting(frame):
            if not isinstance(frame, str) and frame[0] == 1:
                sub = int.from_bytes(frame[1:5], "little")
                topic = client._subs.get(sub, "?")
                client.bytes[topic] = client.bytes.get(topic, 0) + len(frame)
            await orig(frame)

        client._handle = counting
        client_box["c"] = client
        while not stop.is_set():
            await client.pump(0.2)
        await client.close()

    stop = threading.Event()
    viewer_thread = None
    if live_port:
        viewer_thread = threading.Thread(target=lambda: asyncio.run(viewer(stop)), daemon=True)
        viewer_thread.start()
        deadline = time.time() + 10
        while "c" not in client_box and time.time() < deadline:
            time.sleep(0.05)
    t0 = time.time()
    cpu0 = cpu_seconds(node.pid)
    next_goal = t0
    sent = 0
    while time.time() - t0 < args.seconds:
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = "map", "base_link"
        t.header.stamp = peer.get_clock().now().to_msg()
        t.transform.translation.x, t.transform.translation.y = start
        t.transform.rotation.w = 1.0
        tf_pub.publish(TFMessage(transforms=[t]))
        if time.time() >= next_goal and sent < len(goals):
            g = PoseStamped()
            g.header.frame_id = "map"
            g.pose.position.x, g.pose.position.y = goals[sent]
            g.pose.orientation.w = 1.0
            goal_pub.publish(g)
            sent += 1
            next_goal += args.seconds / len(goals)
        time.sleep(0.05)
    wall = time.time() - t0
    cpu = cpu_seconds(node.pid) - cpu0
    stop.set()
    if viewer_thread:
        viewer_thread.join(5)
    planned = sum(1 for l in lines if "plan after" in l or ": plan " in l or l.startswith("plan") or " plan of " in l)
    node.send_signal(2)
    node.wait(20)
    peer.destroy_node()
    rclpy.shutdown(context=ctx)
    counted = client_box["c"].bytes if "c" in client_box else {}
    return {"wall_s": round(wall, 2), "node_cpu_s": round(cpu, 3), "goals_sent": sent,
            "bytes_per_s": {t: round(b / wall) for t, b in sorted(counted.items())},
            "total_bytes_per_s": round(sum(counted.values()) / wall)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--map", required=True, help="map_server YAML")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--goals", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    grid = load_map_yaml(args.map)
    free = [(c, r) for r in range(grid["height"]) for c in range(grid["width"])
            if 0 <= grid["data"][r * grid["width"] + c] < 50]
    rng = random.Random(args.seed)
    start_cell = rng.choice(free)
    area = sorted(reachable(grid, start_cell))
    goals = [centre_of(grid, *rng.choice(area)) for _ in range(args.goals)]
    start = centre_of(grid, *start_cell)
    domain = 150 + os.getpid() % 50
    off = run(args, goals, start, 0, domain)
    on = run(args, goals, start, free_port(), domain)
    print(json.dumps({
        "map": args.map, "cells": grid["width"] * grid["height"],
        "off": off, "on": on,
        "live_cpu_share": round((on["node_cpu_s"] - off["node_cpu_s"]) / max(on["node_cpu_s"], 1e-9), 3),
    }, indent=1))


if __name__ == "__main__":
    main()
