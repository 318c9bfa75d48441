"""Replanning with the kept Q-table when obstacles appear, bad input, signals and arguments."""
import math
import signal
import subprocess

from conftest import (LATCHED, NODE_BIN, assert_valid_path, centre, grid_msg, initial_pose,
                      moving_ai_msg, path_cells, pose_stamped, scen_query)

QUERY = 46
PAPER = __import__("pathlib").Path(__file__).resolve().parents[2] / "config" / "paper.yaml"
from cyclone_peer import FAILED, LEARNING, REJECTED, SUCCEEDED, CyclonePeer
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from rcl_interfaces.msg import Log


def matched(peer, pub):
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10), "nobody subscribed"
    return pub


class Session:
    """A node with a map, a start and a status reader."""

    def __init__(self, peer, start_node, domain, m, *args, start=(0.15, 0.15)):
        self.peer, self.map = peer, m
        self.cyclone = CyclonePeer(domain)
        self.status = self.cyclone.status_reader()
        self.node = start_node(*args)
        self.map_pub = matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED))
        self.map_pub.publish(m)
        self.node.wait_for(r"map \d+x\d+ at")
        self.status.wait_matched()
        self.plans = peer.collect(Path, "/plan", LATCHED)
        self.goal_pub = matched(peer, peer.publisher(PoseStamped, "/goal_pose"))
        peer.send(self.node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*start), r"initial pose")
        # The first goal after discovery gets the same care as the start.
        self._first_goal = True

    def goal(self, msg):
        if self._first_goal:
            self._first_goal = False
            self.peer.send(self.node, PoseStamped, "/goal_pose", msg, r"new goal|goal rejected")
        else:
            self.goal_pub.publish(msg)

    def next_status(self, state, after=0):
        return self.status.wait_for(lambda s: s.state == state and self.status.seen.index(s) >= after)

    def close(self):
        self.cyclone.close()


