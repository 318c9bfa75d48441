"""The node as a managed (lifecycle) node, as Nav2's lifecycle manager drives its servers:
lifecycle_msgs services and transition events read with the PyPI wheel's types, the bond with
bond/msg/Status built from bond_core's definition, and launch_scripts/lifecycle_manager.py (the
rclpy counterpart of nav2_lifecycle_manager) bringing the node up and watching its bond."""
import os
import re
import signal
import subprocess
import sys
import threading
import time

from conftest import LATCHED, ROOT, RELIABLE, centre, pose_stamped
from lifecycle_msgs.msg import State, Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetPlan
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from nav2_msgs.action import ComputePathToPose
from tql_planner.msg import PlannerStatus
from test_node_action import GOAL, M, START

LIFECYCLE = ("--ros-args", "-p", "lifecycle:=true")
U, I, A, F = (State.PRIMARY_STATE_UNCONFIGURED, State.PRIMARY_STATE_INACTIVE,
              State.PRIMARY_STATE_ACTIVE, State.PRIMARY_STATE_FINALIZED)


class Lifecycle:
    """Clients of the node's lifecycle services."""

    def __init__(self, peer, name="/tql_planner"):
        self.peer, self.name = peer, name

    def state(self):
        return self.peer.call(GetState, f"{self.name}/get_state", GetState.Request()).current_state.id

    def change(self, transition_id=0, label=""):
        req = ChangeState.Request()
        req.transition.id, req.transition.label = transition_id, label
        return self.peer.call(ChangeState, f"{self.name}/change_state", req).success

    def transitions(self):
        r = self.peer.call(GetAvailableTransitions, f"{self.name}/get_available_transitions",
                           GetAvailableTransitions.Request())
        return [(d.transition.id, d.transition.label, d.start_state.id, d.goal_state.id)
                for d in r.available_transitions]


def publish_map(peer, node):
    pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(M)
    return pub


def action_goal(peer, client):
    g = ComputePathToPose.Goal()
    g.goal = pose_stamped(*centre(M, *GOAL))
    g.start = pose_stamped(*centre(M, *START))
    g.use_start = True
    future = client.send_goal_async(g)
    assert peer.spin_until(future.done, 20), "goal not answered"
    return future.result()


def test_each_transition_is_taken_only_from_its_state_and_publishes_rcl_lifecycles_events(peer, start_node):
    node = start_node(*LIFECYCLE)
    node.wait_for(r"lifecycle state unconfigured")
    events = peer.collect(TransitionEvent, "/tql_planner/transition_event", RELIABLE)
    lc = Lifecycle(peer)
    assert lc.state() == U
    assert lc.transitions() == [(1, "configure", U, State.TRANSITION_STATE_CONFIGURING),
                                (5, "shutdown", U, State.TRANSITION_STATE_SHUTTINGDOWN)]
    states = peer.call(GetAvailableStates, "/tql_planner/get_available_states",
                       GetAvailableStates.Request()).available_states
    assert [s.id for s in states] == [0, 1, 2, 3, 4, 10, 11, 12, 13, 14, 15]
    # (state, transitions refused there, the transition taken next, the state it leads to)
    walk = [
        (U, [2, 3, 4, 6, 7], 1, I),
        (I, [1, 4, 5, 7], 2, U),
        (U, [2, 3], 1, I),
        (I, [1, 5], 3, A),
        (A, [1, 2, 3, 5, 6], 4, I),
        (I, [4], 3, A),
        (A, [], 7, F),
        (F, [1, 2, 3, 4, 5, 6, 7], None, F),
    ]
    for here, refused, take, there in walk:
        for t in refused:
            assert not lc.change(t), f"transition {t} allowed from state {here}"
            assert lc.state() == here, f"a refused transition {t} changed state {here}"
        if take is not None:
            assert lc.change(take), f"transition {take} refused from state {here}"
        assert lc.state() == there
    assert lc.transitions() == []
    # rcl_lifecycle's two events per transition: the request's, then the callback's success.
    assert peer.spin_until(lambda: len(events) >= 14, 10), len(events)
    first = [(e.transition.id, e.start_state.id, e.goal_state.id) for e in events[:2]]
    assert first == [(1, U, State.TRANSITION_STATE_CONFIGURING),
                     (Transition.TRANSITION_ON_CONFIGURE_SUCCESS, State.TRANSITION_STATE_CONFIGURING, I)]
    assert events[1].transition.label == "transition_success"
    assert [e.goal_state.id for e in events[1::2]] == [I, U, I, A, I, A, F]
    node.wait_for(r"lifecycle: active -> finalized")


def test_shutdown_from_unconfigured_and_inactive_and_a_label_names_the_transition(peer, start_node):
    node = start_node(*LIFECYCLE)
    lc = Lifecycle(peer)
    assert lc.change(label="configure") and lc.state() == I
    assert not lc.change(label="activate_now")
    assert lc.change(label="shutdown") and lc.state() == F
    node.stop()
    node = start_node(*LIFECYCLE)
    assert lc.change(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN) and lc.state() == F


