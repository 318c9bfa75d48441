"""The start from TF (map -> odom -> base_link, from a Cyclone DDS peer) and the get_plan service."""
import math

from conftest import LATCHED, assert_valid_path, cell_of, grid_msg, initial_pose, pose_stamped
from cyclone_peer import CyclonePeer, transform
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan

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
        # Until the static map -> odom transform has reached the node the goal is refused
        # ("cannot transform"), so it is sent again until the node takes it.
        # The broadcast odom -> base_link can reach the node after the static transform: a goal
        # taken before it starts from the initialpose, and the node says so. The goal is sent
        # again until the node has the transform; from then on it must start from TF.
        goals = peer.publisher(PoseStamped, "/goal_pose")
        for _ in range(20):
            mark, seen = node.mark(), len(plans)
            peer.send(node, PoseStamped, "/goal_pose", pose_stamped(0.95, 0.85, frame="odom"), r"new goal", pub=goals)
            assert peer.spin_until(lambda: len(plans) > seen, 20), "no plan; the node said:\n" + "\n".join(node.lines)
            if not any("start from the last initialpose" in line for line in list(node.lines)[mark:]):
                break
            peer.spin_for(0.2)
        else:
            raise AssertionError("the node never had odom -> base_link; it said:\n" + "\n".join(node.lines))
        assert_valid_path(m, plans[-1], (9, 1), (1, 9))
    finally:
        cyclone.close()


def get_plan(peer, requests, service="/get_plan"):
    """Replies of get_plan to `requests`, from the rclpy peer (Fast DDS, default settings)."""
    replies = []
    for r in requests:
        msg = GetPlan.Request()
        msg.start = pose_stamped(*r["start"][:2], frame=r["start"][2])
        msg.goal = pose_stamped(*r["goal"][:2], frame=r["goal"][2])
        msg.tolerance = float(r["tolerance"])
        replies.append(peer.call(GetPlan, service, msg).plan)
    return replies


def req(start, goal, tolerance=0.0, start_frame="map"):
    return {"start": [*start, start_frame], "goal": [*goal, "map"], "tolerance": tolerance}


def path_end(m, plan):
    last = plan.poses[-1].pose.position
    return cell_of(m, last.x, last.y)


def test_get_plan_uses_the_requested_start_and_the_goal_tolerance(peer, start_node, domain):
    node = start_node()
    m = grid_msg(12, 12, BLOCK)
    with_map(peer, node, m)
    exact, refused, snapped = get_plan(peer, [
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
    off_map, no_start, good = get_plan(peer, [
        req((0.15, 0.15), (5.0, 5.0)),
        req((0.15, 0.15), (1.05, 1.05), start_frame=""),  # take the robot's pose: there is none
        req((0.15, 0.15), (1.05, 1.05)),
    ])
    assert off_map.poses == [] and no_start.poses == []
    node.wait_for(r"get_plan rejected: .*outside the map")
    node.wait_for(r"get_plan rejected: no start")
    assert_valid_path(m, good, (1, 1), (10, 10))
    assert node.alive()


def test_get_plan_replies_larger_than_a_datagram_reach_a_default_fast_dds_client(peer, start_node):
    # A long path: its reply (about 90 bytes a pose) is sent as DATA_FRAG, whose inline QoS must
    # carry the request's identity intact for rmw_fastrtps to accept it.
    from conftest import moving_ai_msg
    # 4-connected moves make the corner-to-corner path long enough (62 moves; 8-connected: 37).
    node = start_node("--ros-args", "-p", "connectivity:=4")
    m = moving_ai_msg("random-32-32-10.map")
    pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(m)
    node.wait_for(r"map 32x32")
    start, goal = (0, 0), (31, 31)
    [plan] = get_plan(peer, [req(centre_of(m, start), centre_of(m, goal))])
    cells = assert_valid_path(m, plan, start, goal)
    assert len(cells) >= 62 and len(plan.poses) * 90 > 5000


def centre_of(m, cell):
    from conftest import centre
    return centre(m, *cell)
