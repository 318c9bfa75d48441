"""Parameters through rclpy's parameter services, parameter files, -p, namespaces and remaps."""
from conftest import LATCHED, ROOT, assert_valid_path, cell_of, grid_msg, initial_pose, path_cells, pose_stamped
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters


def get(peer, node_path, *names):
    res = peer.call(GetParameters, f"{node_path}/get_parameters", GetParameters.Request(names=list(names)))
    return res.values


def set_double(peer, node_path, name, value):
    p = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    return peer.call(SetParameters, f"{node_path}/set_parameters", SetParameters.Request(parameters=[p])).results[0]


def set_string(peer, node_path, name, value):
    p = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))
    return peer.call(SetParameters, f"{node_path}/set_parameters", SetParameters.Request(parameters=[p])).results[0]


def test_parameters_are_listed_read_set_and_invalid_values_rejected(peer, start_node):
    start_node()
    names = peer.call(ListParameters, "/tql_planner/list_parameters", ListParameters.Request()).result.names
    for n in ["method", "alpha", "gamma", "r_b", "window", "max_episodes", "connectivity", "robot_radius",
              "global_frame", "robot_base_frame", "transform_tolerance", "map_yaml", "use_sim_time"]:
        assert n in names, n
    # The default profile is undiscounted (config/tql_planner.yaml; the paper's 0.8 is in config/paper.yaml).
    assert get(peer, "/tql_planner", "gamma")[0].double_value == 1.0
    assert set_double(peer, "/tql_planner", "gamma", 0.9).successful
    assert get(peer, "/tql_planner", "gamma")[0].double_value == 0.9
    bad = set_double(peer, "/tql_planner", "gamma", 1.5)
    assert not bad.successful and "gamma" in bad.reason
    bad = set_string(peer, "/tql_planner", "method", "sarsa")
    assert not bad.successful and "sarsa" in bad.reason
    bad = set_double(peer, "/tql_planner", "transform_tolerance", -1.0)
    assert not bad.successful
    assert get(peer, "/tql_planner", "gamma")[0].double_value == 0.9
    assert get(peer, "/tql_planner", "method")[0].string_value == "tql_rwkt"


def test_params_file_then_command_line_overrides(peer, start_node):
    start_node("--ros-args", "--params-file", str(ROOT / "config" / "tql_planner.yaml"),
               "-p", "method:=tql", "-p", "max_episodes:=123")
    v = get(peer, "/tql_planner", "method", "max_episodes", "time_budget_s", "global_frame")
    assert v[0].string_value == "tql"
    assert v[1].integer_value == 123
    assert v[2].double_value == 10.0  # from the file
    assert v[3].string_value == "map"


def test_namespace_node_name_and_remaps_are_honoured(peer, start_node):
    node = start_node("--ros-args", "-r", "__ns:=/robot1", "-r", "__node:=planner", "-r", "map:=/shared_map")
    names = peer.call(ListParameters, "/robot1/planner/list_parameters", ListParameters.Request()).result.names
    assert "method" in names
    m = grid_msg(12, 12)
    pub = peer.publisher(OccupancyGrid, "/shared_map", LATCHED)
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(m)
    node.wait_for(r"map 12x12")
    plans = peer.collect(Path, "/robot1/plan", LATCHED)
    peer.send(node, PoseWithCovarianceStamped, "/robot1/initialpose", initial_pose(0.15, 0.15), r"initial pose")
    peer.send(node, PoseStamped, "/robot1/goal_pose", pose_stamped(1.05, 1.05), r"new goal|goal rejected")
    assert peer.spin_until(lambda: plans, 20)
    assert_valid_path(m, plans[-1], (1, 1), (10, 10))
    assert peer.node.count_subscribers("/map") == 0


def test_a_new_cost_travel_multiplier_rebuilds_the_held_grid(peer, start_node):
    """Setting `cost_travel_multiplier` at run time applies to the map the node holds: the next
    plan goes through a costed strip it went around before (the grid is built again, as for
    the other grid parameters), not only from the next map."""
    m = grid_msg(12, 12)
    strip = {(x, y) for x in range(3, 9) for y in range(0, 5)}
    data = list(m.data)
    for x, y in strip:
        data[y * 12 + x] = 50  # a cost, below the obstacle threshold
    m.data = data
    node = start_node()
    map_pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: map_pub.get_subscription_count() > 0, 10), "nobody subscribed"
    map_pub.publish(m)
    node.wait_for(r"map 12x12", 10)
    start, goal = (0.15, 0.15), (1.05, 0.15)
    plans = peer.collect(Path, "/plan", LATCHED)
    peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*start), r"initial pose")
    goals = peer.publisher(PoseStamped, "/goal_pose")
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(*goal), r"new goal", pub=goals)
    assert peer.spin_until(lambda: plans, 20), "no plan received"
    around = assert_valid_path(m, plans[-1], cell_of(m, *start), cell_of(m, *goal))
    assert not strip & set(around), "the costed strip is crossed under the default multiplier"
    mark = node.mark()
    assert set_double(peer, "/tql_planner", "cost_travel_multiplier", 0.0).successful
    node.wait_for(r"parameter 'cost_travel_multiplier' set", 10, since=mark)
    plans.clear()
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(*goal), r"new goal", pub=goals)
    assert peer.spin_until(lambda: plans, 20), "no plan after the parameter changed"
    through = assert_valid_path(m, plans[-1], cell_of(m, *start), cell_of(m, *goal))
    # Every free cell costs the same now: the straight row, 9 moves, through the strip.
    assert len(through) - 1 == 9 and strip & set(through)
