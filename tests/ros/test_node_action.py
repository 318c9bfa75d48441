"""The compute_path_to_pose action (nav2_msgs/action/ComputePathToPose) driven by an rclpy
ActionClient with the generated types, as Nav2's navigator drives a planner server; the start
from /tf published by rclpy with tf2_msgs; planner_status read with the generated type."""
import math
import time

from conftest import LATCHED, assert_valid_path, centre, grid_msg, pose_stamped, shortest
from geometry_msgs.msg import TransformStamped
from nav2_msgs.action import ComputePathToPose
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage
from tql_planner.msg import PlannerStatus

Result = ComputePathToPose.Result
WALL = [(6, y) for y in range(0, 9)]  # a wall with a gap at the top of a 12x12 map
M = grid_msg(12, 12, WALL)
START, GOAL = (1, 1), (10, 1)


class ActionPeer:
    """An ActionClient for compute_path_to_pose on the test peer, and a map for the node."""

    def __init__(self, peer, node, with_map=True, name="/compute_path_to_pose"):
        self.peer, self.node = peer, node
        self.client = ActionClient(peer.node, ComputePathToPose, name)
        assert peer.spin_until(self.client.server_is_ready, 20), "action server not found"
        if with_map:
            pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
            assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
            pub.publish(M)
            node.wait_for(r"map 12x12", 10)

    def send(self, goal_cell=GOAL, start_cell=START, use_start=True, planner_id="", frame="map"):
        g = ComputePathToPose.Goal()
        g.goal = pose_stamped(*centre(M, *goal_cell), frame=frame)
        g.start = pose_stamped(*centre(M, *start_cell))
        g.use_start, g.planner_id = use_start, planner_id
        future = self.client.send_goal_async(g)
        assert self.peer.spin_until(future.done, 20), "goal not answered"
        handle = future.result()
        assert handle.accepted
        return handle

    def result(self, handle, timeout=30):
        future = handle.get_result_async()
        assert self.peer.spin_until(future.done, timeout), "no result"
        return future.result()


def test_a_path_of_astar_length_with_the_start_given_and_from_tf(peer, start_node):
    node = start_node()
    a = ActionPeer(peer, node)
    plans = peer.collect(Path, "/plan", LATCHED)
    t0 = time.time()
    r = a.result(a.send())
    rtt = time.time() - t0
    assert r.status == 4, r.status  # SUCCEEDED
    assert r.result.error_code == Result.NONE and r.result.error_msg == ""
    cells = assert_valid_path(M, r.result.path, START, GOAL)
    assert len(cells) - 1 == shortest(M, START, GOAL)
    assert r.result.planning_time.sec >= 0
    # The path is also published on `plan`, as planner_server does.
    assert peer.spin_until(lambda: plans, 10)
    assert assert_valid_path(M, plans[-1], START, GOAL) == cells
    print(f"compute_path_to_pose round trip {rtt * 1e3:.1f} ms")

    # use_start false: the robot's pose from /tf, published by rclpy with tf2_msgs.
    tf = peer.publisher(TFMessage, "/tf_static", QoSProfile(
        depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE))
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = "map", "base_link"
    t.transform.translation.x, t.transform.translation.y = centre(M, 2, 10)
    t.transform.rotation.w = 1.0
    tf.publish(TFMessage(transforms=[t]))
    peer.spin_for(0.5)
    r = a.result(a.send(use_start=False))
    assert r.status == 4, (r.status, r.result.error_msg)
    cells = assert_valid_path(M, r.result.path, (2, 10), GOAL)
    assert len(cells) - 1 == shortest(M, (2, 10), GOAL)
