"""The node driven by Nav2's own Python client, `nav2_simple_commander.robot_navigator.BasicNavigator`
(Kilted, vendored unchanged in tests/ros/vendor), brought up as a Nav2 user brings up the
planner: a map server latching the map before the node starts, the node as `planner_server` with
`lifecycle:=true` and Nav2's parameter file, a lifecycle manager (launch_scripts/lifecycle_manager.py,
autostart, as nav2_lifecycle_manager) configuring and activating it, then the user's script:
`waitUntilNav2Active(...)` and at once `getPath`, `getPathThroughPoses`, the error codes
BasicNavigator reports and `is_path_valid`.

Kilted's `waitUntilNav2Active(navigator='bt_navigator', localizer='amcl')` waits for
`<localizer>/get_state` to say active unless the localizer is 'robot_localization' (which it
takes for a node without a lifecycle), for an `amcl_pose` only when the localizer is 'amcl', and
then for `<navigator>/get_state` to say active. Only the planner is up here (no amcl, no
bt_navigator), so the user's call is `waitUntilNav2Active(navigator='planner_server',
localizer='robot_localization')`: it waits for planner_server alone. (Each of its get_state polls
is followed by a 2 s sleep, the last one too, so it returns 2 s or more after the node is
active.)

Kilted's BasicNavigator has no `isPathValid` (no release has one): the validity check is the
`is_path_valid` service (nav2_msgs/srv/IsPathValid) called from the navigator's own node, as a
user's script would call it.

The figure for the first request after activation over 20 fresh bring-ups is
tests/tools/basic_navigator_first.py."""
import contextlib
import math
import os
import subprocess
import sys
import threading
import time

import pytest

from conftest import ROOT, centre, grid_msg, pose_stamped
from test_lifecycle import Manager

NAV2_PARAMS_FILE = ROOT / "config" / "nav2" / "nav2_params.yaml"
PLANNER_SERVER = ("--ros-args", "-r", "__node:=planner_server", "-p", "lifecycle:=true",
                  "--params-file", str(NAV2_PARAMS_FILE))
WAIT = dict(navigator="planner_server", localizer="robot_localization")
CALL_TIMEOUT = 30.0  # BasicNavigator's calls spin without a timeout; a test must not hang


def world():
    """A 4 x 3 m map at 0.1 m (40 x 30 cells) whose origin is not (0, 0): a thin wall at column 20
    (rows 0..21, a gap above), a solid 14 x 14 block (columns 2..15, rows 12..25) and a closed
    room (a ring at columns 25..38, rows 6..19, free inside). The block's middle and the room's
    middle are 0.7 m or more from any free cell outside them, more than GridBased.tolerance
    (0.5 m) in Nav2's parameter file, so no tolerance rescues a goal there."""
    wall = [(20, y) for y in range(22)]
    block = [(x, y) for x in range(2, 16) for y in range(12, 26)]
    ring = [(x, y) for x in range(25, 39) for y in range(6, 20) if x in (25, 38) or y in (6, 19)]
    return grid_msg(40, 30, wall + block + ring, origin=(-2.0, -1.5))


M = world()
START, GOAL = (2, 2), (37, 2)  # either side of the thin wall
IN_BLOCK, IN_ROOM, IN_WALL = (9, 19), (31, 12), (20, 5)


def xy(cell):
    return centre(M, *cell)


def map_yaml(tmp_dir, msg=M):
    """The map as a map_server YAML + PGM, the files Nav2's map_server loads."""
    if str(ROOT / "launch_scripts") not in sys.path:
        sys.path.append(str(ROOT / "launch_scripts"))
    from ros_common import grid_of, save_map_yaml
    stem = os.path.join(str(tmp_dir), "basic_navigator_map")
    save_map_yaml(grid_of(msg), stem)
    return stem + ".yaml"


class MapServer:
    """launch_scripts/map_server.py: loads the YAML and latches the map on /map."""

    def __init__(self, domain, yaml_path):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        self.proc = subprocess.Popen([sys.executable, str(ROOT / "launch_scripts" / "map_server.py"), yaml_path],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, env=env)
        self.published = threading.Event()
        self.lines = []

        def read():
            for line in self.proc.stderr:
                self.lines.append(line.rstrip())
                if "published" in line:
                    self.published.set()
        threading.Thread(target=read, daemon=True).start()
        if not self.published.wait(30):
            self.stop()
            raise AssertionError("map_server.py did not publish the map:\n" + "\n".join(self.lines))

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(2)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@contextlib.contextmanager
def basic_navigator(domain, debug=False):
    """A BasicNavigator on rclpy's default context (it takes no context of its own) in `domain`,
    destroyed and the context shut down afterwards; `debug`: its debug log too (each get_state
    poll of waitUntilNav2Active)."""
    import rclpy
    from nav2_simple_commander.robot_navigator import BasicNavigator
    rclpy.init(domain_id=domain)
    nav = BasicNavigator()
    if debug:
        nav.get_logger().set_level(rclpy.logging.LoggingSeverity.DEBUG)
    try:
        yield nav
    finally:
        nav.destroy_node()
        rclpy.try_shutdown()


