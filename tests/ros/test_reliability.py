"""Reliability of the node over DDS: bad maps, goals and starts, goal floods and map-update
floods, and faults (a map publisher that goes and comes back, TF that stops, a node killed
mid-learning and restarted). Each case says what the node must do."""
import math
import os
import random
import signal
import time

from conftest import (LATCHED, RELIABLE, ROOT, assert_valid_path, centre, grid_msg, initial_pose,
                      moving_ai_msg, pose_stamped)
from cyclone_peer import FAILED, REJECTED, SUCCEEDED
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from test_node_action import ActionPeer, transform
from test_node_replan_and_faults import Session, matched
from tf2_msgs.msg import TFMessage
from tql_planner.msg import PlannerStatus
from visualization_msgs.msg import MarkerArray

PAPER = ROOT / "config" / "paper.yaml"
TB3 = ROOT / "config" / "maps" / "turtlebot3_world.yaml"
# Free cells of the TurtleBot3 world (metres), for goals.
TB3_FREE = [(-1.575, -0.525), (1.575, -0.525), (-0.525, 1.675), (0.525, -1.625), (-1.975, 0.475)]


def rss_mb(node):
    with open(f"/proc/{node.proc.pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def test_bad_maps_are_refused_by_name_and_the_last_good_map_keeps_serving(peer, start_node, domain):
    m = grid_msg(12, 12, [(6, 6)])
    s = Session(peer, start_node, domain, m, "--ros-args", "-p", "max_map_cells:=200")
    try:
        def bad(change, why):
            msg = grid_msg(12, 12)
            change(msg)
            mark = len(s.status.poll())
            s.map_pub.publish(msg)
            st = s.next_status(REJECTED, after=mark)
            assert why in st.message, (why, st.message)

        def sizes(w, h, n):
            def f(msg):
                msg.info.width, msg.info.height, msg.data = w, h, [0] * n
            return f

        bad(sizes(12, 12, 100), "data holds 100 values")
        bad(sizes(0, 0, 0), "empty")
        bad(sizes(1 << 31, 1 << 31, 4), "more than max_map_cells")  # width x height overflows 32 bits
        bad(sizes(15, 15, 225), "225 cells is more than max_map_cells (200)")
        for r in (0.0, -0.1, math.nan):
            bad(lambda msg, r=r: setattr(msg.info, "resolution", r), "resolution")
        bad(lambda msg: setattr(msg.info.origin.position, "x", math.nan), "origin")
        bad(lambda msg: setattr(msg.info.origin.orientation, "w", math.inf), "origin")
        for value in (101, -5):
            bad(lambda msg, v=value: msg.data.__setitem__(5, v), f"holds {value}")
        bad(lambda msg: setattr(msg.header, "frame_id", "odom"), "is not global_frame")
        assert s.node.alive()
        mark = len(s.status.poll())
        s.goal(pose_stamped(1.05, 1.05))
        s.next_status(SUCCEEDED, after=mark)
        assert s.peer.spin_until(lambda: s.plans, 10)
        assert_valid_path(m, s.plans[-1], (1, 1), (10, 10))  # around (6, 6): the good map
    finally:
        s.close()


def test_bad_goals_and_starts_are_refused_and_odd_but_valid_ones_are_planned(peer, start_node, domain):
    m = grid_msg(12, 12, [(x, 8) for x in range(12)])  # row 8 walls off the top
    s = Session(peer, start_node, domain, m)
    try:
        def rejected(msg, why):
            mark = len(s.status.poll())
            s.goal(msg)
            st = s.next_status(REJECTED, after=mark)
            assert why in st.message, (why, st.message)

        zero = pose_stamped(1.05, 1.05)
        zero.pose.orientation.w = 0.0
        rejected(zero, "zero or non-finite quaternion")
        for x, y in ((math.nan, 0.5), (0.5, -math.inf)):
            rejected(pose_stamped(x, y), "not finite")
        rejected(pose_stamped(0.5, 0.5, frame="nowhere"), "cannot transform")
        rejected(pose_stamped(-0.5, 0.5), "outside the map")
        rejected(pose_stamped(0.55, 0.85), "in an obstacle")
        mark = len(s.status.poll())
        s.goal(pose_stamped(0.55, 1.05))  # beyond the wall
        assert "cannot be reached" in s.next_status(FAILED, after=mark).message
        # A non-normalised quaternion is the rotation it scales: yaw 90 degrees.
        odd = pose_stamped(1.05, 0.15)
        odd.pose.orientation.z = odd.pose.orientation.w = 2.0
        mark, n = len(s.status.poll()), len(s.plans)
        s.goal(odd)
        s.next_status(SUCCEEDED, after=mark)
        assert s.peer.spin_until(lambda: len(s.plans) > n, 10)
        q = s.plans[-1].poses[-1].pose.orientation
        assert abs(math.atan2(2 * q.w * q.z, 1 - 2 * q.z * q.z) - math.pi / 2) < 1e-6
        # Start equal to goal: a path of one pose, at once.
        mark, n = len(s.status.poll()), len(s.plans)
        s.goal(pose_stamped(0.15, 0.15))
        st = s.next_status(SUCCEEDED, after=mark)
        assert st.path_length == 0
        assert s.peer.spin_until(lambda: len(s.plans) > n, 10) and len(s.plans[-1].poses) == 1
        # GetPlan with empty frame ids: the goal in the global frame, the start from the robot
        # (here the initial pose), as for Nav2's planner server.
        req = GetPlan.Request()
        req.goal = pose_stamped(1.05, 0.55, frame="")
        req.start = PoseStamped()  # empty frame, all-zero orientation: not used
        req.start.pose.orientation.w = 0.0
        res = s.peer.call(GetPlan, "/get_plan", req)
        assert_valid_path(m, res.plan, (1, 1), (10, 5))
        nan = GetPlan.Request()
        nan.goal = pose_stamped(math.nan, 0.5)
        assert s.peer.call(GetPlan, "/get_plan", nan).plan.poses == []
        assert s.node.alive()
    finally:
        s.close()


def test_compute_path_to_pose_with_an_empty_goal_frame_plans_in_the_global_frame(peer, start_node):
    node = start_node()
    a = ActionPeer(peer, node)
    r = a.result(a.send(frame=""))
    assert r.status == 4 and r.result.error_code == 0, r.result.error_msg
    zero = a.send()
    assert a.result(zero).status == 4
    h = a.send(goal_cell=(10, 1))
    assert a.result(h).status == 4


def flood(peer, pub, n, rate_hz, rng):
    t0 = time.time()
    for i in range(n):
        pub.publish(pose_stamped(*rng.choice(TB3_FREE)))
        peer.executor.spin_once(timeout_sec=0)
        time.sleep(max(0.0, t0 + (i + 1) / rate_hz - time.time()))


def run_floods(peer, start_node, subscribers):
    # Two malloc arenas: each goal's learning runs on a blocking-pool thread, and glibc gives
    # threads arenas of their own (up to 8 per core) that keep freed pages, so without this the
    # RSS also counts how many pool threads a flood happened to start (one run: +17 MB on the
    # second flood; others +0 to +4 MB). The heap's own growth is what is measured here.
    node = start_node("--ros-args", "--params-file", str(ROOT / "config" / "tql_planner.yaml"),
                      "-p", f"map_yaml:={TB3}", env={"MALLOC_ARENA_MAX": "2"})
    statuses = peer.collect(PlannerStatus, "/planner_status", RELIABLE)
    if subscribers:
        plans = peer.collect(Path, "/plan", LATCHED)
        peer.collect(MarkerArray, "/q_value_markers", LATCHED)
    peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(-1.975, 0.475), "initial pose")
    goals = matched(peer, peer.publisher(PoseStamped, "/goal_pose"))
    rng = random.Random(1)
    levels = [rss_mb(node)]
    for _ in range(2):
        before = len(statuses)
        flood(peer, goals, 1000, 100, rng)
        # Status kept flowing during the flood (a status per goal, at least one per 100).
        assert len(statuses) - before >= 10
        peer.spin_for(7)  # past the writers' periodic history cleaning (6 s)
        levels.append(rss_mb(node))
    # The node stays responsive: get_plan answers right after, and a final goal is the one planned.
    req = GetPlan.Request()
    req.goal = pose_stamped(1.575, -0.525)
    req.start = pose_stamped(-1.575, -0.525)
    assert len(peer.call(GetPlan, "/get_plan", req, timeout=10).plan.poses) == 64
    final = (0.525, -1.625)
    mark = node.mark()
    goals.publish(pose_stamped(*final))
    node.wait_for(r"plan: \d+ moves", 10, since=mark)
    if subscribers:
        assert peer.spin_until(lambda: plans and abs(plans[-1].poses[-1].pose.position.x - final[0]) < 1e-6, 10)
    print(f"node RSS (MB) before, after flood 1, after flood 2 ({'with' if subscribers else 'no'} subscribers):",
          [round(v, 1) for v in levels])
    # Memory levels off: the first flood grows the heap's working set, the second reuses it.
    assert levels[2] - levels[1] < 10, levels
    assert node.alive()


