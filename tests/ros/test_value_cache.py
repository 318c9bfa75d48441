"""The goal-value cache in the node: what a compute_path_to_pose goal learned is kept by goal
cell, so that a later request to the same goal from another start (a robot coming back to a
dock) learns from it, says so in planner_status.goal_cached and its log line, and still plans
the shortest path, after the map changed too; with value_cache_bytes 0, or value_cache_goals 1,
only the last goal is kept."""
import pytest

from conftest import LATCHED, RELIABLE, assert_valid_path, grid_msg, shortest
from nav_msgs.msg import OccupancyGrid
from test_node_action import GOAL, POCKET, START, ActionPeer, M
from tql_planner.msg import PlannerStatus

OTHER = (2, 10)  # a second station, across the wall's gap from GOAL


def plan(a, statuses, goal, start):
    """Sends a goal; the result (succeeded, a valid shortest path) and its SUCCEEDED status."""
    n = len(statuses)
    r = a.result(a.send(goal_cell=goal, start_cell=start))
    assert r.status == 4, (r.status, r.result.error_msg)
    cells = assert_valid_path(a.map, r.result.path, start, goal)
    assert len(cells) - 1 == shortest(a.map, start, goal)
    done = lambda: [s for s in statuses[n:] if s.state == PlannerStatus.SUCCEEDED]
    assert a.peer.spin_until(done, 10), "no SUCCEEDED status"
    return done()[-1]


def test_a_goal_asked_again_from_another_start_is_planned_from_its_cached_values(peer, start_node):
    node = start_node()
    a = ActionPeer(peer, node)
    a.map = M
    statuses = peer.collect(PlannerStatus, "/planner_status", RELIABLE)
    st = plan(a, statuses, GOAL, START)
    assert not st.goal_cached
    node.wait_for(r"value cache: goal \(10, 1\) completed for the whole map", 10)
    st = plan(a, statuses, OTHER, GOAL)
    assert not st.goal_cached
    node.wait_for(r"value cache: goal \(2, 10\) completed for the whole map \(.*\); 2 goals cached", 10)
    # Back to the first goal from a start no plan to it came from: from the cache.
    mark = node.mark()
    st = plan(a, statuses, GOAL, OTHER)
    assert st.goal_cached and st.is_replan, st
    node.wait_for(r"the goal's values cached: \d+ cells processed against a fresh A\*'s \d+", 10, since=mark)
    # The map changes (the wall's gap closes at the top, a way opens at the bottom): the cached
    # goal takes the change in and still plans the shortest path on the new map.
    walled = grid_msg(12, 12, [(6, y) for y in range(1, 12)] + POCKET)
    pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    assert peer.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(walled)
    node.wait_for(r"new obstacle cells", 10)
    a.map = walled
    st = plan(a, statuses, OTHER, (10, 5))
    assert st.goal_cached, st


@pytest.mark.parametrize("limit", ["value_cache_bytes:=0", "value_cache_goals:=1"])
def test_with_no_bytes_or_one_goal_for_the_cache_only_the_last_goal_is_kept(peer, start_node, limit):
    node = start_node("--ros-args", "-p", limit)
    a = ActionPeer(peer, node)
    a.map = M
    statuses = peer.collect(PlannerStatus, "/planner_status", RELIABLE)
    plan(a, statuses, GOAL, START)
    node.wait_for(r"value cache: goal \(10, 1\) completed", 10)
    plan(a, statuses, OTHER, GOAL)
    node.wait_for(r"value cache: goal \(2, 10\) completed for the whole map .*; 1 goals cached", 10)
    # The first goal was dropped for the second; the second, asked again, is cached.
    assert not plan(a, statuses, GOAL, OTHER).goal_cached
    node.wait_for(r"value cache: goal \(10, 1\) completed", 10)
    assert plan(a, statuses, GOAL, START).goal_cached