def within(seconds, fn, *args, **kwargs):
    """fn(*args, **kwargs) on a thread; its result, or an AssertionError after `seconds`
    (BasicNavigator spins until its futures complete, with no timeout)."""
    box = {}

    def run():
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as e:  # noqa: B902 - handed to the caller
            box["error"] = e
    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        raise AssertionError(f"{getattr(fn, '__name__', fn)} did not return within {seconds} s")
    if "error" in box:
        raise box["error"]
    return box["value"]


LOST_AFTER = 5.0  # a get_state answer takes milliseconds


def wait_until_nav2_active(nav, timeout, **wait):
    """nav.waitUntilNav2Active(**wait) on a thread, watched: returns how many of its get_state
    requests went unanswered for LOST_AFTER seconds and were cancelled, so that its loop asked
    again; an AssertionError if it had not returned after `timeout`.

    Why the watch: Kilted's _waitForNodeToActivate spins on a get_state future forever (no
    timeout), so a lost reply would hang the suite instead of failing it. Replies used to be
    lost: ros2-client 0.12's Server::send_response wrote the reply without waiting for the
    requester's reply reader to be matched, and 6 of 72 fresh bring-ups lost BasicNavigator's
    first get_state reply (tests/tools/basic_navigator_first.py). The node now waits for that
    match (vendor/ros2-client/PATCHED.md), and the tests require that nothing was lost."""
    from lifecycle_msgs.srv import GetState
    box = {}

    def run():
        try:
            box["value"] = nav.waitUntilNav2Active(**wait)
        except BaseException as e:  # noqa: B902 - handed to the caller
            box["error"] = e
    # A timer wakes the navigator's executor every 0.2 s: a cancelled future alone does not end
    # the wait it blocks in.
    tick = nav.create_timer(0.2, lambda: None)
    t = threading.Thread(target=run, daemon=True)
    t.start()
    first_seen, lost = {}, 0
    deadline = time.monotonic() + timeout
    while t.is_alive() and time.monotonic() < deadline:
        t.join(0.25)
        now = time.monotonic()
        for client in list(nav.clients):
            if client.srv_type is not GetState:
                continue
            with client._lock:
                pending = list(client._pending_requests.values())
            for future in pending:
                if now - first_seen.setdefault(id(future), (now, future))[0] > LOST_AFTER and not future.done():
                    future.cancel()
                    lost += 1
    if not t.is_alive():
        nav.destroy_timer(tick)
    if t.is_alive():
        raise AssertionError(f"waitUntilNav2Active did not return within {timeout} s "
                             f"({lost} get_state requests cancelled as lost)")
    if "error" in box:
        raise box["error"]
    return lost


class Nav2:
    """One bring-up's parts: the node, the lifecycle manager, the navigator, how long
    waitUntilNav2Active took and how many of its get_state replies were lost."""

    def __init__(self, node, manager, nav, wait_s, get_state_lost):
        self.node, self.manager, self.nav = node, manager, nav
        self.wait_s, self.get_state_lost = wait_s, get_state_lost


@contextlib.contextmanager
def bring_up(domain, start_node_fn, node_args=PLANNER_SERVER, wait=WAIT, wait_timeout=60.0, debug=False):
    """The node started (`start_node_fn(*node_args)`) while the map is latched (the map server is
    the caller's, started first), the lifecycle manager started beside it, and a BasicNavigator
    waiting with `waitUntilNav2Active(**wait)` (watched: see wait_until_nav2_active). Yields a
    Nav2 right after that returns."""
    with basic_navigator(domain, debug) as nav:
        t0 = time.monotonic()
        node = start_node_fn(*node_args)
        manager = Manager(domain, "planner_server")
        try:
            try:
                lost = wait_until_nav2_active(nav, wait_timeout, **wait)
            except AssertionError as e:
                raise AssertionError(f"{e}\nthe lifecycle manager said:\n{manager.said()}\nthe node said:\n"
                                     + "\n".join(list(node.lines)[-25:])) from None
            yield Nav2(node, manager, nav, time.monotonic() - t0, lost)
        finally:
            manager.stop()