def test_goal_floods_keep_the_node_responsive_and_its_memory_level_without_subscribers(peer, start_node):
    run_floods(peer, start_node, subscribers=False)


def test_goal_floods_keep_the_node_responsive_and_its_memory_level_with_subscribers(peer, start_node):
    run_floods(peer, start_node, subscribers=True)


def test_fifty_map_updates_at_10_hz_while_learning_leave_the_node_on_the_last_map(peer, start_node, domain):
    m = moving_ai_msg("random-32-32-10.map")
    # The paper's profile learns for a while: the updates land in the middle of learning.
    s = Session(peer, start_node, domain, m, "--ros-args", "--params-file", str(PAPER),
                start=centre(m, 1, 1))
    try:
        free = [(x, y) for y in range(32) for x in range(32) if m.data[y * 32 + x] == 0]
        s.goal(pose_stamped(*centre(m, *free[-1])))
        rng = random.Random(3)
        last = m
        for i in range(50):
            upd = grid_msg(32, 32, resolution=m.info.resolution)
            upd.data = list(m.data)
            for x, y in rng.sample(free[40:-40], 3):
                upd.data[y * 32 + x] = 100
            s.map_pub.publish(upd)
            last = upd
            s.peer.spin_for(0.1)
        assert s.node.alive()
        # The last update is the map in force: a get_plan answer avoids its obstacles.
        req = GetPlan.Request()
        req.goal = pose_stamped(*centre(m, *free[-1]))
        req.start = pose_stamped(*centre(m, 1, 1))
        res = s.peer.call(GetPlan, "/get_plan", req, timeout=30)
        if res.plan.poses:
            assert_valid_path(last, res.plan, (1, 1), free[-1])
        else:  # the last obstacles may cut the goal off: then the node says so
            s.node.wait_for("get_plan failed|cannot be reached", 5)
    finally:
        s.close()


