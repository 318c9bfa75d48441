"""The start from TF (map -> odom -> base_link, from a Cyclone DDS peer) and the get_plan service."""
import json
import math
import os
import pathlib
import subprocess
import sys

from conftest import ROOT, LATCHED, assert_valid_path, cell_of, grid_msg, initial_pose, pose_stamped
from cyclone_peer import CyclonePeer, transform
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path

BLOCK = [(x, y) for x in range(5, 8) for y in range(5, 8)]


def with_map(peer, node, m):
    pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(m)
    node.wait_for(r"map 12x12", 10)


def test_the_start_comes_from_tf_composed_through_the_tree_and_wins_over_initialpose(peer, start_node, domain):
    cyclone = CyclonePeer(domain)
    try:
        # odom sits at (1.0, 0.0) turned by 90 degrees; base_link is at (0.15, 0.05) in odom,
        # so at (0.95, 0.15) in map: cell (9, 1).
        cyclone.tf_static([transform("map", "odom", 1.0, 0.0, math.pi / 2)])
        cyclone.tf_broadcast(lambda: [transform("odom", "base_link", 0.15, 0.05)])
        node = start_node()
        m = grid_msg(12, 12, BLOCK)
        with_map(peer, node, m)
        plans = peer.collect(Path, "/plan", LATCHED)
        peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(0.05, 0.05), r"initial pose")
        # The goal is given in odom: (0.95, 0.85) in odom is (0.15, 0.95) in map, cell (1, 9).
        peer.send(node, PoseStamped, "/goal_pose", pose_stamped(0.95, 0.85, frame="odom"), r"new goal|goal rejected")
        assert peer.spin_until(lambda: plans, 20), "no plan"
        assert_valid_path(m, plans[-1], (9, 1), (1, 9))
    finally:
        cyclone.close()


def get_plan(domain, requests, service="/get_plan"):
    """Replies of get_plan to `requests`, from an rclpy client in its own process."""
    env = dict(os.environ, FASTDDS_DEFAULT_PROFILES_FILE=str(ROOT / "config" / "fastdds_localhost.xml"))
    out = subprocess.run([sys.executable, str(pathlib.Path(__file__).with_name("get_plan_client.py")),
                          str(domain), service, json.dumps(requests)],
                         capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    replies = json.loads(out.stdout.strip().splitlines()[-1])
    paths = []
    for r in replies:
        assert "error" not in r, r
        p = Path()
        p.header.frame_id = r["frame"]
        for x, y, frame in r["poses"]:
            p.poses.append(pose_stamped(x, y, frame))
        paths.append(p)
    return paths


def req(start, goal, tolerance=0.0, start_frame="map"):
    return {"start": [*start, start_frame], "goal": [*goal, "map"], "tolerance": tolerance}


def path_end(m, plan):
    last = plan.poses[-1].pose.position
    return cell_of(m, last.x, last.y)


def test_get_plan_uses_the_requested_start_and_the_goal_tolerance(peer, start_node, domain):
    node = start_node()
    m = grid_msg(12, 12, BLOCK)
    with_map(peer, node, m)
    exact, refused, snapped = get_plan(domain, [
        req((0.15, 0.15), (1.05, 1.05)),
        req((0.15, 0.15), (0.65, 0.65)),          # in the middle of the block, no tolerance
        req((0.15, 0.15), (0.65, 0.65), 0.25),    # the same goal with 0.25 m tolerance
    ])
    assert_valid_path(m, exact, (1, 1), (10, 10))
    assert refused.poses == []
    end = path_end(m, snapped)
    assert_valid_path(m, snapped, (1, 1), end)
    assert math.hypot(end[0] - 6, end[1] - 6) <= 2.5 and end not in BLOCK


def test_get_plan_answers_bad_requests_with_an_empty_plan_and_keeps_serving(peer, start_node, domain):
    node = start_node()
    m = grid_msg(12, 12, BLOCK)
    with_map(peer, node, m)
    off_map, no_start, good = get_plan(domain, [
        req((0.15, 0.15), (5.0, 5.0)),
        req((0.15, 0.15), (1.05, 1.05), start_frame=""),  # take the robot's pose: there is none
        req((0.15, 0.15), (1.05, 1.05)),
    ])
    assert off_map.poses == [] and no_start.poses == []
    node.wait_for(r"get_plan rejected: .*outside the map")
    node.wait_for(r"get_plan rejected: no start")
    assert_valid_path(m, good, (1, 1), (10, 10))
    assert node.alive()