@pytest.fixture
def nav2(domain, start_node, tmp_path):
    """A Nav2-style bring-up (see bring_up), yielded right after waitUntilNav2Active returned."""
    server = MapServer(domain, map_yaml(tmp_path))
    try:
        with bring_up(domain, lambda *a: start_node(*a, ready=False)) as up:
            assert up.get_state_lost == 0, (f"the node lost {up.get_state_lost} get_state replies to "
                                            "BasicNavigator's waitUntilNav2Active (see wait_until_nav2_active)")
            yield up
    finally:
        server.stop()


def assert_path_from_to(path, start_xy, goal_xy, within_m=1e-6):
    """A non-empty path in the map frame whose every pose is in the map frame, from start_xy to
    goal_xy (each end within `within_m`), each pose on a free cell of M."""
    from conftest import cell_of
    assert path is not None and len(path.poses) >= 2
    assert path.header.frame_id == "map"
    assert all(p.header.frame_id == "map" for p in path.poses)
    first, last = path.poses[0].pose.position, path.poses[-1].pose.position
    assert math.dist((first.x, first.y), start_xy) <= within_m, (first, start_xy)
    assert math.dist((last.x, last.y), goal_xy) <= within_m, (last, goal_xy)
    for p in path.poses:
        cx, cy = cell_of(M, p.pose.position.x, p.pose.position.y)
        assert 0 <= cx < M.info.width and 0 <= cy < M.info.height
        assert M.data[cy * M.info.width + cx] < 65, f"pose at cell {(cx, cy)} is on an obstacle"


def get_path(nav, start_cell, goal_xy, planner_id="", timeout=CALL_TIMEOUT):
    """BasicNavigator.getPath with use_start=True (no robot, so no TF pose to start from)."""
    return within(timeout, nav.getPath, pose_stamped(*xy(start_cell)), pose_stamped(*goal_xy),
                  planner_id=planner_id, use_start=True)


def test_bring_up_then_getpath_right_after_wait_until_nav2_active_returns_a_path_on_the_latched_map(nav2):
    """The first request of a user's script, BasicNavigator.getPath issued the moment
    waitUntilNav2Active returns, is answered SUCCEEDED with a path on the map latched before the
    node started: the node was bonded by the lifecycle manager and active, the path runs from the
    start's to the goal's cell centre around the thin wall in the map frame on free cells, and
    BasicNavigator reports no error. A second getPath (the cached goal) agrees."""
    from action_msgs.msg import GoalStatus
    from conftest import assert_valid_path
    from nav2_simple_commander.robot_navigator import TaskResult
    nav = nav2.nav
    path = get_path(nav, START, xy(GOAL))
    assert path is not None, (nav.getTaskError(), "\n".join(nav2.node.lines))
    assert nav.status == GoalStatus.STATUS_SUCCEEDED and nav.getResult() == TaskResult.SUCCEEDED
    assert nav.getTaskError() == (0, "")
    assert_path_from_to(path, xy(START), xy(GOAL))
    cells = assert_valid_path(M, path, START, GOAL)  # contiguous, one pose per cell centre
    assert any(y >= 22 for _, y in cells), "the path went through the wall"
    assert nav2.manager.wait_for(r"server planner_server connected with bond", 1), nav2.manager.said()
    nav2.node.wait_for(r"map 40x30", 1)
    again = get_path(nav, START, xy(GOAL))
    assert again is not None and [p.pose.position for p in again.poses] == [p.pose.position for p in path.poses]
    assert nav2.node.alive()


def test_getpath_through_poses_visits_each_via_point_in_order(nav2):
    """BasicNavigator.getPathThroughPoses (ComputePathThroughPoses; the goals it sends are in the
    map frame) right after activation: one path from the start through each via point, in order,
    to the last, on free cells in the map frame."""
    from conftest import assert_valid_path, path_cells
    nav = nav2.nav
    via = [(10, 5), (22, 27), GOAL]
    path = within(CALL_TIMEOUT, nav.getPathThroughPoses, pose_stamped(*xy(START)),
                  [pose_stamped(*xy(c)) for c in via], use_start=True)
    assert path is not None, nav.getTaskError()
    assert nav.getTaskError() == (0, "")
    assert_path_from_to(path, xy(START), xy(GOAL))
    cells = assert_valid_path(M, path, START, GOAL)
    at = [cells.index(c) for c in via]
    assert at == sorted(at), (at, via)
    assert path_cells(M, path) == cells


