"""The node as a late joiner: a latched map and a get_plan client that were there before the node
started reach it at once. The peer's writers heartbeat only every 30 s, so a node that waited for
a writer's periodic HEARTBEAT instead of asking for the data (a preemptive ACKNACK on matching,
discovery's built-in readers included) would get the map only after about 30 s, far past the
10 s bound; so would the first get_plan request, though a retry from a new client (made against
lost replies) gets through sooner."""
import os
import queue
import subprocess
import sys
import threading

import pytest

from conftest import ROOT

PEER = ROOT / "tests" / "ros" / "late_joiner_peer.py"
SLOW_FASTDDS = ROOT / "tests" / "ros" / "fastdds_slow_heartbeat.xml"
SLOW_CYCLONE = '<CycloneDDS><Domain><Internal><HeartbeatInterval max="30s">30s</HeartbeatInterval>' \
               '</Internal></Domain></CycloneDDS>'
BOUND = 10.0


class PeerProcess:
    """late_joiner_peer.py, with its stdout lines in a queue."""

    def __init__(self, vendor, domain, env):
        self.proc = subprocess.Popen([sys.executable, str(PEER), vendor, str(domain), "12", "12"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     cwd=PEER.parent, env=dict(os.environ, **env))
        self.out = queue.Queue()
        threading.Thread(target=lambda: [self.out.put(l.strip()) for l in self.proc.stdout], daemon=True).start()

    def tell(self, command):
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def line(self, timeout):
        try:
            return self.out.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"the peer said nothing for {timeout} s") from None

    def close(self):
        if self.proc.poll() is None:
            self.tell("quit")
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def first_peer(domain):
    peers = []

    def start(vendor, env):
        p = PeerProcess(vendor, domain, env)
        peers.append(p)
        assert p.line(30) == "ready"
        return p

    yield start
    for p in peers:
        p.close()


def map_and_get_plan_reach_a_late_node(peer, start_node):
    node = start_node()
    # One request, sent when the client sees the service: it reaches the node only once the node
    # has matched the request writer and asked for what it missed. (If no answer comes in 4 s, one
    # more from a new client: the node may answer before it has matched the client's reply reader,
    # and that reply is lost.)
    peer.tell(f"call 1.05 1.05 {BOUND} ready 4")
    node.wait_for(r"map 12x12 at 0.1000 m/cell \(144 free cells\)", BOUND)
    first = peer.line(BOUND + 5).split()
    assert first[0] == "answer", "get_plan never answered; the node said:\n" + "\n".join(node.lines)
    # And now a plan, on the latched map: (0, 0) to (10, 10) is 11 cells diagonally.
    peer.tell(f"call 1.05 1.05 {BOUND} ready 4")
    again = peer.line(BOUND + 5).split()
    assert again[0] == "answer" and int(again[2]) == 11, again
    assert node.alive()


def test_a_map_and_a_get_plan_client_on_fast_dds_that_were_first_reach_the_node(first_peer, start_node):
    peer = first_peer("fastdds", {"FASTDDS_DEFAULT_PROFILES_FILE": str(SLOW_FASTDDS)})
    map_and_get_plan_reach_a_late_node(peer, start_node)


def test_a_map_and_a_get_plan_client_on_cyclone_dds_that_were_first_reach_the_node(first_peer, start_node):
    peer = first_peer("cyclone", {"CYCLONEDDS_URI": SLOW_CYCLONE})
    map_and_get_plan_reach_a_late_node(peer, start_node)


def a_goal_right_after_activation_is_planned_on_the_latched_map(vendor, first_peer, peer, start_node):
    """As a Nav2 bring-up starts things: the map is latched before the node starts (a peer of
    `vendor`), the lifecycle manager configures and activates the node, and the first request
    comes right after activation. It is answered with a path on that map (waiting for the map
    within costmap_update_timeout if it were not in yet), on both vendors; Fast DDS also as a
    compute_path_to_pose goal."""
    from lifecycle_msgs.msg import Transition
    from test_lifecycle import LIFECYCLE, Lifecycle

    first = first_peer(vendor, {})
    node = start_node(*LIFECYCLE)
    lc = Lifecycle(peer)
    assert lc.change(Transition.TRANSITION_CONFIGURE)
    assert lc.change(Transition.TRANSITION_ACTIVATE)
    first.tell(f"call 1.05 1.05 {BOUND} ready")
    answer = first.line(BOUND + 5).split()
    assert answer[0] == "answer" and int(answer[2]) == 11, (answer, "\n".join(node.lines))
    if vendor == "fastdds":
        from nav2_msgs.action import ComputePathToPose
        from rclpy.action import ActionClient
        from conftest import pose_stamped
        client = ActionClient(peer.node, ComputePathToPose, "/compute_path_to_pose")
        assert peer.spin_until(client.server_is_ready, 20)
        goal = ComputePathToPose.Goal()
        goal.goal, goal.start, goal.use_start = pose_stamped(1.05, 1.05), pose_stamped(0.05, 0.05), True
        sent = client.send_goal_async(goal)
        assert peer.spin_until(sent.done, 20) and sent.result().accepted
        result = sent.result().get_result_async()
        assert peer.spin_until(result.done, 20)
        assert result.result().status == 4 and len(result.result().result.path.poses) == 11
    assert node.alive()


def test_a_goal_right_after_activation_on_fast_dds_is_planned_on_the_map_latched_before_the_node(
        first_peer, peer, start_node):
    a_goal_right_after_activation_is_planned_on_the_latched_map("fastdds", first_peer, peer, start_node)


def test_a_goal_right_after_activation_on_cyclone_dds_is_planned_on_the_map_latched_before_the_node(
        first_peer, peer, start_node):
    a_goal_right_after_activation_is_planned_on_the_latched_map("cyclone", first_peer, peer, start_node)