def test_a_map_publisher_that_dies_and_returns(peer, start_node, domain):
    m = grid_msg(12, 12)
    s = Session(peer, start_node, domain, m)
    try:
        peer.node.destroy_publisher(s.map_pub)
        peer._keep.remove(s.map_pub)
        peer.spin_for(1.0)
        mark = len(s.status.poll())
        s.goal(pose_stamped(1.05, 1.05))
        s.next_status(SUCCEEDED, after=mark)  # the node kept the map
        assert s.peer.spin_until(lambda: s.plans, 10)
        back = matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED))
        walled = grid_msg(12, 12, [(x, 5) for x in range(11)])
        mark = s.node.mark()
        back.publish(walled)
        s.node.wait_for(r"map 12x12 .*new obstacle cells", 10, since=mark)
        mark = len(s.status.poll())
        s.goal(pose_stamped(0.15, 1.05))
        s.next_status(SUCCEEDED, after=mark)
        # (the new wall first replans the held goal, then this goal is planned)
        def ends_at_goal():
            end = s.plans[-1].poses[-1].pose.position if s.plans else None
            return end is not None and abs(end.x - 0.15) < 1e-6 and abs(end.y - 1.05) < 1e-6
        assert s.peer.spin_until(ends_at_goal, 10)
        assert_valid_path(walled, s.plans[-1], (1, 1), (1, 10))
    finally:
        s.close()


def test_when_tf_stops_the_node_reports_a_tf_error_instead_of_planning_from_a_stale_pose(peer, start_node, domain):
    node = start_node()
    a = ActionPeer(peer, node)
    tf = peer.publisher(TFMessage, "/tf", RELIABLE)
    assert peer.spin_until(lambda: tf.get_subscription_count() > 0, 10)
    for _ in range(10):
        tf.publish(TFMessage(transforms=[transform(peer, "map", "base_link", *centre(grid_msg(12, 12), 1, 1))]))
        peer.spin_for(0.1)
    ok = a.result(a.send(use_start=False))
    assert ok.status == 4, ok.result.error_msg
    peer.spin_for(1.5)  # TF has stopped for longer than transform_tolerance (0.5 s)
    stale = a.result(a.send(use_start=False))
    assert stale.status == 6 and stale.result.error_code == 202, (stale.status, stale.result.error_msg)
    assert "no transform" in stale.result.error_msg or "too old" in stale.result.error_msg


def test_a_node_killed_mid_learning_comes_back_and_serves_the_latched_map_again(peer, start_node, domain):
    args = ("--ros-args", "--params-file", str(PAPER), "-p", f"map_yaml:={TB3}", "-p", "max_episodes:=100000",
            "-p", "time_budget_s:=60.0")
    node = start_node(*args)
    peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(-1.975, 0.475), "initial pose")
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(1.575, -0.525), "new goal")
    time.sleep(1.0)  # learning (the paper's profile needs far more than a second here)
    node.proc.send_signal(signal.SIGKILL)
    node.proc.wait(10)
    again = start_node("--ros-args", "--params-file", str(ROOT / "config" / "tql_planner.yaml"),
                       "-p", f"map_yaml:={TB3}")
    maps = peer.collect(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: maps, 15), "no latched map after the restart"
    assert (maps[-1].info.width, maps[-1].info.height) == (384, 384)
    peer.send(again, PoseWithCovarianceStamped, "/initialpose", initial_pose(-1.975, 0.475), "initial pose")
    peer.send(again, PoseStamped, "/goal_pose", pose_stamped(1.575, -0.525), "new goal")
    again.wait_for(r"plan: \d+ moves", 15)
