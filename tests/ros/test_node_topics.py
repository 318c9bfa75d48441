"""Maps and goals in, plans, markers and status out, against rclpy over Fast DDS."""
from conftest import (LATCHED, assert_valid_path, cell_of, grid_msg, initial_pose, pose_stamped,
                      shortest)
from cyclone_peer import LEARNING, SUCCEEDED, CyclonePeer
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from visualization_msgs.msg import MarkerArray

# 12x12 at 0.1 m with a wall at x = 6 for y = 0..7: the way from the left to the right goes over it.
# With the default parameters (seed 1) tql_rwkt settles on a shortest path here (23 moves), as
# `tql_planner plan` does on the same map; with a wall one cell higher it settles on 29 against 25,
# which the convergence tests and the closing note report.
WALL = [(6, y) for y in range(8)]
START = (0.15, 0.15)   # cell (1, 1)
GOAL = (1.05, 0.15)    # cell (10, 1)


def publish_when_matched(peer, pub, msg):
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10), "nobody subscribed"
    pub.publish(msg)


def plan_once(peer, node, map_msg):
    """Start from initialpose, goal on goal_pose; returns the received plan."""
    plans = peer.collect(Path, "/plan", LATCHED)
    peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*START), r"initial pose")
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(*GOAL), r"new goal|goal rejected")
    assert peer.spin_until(lambda: plans, 20), "no plan received"
    return plans[-1]


def test_a_late_joining_node_gets_the_latched_map_and_plans_the_shortest_path(peer, start_node):
    m = grid_msg(12, 12, WALL)
    map_pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    map_pub.publish(m)
    peer.spin_for(0.5)
    node = start_node()  # joins after the map was published: only transient-local delivers it
    node.wait_for(r"map 12x12", 10)
    plan = plan_once(peer, node, m)
    start, goal = cell_of(m, *START), cell_of(m, *GOAL)
    cells = assert_valid_path(m, plan, start, goal)
    # 16 octile moves (23 when 4-connected).
    assert len(cells) - 1 == shortest(m, start, goal) == 16


def test_a_map_published_after_the_node_started_is_used(peer, start_node):
    node = start_node()
    m = grid_msg(12, 12, WALL)
    publish_when_matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED), m)
    node.wait_for(r"map 12x12", 10)
    plan = plan_once(peer, node, m)
    assert_valid_path(m, plan, cell_of(m, *START), cell_of(m, *GOAL))


def test_markers_and_status_describe_the_learning(peer, start_node, domain):
    cyclone = CyclonePeer(domain)
    try:
        status = cyclone.status_reader()
        node = start_node("--ros-args", "-p", "max_marker_cells:=40", "-p", "max_marker_arrows:=25",
                          "-p", "status_every_episodes:=5")
        m = grid_msg(12, 12, WALL)
        publish_when_matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED), m)
        node.wait_for(r"map 12x12", 10)
        status.wait_matched()
        markers = peer.collect(MarkerArray, "/q_value_markers", LATCHED)
        plan = plan_once(peer, node, m)
        assert peer.spin_until(lambda: markers, 10), "no markers"
        heat, policy = markers[-1].markers
        assert (heat.ns, heat.type, policy.ns, policy.type) == ("q_values", 6, "policy", 5)
        assert 0 < len(heat.points) <= 40 and len(heat.colors) == len(heat.points)
        assert 0 < len(policy.points) <= 2 * 25
        learning = status.wait_for(lambda s: s.state == LEARNING and s.episode > 0)
        assert learning.method == "tql_rwkt"
        done = status.wait_for(lambda s: s.state == SUCCEEDED)
        start, goal = cell_of(m, *START), cell_of(m, *GOAL)
        assert done.path_length == len(plan.poses) - 1
        assert done.optimal_cost > 0 and abs(done.path_cost - done.optimal_cost) < 1e-6
        assert done.optimal_length == shortest(m, start, goal)
        assert done.converged and done.episode >= 1
    finally:
        cyclone.close()


def test_use_sim_time_stamps_with_the_clock_topic(peer, start_node):
    from rosgraph_msgs.msg import Clock
    node = start_node("--ros-args", "-p", "use_sim_time:=true")
    clock = peer.publisher(Clock, "/clock")
    assert peer.spin_until(lambda: clock.get_subscription_count() > 0, 10)
    tick = Clock()
    tick.clock.sec, tick.clock.nanosec = 1234, 500
    for _ in range(5):
        clock.publish(tick)
        peer.spin_for(0.1)
    m = grid_msg(12, 12, WALL)
    publish_when_matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED), m)
    node.wait_for(r"map 12x12", 10)
    plan = plan_once(peer, node, m)
    assert (plan.header.stamp.sec, plan.header.stamp.nanosec) == (1234, 500)
    assert all(p.header.stamp.sec == 1234 for p in plan.poses)


def test_a_new_goal_preempts_learning_in_progress(peer, start_node):
    # Learning that never converges and runs for its 5 s budget, so the first goal is still being
    # learned when the second arrives.
    node = start_node("--ros-args", "-p", "method:=q_boltzmann", "-p", "max_episodes:=10000000",
                      "-p", "convergence:=stable_path", "-p", "value_prior:=zero",
                      "-p", "convergence_episodes:=1000000", "-p", "time_budget_s:=5.0")
    m = grid_msg(12, 12, WALL)
    publish_when_matched(peer, peer.publisher(OccupancyGrid, "/map", LATCHED), m)
    node.wait_for(r"map 12x12", 10)
    plans = peer.collect(Path, "/plan", LATCHED)
    peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*START), r"initial pose")
    goals = peer.publisher(PoseStamped, "/goal_pose")
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(0.15, 1.05), r"new goal", pub=goals)
    peer.spin_for(0.5)
    mark = node.mark()
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(*GOAL), r"new goal", pub=goals)
    node.wait_for(r"plan: ", 15, since=mark)
    assert peer.spin_until(lambda: plans, 10)
    peer.spin_for(1.0)
    assert len(plans) == 1, "the preempted goal's plan was published"
    assert_valid_path(m, plans[0], cell_of(m, *START), cell_of(m, *GOAL))
    assert len([l for l in node.lines if "plan: " in l]) == 1, list(node.lines)
