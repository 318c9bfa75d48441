"""The node in place of Nav2's planner_server: Nav2's own parameter file read as written, paths a
controller can follow (poses facing along the path, the goal's yaw or the final approach's at the
end) and the goal tolerance as NavFn's (the nearest free cell reachable from the start)."""
import math

from conftest import ROOT, assert_valid_path, centre, pose_stamped
from nav2_msgs.action import ComputePathToPose
from test_node_action import GOAL, M, START, ActionPeer

NAV2_PARAMS = ("--ros-args", "-r", "__node:=planner_server",
               "--params-file", str(ROOT / "config" / "nav2" / "nav2_params.yaml"))
Result = ComputePathToPose.Result


def yaw_of(pose):
    q = pose.pose.orientation
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def same_angle(a, b):
    return abs(math.remainder(a - b, 2 * math.pi)) < 1e-6


def send(a, goal_xy, goal_yaw=0.0, planner_id=""):
    g = ComputePathToPose.Goal()
    g.goal = pose_stamped(*goal_xy, yaw=goal_yaw)
    g.start = pose_stamped(*centre(M, *START))
    g.use_start, g.planner_id = True, planner_id
    future = a.client.send_goal_async(g)
    assert a.peer.spin_until(future.done, 20), "goal not answered"
    return a.result(future.result())


def test_with_navs_parameter_file_it_runs_as_planner_server_and_says_what_it_made_of_the_file(peer, start_node):
    node = start_node(*NAV2_PARAMS)
    node.wait_for(r"planner plugin 'GridBased' \(nav2_navfn_planner::NavfnPlanner\) is planned by tql_planner")
    node.wait_for(r"'GridBased.use_astar' is not one of tql_planner's; ignored")
    node.wait_for(r"parameter 'costmap_update_timeout' in a parameters file is not declared")
    a = ActionPeer(peer, node)
    r = send(a, centre(M, *GOAL), planner_id="GridBased")
    assert r.status == 4 and r.result.error_code == Result.NONE, r.result.error_msg
    assert_valid_path(M, r.result.path, START, GOAL)
    r = send(a, centre(M, *GOAL), planner_id="NavFn")
    assert r.result.error_code == Result.INVALID_PLANNER and "GridBased" in r.result.error_msg
    # GridBased.tolerance 0.5 m (5 cells): a goal in the pocket's wall plans to the nearest free
    # cell reachable from the start, (9, 11) above it, not the walled-in (9, 9) below it.
    r = send(a, centre(M, 9, 10), planner_id="GridBased")
    assert r.status == 4, r.result.error_msg
    assert_valid_path(M, r.result.path, START, (9, 11))
    # expected_planner_frequency 20 Hz: a plan slower than 50 ms is warned about; this one is
    # fast, so no warning.
    assert not any("missed its desired rate" in line for line in node.lines)


def test_each_pose_faces_along_the_path_and_the_last_takes_the_goal_or_final_approach_yaw(peer, start_node):
    for args, final_approach in (((), False), (("--ros-args", "-p", "use_final_approach_orientation:=true"), True)):
        node = start_node(*args)
        a = ActionPeer(peer, node)
        r = send(a, centre(M, *GOAL), goal_yaw=2.0)
        poses = r.result.path.poses
        assert len(poses) > 2
        for here, there in zip(poses, poses[1:]):
            dx = there.pose.position.x - here.pose.position.x
            dy = there.pose.position.y - here.pose.position.y
            assert same_angle(yaw_of(here), math.atan2(dy, dx))
        last = yaw_of(poses[-1])
        if final_approach:
            assert same_angle(last, yaw_of(poses[-2])), last
        else:
            assert same_angle(last, 2.0), last
        node.stop()