def test_goals_are_served_only_while_active_and_cleanup_drops_the_map(peer, start_node):
    """As nav2_planner's planner_server: the actions and services exist from configure to
    cleanup (a client started first waits for them), reject goals while inactive, serve them
    while active; cleanup drops the map and the servers, and configure takes the held map
    message again."""
    node = start_node(*LIFECYCLE)
    publish_map(peer, node)
    lc = Lifecycle(peer)
    statuses = peer.collect(PlannerStatus, "/planner_status", RELIABLE)
    client = ActionClient(peer.node, ComputePathToPose, "/compute_path_to_pose")
    plans = peer.node.create_client(GetPlan, "/get_plan")
    # UNCONFIGURED: the map is held, not taken; no action server or service yet.
    node.wait_for(r"lifecycle state unconfigured")
    assert not peer.spin_until(lambda: client.server_is_ready() or plans.service_is_ready(), 3)
    assert lc.change(Transition.TRANSITION_CONFIGURE)
    node.wait_for(r"map 12x12")
    assert peer.spin_until(lambda: client.server_is_ready() and plans.service_is_ready(), 20)
    # INACTIVE: the action rejects goals, goal_pose is refused with a status, get_plan is empty.
    assert not action_goal(peer, client).accepted
    node.wait_for(r"goal rejected: the node is inactive")
    goals = peer.publisher(PoseStamped, "/goal_pose")
    assert peer.spin_until(lambda: peer.matched(goals), 10)
    req = GetPlan.Request()
    req.start, req.goal = pose_stamped(*centre(M, *START)), pose_stamped(*centre(M, *GOAL))
    assert peer.call(GetPlan, "/get_plan", req).plan.poses == []
    goals.publish(pose_stamped(*centre(M, *GOAL)))
    assert peer.spin_until(lambda: any(s.state == PlannerStatus.REJECTED and "inactive" in s.message
                                       for s in statuses), 10), [s.message for s in statuses]
    # ACTIVE: served.
    assert lc.change(Transition.TRANSITION_ACTIVATE)
    handle = action_goal(peer, client)
    assert handle.accepted
    result = handle.get_result_async()
    assert peer.spin_until(result.done, 30)
    assert result.result().status == 4 and len(result.result().result.path.poses) > 0
    assert len(peer.call(GetPlan, "/get_plan", req).plan.poses) > 0
    # Deactivate, cleanup: the map and the servers go; configure brings both back.
    assert lc.change(Transition.TRANSITION_DEACTIVATE)
    assert not action_goal(peer, client).accepted
    assert lc.change(Transition.TRANSITION_CLEANUP)
    assert peer.spin_until(lambda: not client.server_is_ready() and not plans.service_is_ready(), 20)
    mark = node.mark()
    assert lc.change(Transition.TRANSITION_CONFIGURE)
    node.wait_for(r"map 12x12", 10, since=mark)
    assert peer.spin_until(lambda: client.server_is_ready() and plans.service_is_ready(), 20)
    assert lc.change(Transition.TRANSITION_ACTIVATE)
    handle = action_goal(peer, client)
    assert handle.accepted
    assert node.alive()


class Manager:
    """launch_scripts/lifecycle_manager.py as a process, its stdout collected."""

    def __init__(self, domain, *args):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        self.proc = subprocess.Popen(
            [sys.executable, str(ROOT / "launch_scripts" / "lifecycle_manager.py"), *args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        self.lines = []
        self.cv = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            with self.cv:
                self.lines.append((time.monotonic(), line.rstrip()))
                self.cv.notify_all()

    def wait_for(self, pattern, timeout):
        """The (time, line) of the first line matching `pattern`, or None after `timeout`."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self.cv:
            while True:
                for t, line in self.lines:
                    if rx.search(line):
                        return t, line
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cv.wait(min(left, 0.2))

    def said(self):
        with self.cv:
            return "\n".join(line for _, line in self.lines)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def test_the_lifecycle_manager_brings_the_node_up_keeps_the_bond_and_sees_the_node_die(peer, start_node, domain):
    node = start_node(*LIFECYCLE, "-r", "__node:=planner_server")
    publish_map(peer, node)
    manager = Manager(domain, "planner_server", "--bond-timeout", "4.0")
    try:
        up = manager.wait_for(r"managed nodes are active \(bring-up (\d+) ms\)", 30)
        assert up, manager.said()
        assert "server planner_server connected with bond" in manager.said()
        node.wait_for(r"bond 'planner_server': formed with the lifecycle manager", 10)
        assert Lifecycle(peer, "/planner_server").state() == A
        client = ActionClient(peer.node, ComputePathToPose, "/compute_path_to_pose")
        assert peer.spin_until(client.server_is_ready, 20)
        handle = action_goal(peer, client)
        assert handle.accepted
        # The bond holds for 12 s, three times its timeout: the manager never reports the server
        # down.
        assert manager.wait_for(r"CRITICAL FAILURE", 12) is None, manager.said()
        # Killed without a word, the node is noticed within the bond timeout (plus the manager's
        # 0.2 s check period).
        killed = time.monotonic()
        node.proc.send_signal(signal.SIGKILL)
        node.proc.wait(5)
        down = manager.wait_for(r"CRITICAL FAILURE: SERVER planner_server IS DOWN", 10)
        assert down, manager.said()
        assert 3.5 <= down[0] - killed <= 5.5, down[0] - killed
        assert manager.wait_for(r"managed nodes have been reset", 30), manager.said()
    finally:
        manager.stop()


def test_a_manager_shutting_down_takes_the_node_to_finalized_and_breaks_the_bond(peer, start_node, domain):
    node = start_node(*LIFECYCLE)
    manager = Manager(domain, "tql_planner")
    try:
        assert manager.wait_for(r"managed nodes are active", 30), manager.said()
        mark = node.mark()
        manager.stop()
        assert manager.proc.returncode == 0, manager.said()
        assert "managed nodes have been shut down" in manager.said()
        node.wait_for(r"bond 'tql_planner': broken", 10, since=mark)
        node.wait_for(r"lifecycle: unconfigured -> finalized", 10, since=mark)
        assert Lifecycle(peer).state() == F
    finally:
        manager.stop()