def test_the_error_codes_basic_navigator_reports_for_goals_it_cannot_have(nav2):
    """Each failing getPath returns None, leaves the goal ABORTED (TaskResult.FAILED) and reports
    Nav2's ComputePathToPose error code with a message through getTaskError(): a goal inside the
    solid block (no free cell within the 0.5 m tolerance) GOAL_OCCUPIED, a goal in the closed room
    NO_VALID_PATH, a goal off the map GOAL_OUTSIDE_MAP, a start in the block START_OCCUPIED, a
    planner other than the parameter file's GridBased INVALID_PLANNER; and for
    getPathThroughPoses an empty list of poses NO_VIAPOINTS_GIVEN and a via point in the room
    NO_VALID_PATH. After all of them a good goal is planned again."""
    from action_msgs.msg import GoalStatus
    from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
    from nav2_simple_commander.robot_navigator import TaskResult
    R, T = ComputePathToPose.Result, ComputePathThroughPoses.Result
    nav = nav2.nav
    cases = [
        (dict(start_cell=START, goal_xy=xy(IN_BLOCK)), R.GOAL_OCCUPIED),
        (dict(start_cell=START, goal_xy=xy(IN_ROOM)), R.NO_VALID_PATH),
        (dict(start_cell=START, goal_xy=(10.0, 10.0)), R.GOAL_OUTSIDE_MAP),
        (dict(start_cell=IN_BLOCK, goal_xy=xy(GOAL)), R.START_OCCUPIED),
        (dict(start_cell=START, goal_xy=xy(GOAL), planner_id="NavFn"), R.INVALID_PLANNER),
    ]
    for kwargs, code in cases:
        path = get_path(nav, **kwargs)
        err, msg = nav.getTaskError()
        assert path is None and err == code and msg, (kwargs, err, msg)
        assert nav.status == GoalStatus.STATUS_ABORTED and nav.getResult() == TaskResult.FAILED, kwargs
    for goals, code in (([], T.NO_VIAPOINTS_GIVEN), ([xy((10, 5)), xy(IN_ROOM)], T.NO_VALID_PATH)):
        path = within(CALL_TIMEOUT, nav.getPathThroughPoses, pose_stamped(*xy(START)),
                      [pose_stamped(*g) for g in goals], use_start=True)
        err, msg = nav.getTaskError()
        assert path is None and err == code and msg, (goals, err, msg)
        assert nav.status == GoalStatus.STATUS_ABORTED
    # A goal in the thin wall is within the tolerance of free cells reachable from the start:
    # planned to the nearest of them, as NavFn does.
    path = get_path(nav, START, xy(IN_WALL))
    assert path is not None, nav.getTaskError()
    end = path.poses[-1].pose.position
    assert 0 < math.dist((end.x, end.y), xy(IN_WALL)) <= 0.5 + 1e-6
    assert_path_from_to(get_path(nav, START, xy(GOAL)), xy(START), xy(GOAL))
    assert nav2.node.alive()


def test_is_path_valid_accepts_the_path_getpath_returned_and_names_the_pose_in_the_wall(nav2):
    """The is_path_valid service, called from the BasicNavigator's node (Kilted's BasicNavigator
    has no isPathValid of its own): the path getPath just returned is valid with no invalid
    poses; a straight path across the thin wall is not, and the one pose on the wall is named."""
    import rclpy
    from nav2_msgs.srv import IsPathValid
    from nav_msgs.msg import Path
    nav = nav2.nav
    path = get_path(nav, START, xy(GOAL))
    assert path is not None, nav.getTaskError()
    client = nav.create_client(IsPathValid, "is_path_valid")

    def is_valid(p):
        assert within(CALL_TIMEOUT, client.wait_for_service, timeout_sec=CALL_TIMEOUT / 2), "no is_path_valid"
        future = client.call_async(IsPathValid.Request(path=p))
        within(CALL_TIMEOUT, rclpy.spin_until_future_complete, nav, future, timeout_sec=CALL_TIMEOUT / 2)
        assert future.done(), "is_path_valid did not answer"
        return future.result()

    r = is_valid(path)
    assert r.is_valid and list(r.invalid_pose_indices) == [], list(r.invalid_pose_indices)
    across = Path()
    across.header.frame_id = "map"
    across.poses = [pose_stamped(*xy((x, 5))) for x in range(16, 25)]
    r = is_valid(across)
    assert not r.is_valid and list(r.invalid_pose_indices) == [20 - 16], list(r.invalid_pose_indices)
    client.destroy()
