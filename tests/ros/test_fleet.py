"""One node planning for a fleet (`robot_namespaces`): each robot's compute_path_to_pose,
get_plan and is_path_valid under its namespace, driven by rclpy clients with the generated
types as each robot's navigator would; each robot's start read from TF as
`<namespace>/base_link`; each robot's plan and planner_status on its own topics; a goal one
robot learned is cached for the others."""
from conftest import LATCHED, RELIABLE, assert_valid_path, centre, pose_stamped, shortest
from nav2_msgs.action import ComputePathToPose
from nav2_msgs.srv import IsPathValid
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.action import ActionClient
from tf2_msgs.msg import TFMessage
from tql_planner.msg import PlannerStatus
from test_node_action import GOAL, M, ActionPeer, transform

ROBOTS = {"robot1": (1, 1), "robot2": (2, 10)}  # each robot's cell


class TfLoop:
    """Publishes map -> robotN/base_link for every robot, stamped now, at 10 Hz while the test
    spins, as a fleet's localisers do."""

    def __init__(self, peer):
        self.pub = peer.publisher(TFMessage, "/tf")
        assert peer.spin_until(lambda: self.pub.get_subscription_count() > 0, 10)
        self.peer = peer

    def publish(self):
        ts = [transform(self.peer, "map", f"{ns}/base_link", *centre(M, *cell)) for ns, cell in ROBOTS.items()]
        self.pub.publish(TFMessage(transforms=ts))

    def spin(self, seconds):
        for _ in range(int(seconds * 10)):
            self.publish()
            self.peer.spin_for(0.1)

    def call(self, srv_type, name, request, timeout=20.0):
        """`peer.call` with the transforms kept coming while it waits (a new client's discovery
        can take over a second on a loaded machine, past the node's `transform_tolerance` of
        0.5 s), as a fleet's localisers keep publishing."""
        client = self.peer.node.create_client(srv_type, name)
        for _ in range(int(timeout * 10)):
            if client.service_is_ready():
                break
            self.spin(0.1)
        assert client.service_is_ready(), f"service {name} not available"
        future = client.call_async(request)
        for _ in range(int(timeout * 10)):
            if future.done():
                break
            self.spin(0.1)
        assert future.done(), f"no answer from {name}"
        return future.result()


def send(peer, client, goal_cell, tf):
    g = ComputePathToPose.Goal()
    g.goal = pose_stamped(*centre(M, *goal_cell))
    g.use_start = False
    future = client.send_goal_async(g)
    for _ in range(200):
        if future.done():
            break
        tf.spin(0.1)
    assert future.done(), "goal not answered"
    handle = future.result()
    assert handle.accepted
    return handle


def result(peer, handle, tf):
    future = handle.get_result_async()
    for _ in range(300):
        if future.done():
            return future.result()
        tf.spin(0.1)
    raise AssertionError("no result")


def test_each_robot_is_planned_from_its_own_pose_under_its_namespace_and_shares_the_cache(peer, start_node):
    node = start_node("--ros-args", "-p", "robot_namespaces:=robot1,robot2")
    node.wait_for(r"fleet of 2: /robot1/compute_path_to_pose, /robot2/compute_path_to_pose "
                  r"\(starts from robot1/base_link, robot2/base_link\)", 10)
    first = ActionPeer(peer, node, name="/robot1/compute_path_to_pose")
    second = ActionClient(peer.node, ComputePathToPose, "/robot2/compute_path_to_pose")
    assert peer.spin_until(second.server_is_ready, 20)
    plans = {ns: peer.collect(Path, f"/{ns}/plan", LATCHED) for ns in ROBOTS}
    statuses = {ns: peer.collect(PlannerStatus, f"/{ns}/planner_status", RELIABLE) for ns in ROBOTS}
    tf = TfLoop(peer)
    tf.spin(1.0)
    # Both robots ask at once: neither preempts the other, and each path starts at its robot.
    h1, h2 = send(peer, first.client, GOAL, tf), send(peer, second, GOAL, tf)
    r1, r2 = result(peer, h1, tf), result(peer, h2, tf)
    for r, ns in ((r1, "robot1"), (r2, "robot2")):
        assert r.status == 4, (ns, r.status, r.result.error_msg)
        cells = assert_valid_path(M, r.result.path, ROBOTS[ns], GOAL)
        assert len(cells) - 1 == shortest(M, ROBOTS[ns], GOAL)
    # Each robot's plan on its own topic, and its status on its own planner_status.
    tf.spin(0.5)
    for ns in ROBOTS:
        assert plans[ns], ns
        assert_valid_path(M, plans[ns][-1], ROBOTS[ns], GOAL)
        assert statuses[ns] and statuses[ns][-1].state == PlannerStatus.SUCCEEDED, ns
        assert statuses[ns][-1].message.startswith(f"{ns}/compute_path_to_pose:"), statuses[ns][-1].message
    # Asked again, robot2 learns from the values the fleet has cached for that goal.
    mark = node.mark()
    r = result(peer, send(peer, second, GOAL, tf), tf)
    assert r.status == 4
    assert len(assert_valid_path(M, r.result.path, ROBOTS["robot2"], GOAL)) - 1 == shortest(M, ROBOTS["robot2"], GOAL)
    node.wait_for(r"robot2/compute_path_to_pose: learning from the kept Q-table", 5, since=mark)
    tf.spin(0.3)
    assert statuses["robot2"][-1].goal_cached

    # get_plan with an empty start frame plans from the robot whose service was called.
    tf.publish()
    req = GetPlan.Request()
    req.goal = pose_stamped(*centre(M, *GOAL))
    req.start.header.frame_id = ""
    res = tf.call(GetPlan, "/robot2/get_plan", req)
    assert_valid_path(M, res.plan, ROBOTS["robot2"], GOAL)
    # is_path_valid checks from the pose nearest that robot.
    valid = IsPathValid.Request()
    valid.path = r1.result.path
    tf.publish()
    assert tf.call(IsPathValid, "/robot1/is_path_valid", valid).is_valid
    # A goal on a robot's goal_pose (RViz's "2D Goal Pose" under its namespace) is planned from
    # that robot and published on its plan.
    from geometry_msgs.msg import PoseStamped
    goals = peer.publisher(PoseStamped, "/robot1/goal_pose")
    assert peer.spin_until(lambda: goals.get_subscription_count() > 0, 10)
    n = len(plans["robot1"])
    tf.publish()
    goals.publish(pose_stamped(*centre(M, 1, 5)))
    for _ in range(100):
        if len(plans["robot1"]) > n:
            break
        tf.spin(0.1)
    cells = assert_valid_path(M, plans["robot1"][-1], ROBOTS["robot1"], (1, 5))
    assert len(cells) - 1 == shortest(M, ROBOTS["robot1"], (1, 5))
    assert statuses["robot1"][-1].message.startswith("robot1/goal_pose:"), statuses["robot1"][-1].message
    assert node.alive()


