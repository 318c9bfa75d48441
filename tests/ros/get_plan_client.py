"""Calls nav_msgs/srv/GetPlan from rclpy in a process of its own, so that Fast DDS can be given the
loopback-only profile (config/fastdds_localhost.xml) that large replies need from ros2-client.
Usage: get_plan_client.py DOMAIN SERVICE REQUESTS_JSON -> prints the replies as JSON."""
import json
import math
import sys
import time

import rclpy
from nav_msgs.srv import GetPlan


def pose(p, spec):
    x, y, frame = spec
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y = x, y
    p.pose.orientation.w = 1.0


def main():
    domain, service, requests = int(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3])
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("get_plan_client")
    client = node.create_client(GetPlan, service)
    if not client.wait_for_service(timeout_sec=15):
        print(json.dumps({"error": "service not available"}))
        return 1
    out = []
    for r in requests:
        req = GetPlan.Request()
        pose(req.start, r["start"])
        pose(req.goal, r["goal"])
        req.tolerance = float(r.get("tolerance", 0.0))
        future = client.call_async(req)
        deadline = time.time() + 30
        while not future.done() and time.time() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        if not future.done():
            out.append({"error": "no reply"})
            continue
        plan = future.result().plan
        out.append({"frame": plan.header.frame_id,
                    "poses": [[p.pose.position.x, p.pose.position.y, p.header.frame_id] for p in plan.poses]})
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