def test_obstacles_on_the_path_are_replanned_with_transfer_in_fewer_episodes_than_a_cold_start(peer, start_node, domain):
    # random-32-32-10 and one of its .scen queries; the core's own test (tests/replan.rs) measures
    # the same comparison over 20 queries.
    # The paper's profile: episode counts are what it compares (under the default profile both
    # runs take one episode; tests/replan.rs compares the work the default profile does instead).
    m = moving_ai_msg("random-32-32-10.map")
    start, goal = scen_query("random-32-32-10.map.scen", QUERY)
    s = Session(peer, start_node, domain, m, "--ros-args", "--params-file", str(PAPER),
                start=centre(m, *start))
    try:
        s.goal(pose_stamped(*centre(m, *goal)))
        first = s.next_status(SUCCEEDED)
        assert s.peer.spin_until(lambda: s.plans, 10)
        old = path_cells(m, s.plans[-1])
        blocked_cell = old[len(old) // 3]
        blocked = moving_ai_msg("random-32-32-10.map")
        blocked.data[blocked_cell[1] * 32 + blocked_cell[0]] = 100
        n_plans, mark = len(s.plans), len(s.status.poll())
        s.map_pub.publish(blocked)
        replanned = s.next_status(SUCCEEDED, after=mark)
        assert "replan after 1 new obstacle cells" in replanned.message, replanned.message
        assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
        cells = assert_valid_path(blocked, s.plans[-1], start, goal)
        assert blocked_cell not in cells
        # The same goal again learns the new map from scratch: that is the cold reference.
        mark, n_plans = len(s.status.poll()), len(s.plans)
        s.goal(pose_stamped(*centre(m, *goal)))
        cold = s.next_status(SUCCEEDED, after=mark)
        assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
        assert replanned.replan_episodes == replanned.episode > 0
        print(f"replan after the obstacle: {replanned.replan_episodes} episodes, cold start: {cold.episode}")
        assert replanned.replan_episodes < cold.episode, (replanned.replan_episodes, cold.episode)
        assert first.episode > 0
        # An unchanged map changes nothing: no new plan, no new status.
        mark, n_plans = len(s.status.poll()), len(s.plans)
        s.map_pub.publish(blocked)
        s.peer.spin_for(1.5)
        assert len(s.plans) == n_plans and len(s.status.poll()) == mark
    finally:
        s.close()


def test_under_the_default_profile_a_map_change_replans_with_the_kept_table_and_says_so(peer, start_node, domain):
    # A wall on the path, then the wall taken away again: each map update under the held goal
    # replans, and planner_status reports it as a replan, optimal on the changed map, beside the
    # fresh A*'s expansions: after the wall and after its removal from the kept Q-table (the
    # values the removal makes too low raised by propagation), neither falling back.
    m = moving_ai_msg("random-32-32-10.map")
    start, goal = scen_query("random-32-32-10.map.scen", QUERY)
    s = Session(peer, start_node, domain, m, start=centre(m, *start))
    try:
        s.goal(pose_stamped(*centre(m, *goal)))
        first = s.next_status(SUCCEEDED)
        assert not first.is_replan and first.astar_expanded > 0
        assert s.peer.spin_until(lambda: s.plans, 10)
        old = path_cells(m, s.plans[-1])
        blocked_cell = old[len(old) // 3]
        blocked = moving_ai_msg("random-32-32-10.map")
        blocked.data[blocked_cell[1] * 32 + blocked_cell[0]] = 100
        for changed, why, afresh in ((blocked, "replan after 1 new obstacle cells", False),
                                     (m, "replan after 1 changed cells", False)):
            n_plans, mark = len(s.plans), len(s.status.poll())
            s.map_pub.publish(changed)
            st = s.next_status(SUCCEEDED, after=mark)
            assert why in st.message, st.message
            assert st.is_replan and st.fell_back == afresh and st.converged, st.message
            assert st.astar_expanded > 0, st.message
            if not afresh:
                assert "a fresh A*" in st.message and "kept cells reused" in st.message, st.message
                assert "against a fresh plan's estimate" in st.message, st.message
            else:
                assert "planned afresh" in st.message, st.message
            assert abs(st.path_cost - st.optimal_cost) <= 1e-6 * st.optimal_cost, st.message
            assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
            assert_valid_path(changed, s.plans[-1], start, goal)
    finally:
        s.close()


def test_bad_input_is_rejected_with_a_status_and_a_rosout_warning_and_the_node_keeps_its_state(peer, start_node, domain):
    m = grid_msg(12, 12, [(6, 6)])
    logs = peer.collect(Log, "/rosout")
    s = Session(peer, start_node, domain, m)
    try:
        cases = [
            (pose_stamped(math.nan, 0.5), "not finite"),
            (pose_stamped(0.5, math.inf), "not finite"),
            (pose_stamped(5.0, 5.0), "outside the map"),
            (pose_stamped(0.65, 0.65), "in an obstacle"),
            (pose_stamped(0.5, 0.5, frame="nowhere"), "cannot transform"),
        ]
        for msg, why in cases:
            mark = len(s.status.poll())
            s.goal(msg)
            st = s.next_status(REJECTED, after=mark)
            assert why in st.message, (why, st.message)
        bad = grid_msg(12, 12)
        bad.data = [0] * 100  # not width*height values
        mark = len(s.status.poll())
        s.map_pub.publish(bad)
        assert "data holds 100 values" in s.next_status(REJECTED, after=mark).message
        zero = grid_msg(12, 12)
        zero.info.resolution = 0.0
        mark = len(s.status.poll())
        s.map_pub.publish(zero)
        assert "resolution" in s.next_status(REJECTED, after=mark).message
        for value in (101, -5):  # OccupancyGrid values are -1 or 0..=100
            odd = grid_msg(12, 12)
            odd.data[5] = value
            mark = len(s.status.poll())
            s.map_pub.publish(odd)
            assert f"holds {value}" in s.next_status(REJECTED, after=mark).message
        assert s.node.alive()
        # The last good map is still in force: a goal next to its obstacle plans around it.
        mark = len(s.status.poll())
        s.goal(pose_stamped(1.05, 1.05))
        s.next_status(SUCCEEDED, after=mark)
        assert s.peer.spin_until(lambda: s.plans, 10)
        assert_valid_path(m, s.plans[-1], (1, 1), (10, 10))
        # /rosout is volatile: the first rejections may go out before the log reader has matched
        # the node's writer (discovery takes longer with the action's endpoints), so reject one more.
        for _ in range(5):
            s.goal(pose_stamped(math.nan, 0.5))
            if s.peer.spin_until(lambda: any(l.level == 30 and "not finite" in l.msg for l in logs), 2):
                break
        assert any(l.level == 30 and "not finite" in l.msg for l in logs)
    finally:
        s.close()


def test_an_unreachable_goal_fails_clearly(peer, start_node, domain):
    walled = [(x, 8) for x in range(12)]
    m = grid_msg(12, 12, walled)
    s = Session(peer, start_node, domain, m)
    try:
        s.goal(pose_stamped(0.55, 1.05))
        st = s.next_status(FAILED)
        assert "cannot be reached" in st.message
        assert s.node.alive()
    finally:
        s.close()


def test_sigint_and_sigterm_stop_the_node_cleanly_and_peers_see_it_leave(peer, start_node):
    node = start_node()
    assert peer.spin_until(lambda: peer.node.count_publishers("/plan") == 1, 10)
    assert node.stop(signal.SIGINT) == 0
    node.wait_for("shutting down")
    # Its endpoints leave the graph at once, not when its participant lease runs out (~50 s).
    assert peer.spin_until(lambda: peer.node.count_publishers("/plan") == 0, 5)
    again = start_node()
    assert again.stop(signal.SIGTERM) == 0


def run_node(args, env=None):
    import os
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run([str(NODE_BIN), *args], capture_output=True, text=True, timeout=30, env=e)


def test_bad_arguments_and_parameters_stop_the_node_with_a_message():
    r = run_node(["--bogus"])
    assert r.returncode == 2 and "unexpected argument '--bogus'" in r.stderr
    r = run_node(["--ros-args", "--enclave", "x"])
    assert r.returncode == 2 and "unknown ROS argument" in r.stderr
    r = run_node(["--ros-args", "-p", "gamma:=2.0"])
    assert r.returncode == 1 and "gamma" in r.stderr
    r = run_node(["--ros-args", "--params-file", "/nonexistent.yaml"])
    assert r.returncode == 1 and "nonexistent.yaml" in r.stderr
    r = run_node([], env={"ROS_DOMAIN_ID": "abc"})
    assert r.returncode == 2 and "ROS_DOMAIN_ID" in r.stderr


def test_a_map_of_another_size_starts_learning_afresh(peer, start_node, domain):
    m = grid_msg(12, 12)
    s = Session(peer, start_node, domain, m)
    try:
        s.goal(pose_stamped(1.05, 0.15))
        s.next_status(SUCCEEDED)
        assert s.peer.spin_until(lambda: s.plans, 10)
        bigger = grid_msg(14, 14, [(5, y) for y in range(6)])
        n_plans, mark = len(s.plans), len(s.status.poll())
        s.map_pub.publish(bigger)
        s.next_status(LEARNING, after=mark)
        done = s.next_status(SUCCEEDED, after=mark)
        assert done.replan_episodes == 0 and "plan:" in done.message, done.message
        assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
        assert_valid_path(bigger, s.plans[-1], (1, 1), (10, 1))
        s.node.wait_for(r"map 14x14")
    finally:
        s.close()