def test_a_robot_without_a_transform_gets_a_tf_error_and_the_others_are_planned(peer, start_node):
    node = start_node("--ros-args", "-p", "robot_namespaces:=robot1,robot3")
    a = ActionPeer(peer, node, name="/robot1/compute_path_to_pose")
    lost = ActionClient(peer.node, ComputePathToPose, "/robot3/compute_path_to_pose")
    assert peer.spin_until(lost.server_is_ready, 20)
    tf = TfLoop(peer)  # robot1 and robot2 only: no robot3/base_link
    tf.spin(1.0)
    r = result(peer, send(peer, lost, GOAL, tf), tf)
    assert r.status == 6 and r.result.error_code == ComputePathToPose.Result.TF_ERROR, r.result.error_msg
    assert "robot3/base_link" in r.result.error_msg
    ok = result(peer, send(peer, a.client, GOAL, tf), tf)
    assert ok.status == 4, ok.result.error_msg
    assert_valid_path(M, ok.result.path, ROBOTS["robot1"], GOAL)


def test_bad_robot_namespaces_stop_the_node_with_a_readable_message(start_node):
    node = start_node("--ros-args", "-p", "robot_namespaces:=robot1,robot1", ready=False)
    node.wait_for(r"robot_namespaces.*'robot1' is given twice", 10)
    assert node.proc.wait(timeout=10) != 0


def test_two_robots_planned_in_parallel_get_the_plans_they_get_one_after_the_other(peer, start_node):
    # Different goals, so that neither request can learn from the other's cached values: each
    # is a cold plan either way, and parallel planning must not change it.
    goals = {"robot1": GOAL, "robot2": (10, 5)}

    def plans(serial):
        node = start_node("--ros-args", "-p", "robot_namespaces:=robot1,robot2")
        first = ActionPeer(peer, node, name="/robot1/compute_path_to_pose")
        clients = {"robot1": first.client,
                   "robot2": ActionClient(peer.node, ComputePathToPose, "/robot2/compute_path_to_pose")}
        assert peer.spin_until(clients["robot2"].server_is_ready, 20)
        tf = TfLoop(peer)
        tf.spin(1.0)
        if serial:
            out = {ns: result(peer, send(peer, clients[ns], goals[ns], tf), tf) for ns in ROBOTS}
        else:
            handles = {ns: send(peer, clients[ns], goals[ns], tf) for ns in ROBOTS}
            out = {ns: result(peer, h, tf) for ns, h in handles.items()}
        node.stop()
        for ns, r in out.items():
            assert r.status == 4, (ns, r.result.error_msg)
        for client in clients.values():
            client.destroy()
        return {ns: [(p.pose.position.x, p.pose.position.y) for p in r.result.path.poses] for ns, r in out.items()}

    parallel, serial = plans(serial=False), plans(serial=True)
    for ns in ROBOTS:
        assert parallel[ns] and parallel[ns] == serial[ns], ns
