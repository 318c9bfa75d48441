"""Shared fixtures for the node's tests: the node binary, an rclpy peer (Fast DDS), a Cyclone DDS
peer, small maps and path checks. Every test runs in its own ROS domain."""
import fcntl
import itertools
import math
import os
import pathlib
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque

import pytest
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Vendored Python modules (Nav2's nav2_simple_commander, see vendor/*/SOURCES.md), importable as a
# Nav2 user imports them, from the tests and from the tools in tests/tools that import this file.
VENDOR = ROOT / "tests" / "ros" / "vendor"
if str(VENDOR) not in sys.path:
    sys.path.insert(0, str(VENDOR))
NODE_BIN = ROOT / "target" / "release" / "tql_planner_node"
CLI_BIN = ROOT / "target" / "release" / "tql_planner"
MAPS = ROOT / "config" / "maps"

# Each test its own DDS domain in 20..=231 (ROS 2 domains stop at 232), walked forward from a
# per-run offset so that a run never reuses a domain it just left, and held with a lock file for
# the test's duration: suites running side by side (two checkouts, a stress run beside CI) skip
# the domains another holds instead of meeting its nodes.
_DOMAIN_LOCKS = pathlib.Path(tempfile.gettempdir()) / "tql_planner_dds_domains"
_next_domain = itertools.count((os.getpid() % 40) * 5)


def _take_domain():
    """A domain no other test on this machine holds, and its lock (held until closed)."""
    _DOMAIN_LOCKS.mkdir(exist_ok=True)
    for _ in range(212):
        d = 20 + next(_next_domain) % 212
        lock = open(_DOMAIN_LOCKS / str(d), "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return d, lock
        except OSError:
            lock.close()
    raise RuntimeError("every DDS domain 20..231 is held by another test")

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class NodeProcess:
    """The node binary, with its stderr collected line by line."""

    def __init__(self, args, domain, env=None):
        full_env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        full_env.update(env or {})
        self.proc = subprocess.Popen([str(NODE_BIN), *args], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     env=full_env, text=True)
        self.lines = deque()
        self._cv = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stderr:
            with self._cv:
                self.lines.append(line.rstrip("\n"))
                self._cv.notify_all()

    def mark(self):
        """The number of lines so far, for `wait_for(..., since=mark)`."""
        with self._cv:
            return len(self.lines)

    def wait_for(self, pattern, timeout=10.0, since=0):
        """Waits for a stderr line (from line `since` on) matching `pattern`; returns it."""
        rx = re.compile(pattern)
        deadline = time.time() + timeout
        seen = since
        with self._cv:
            while True:
                lines = list(self.lines)
                for line in lines[seen:]:
                    if rx.search(line):
                        return line
                seen = len(lines)
                left = deadline - time.time()
                if left <= 0 or (self.proc.poll() is not None and seen == len(self.lines)):
                    raise AssertionError(f"no line matching {pattern!r}; node said:\n" + "\n".join(self.lines))
                self._cv.wait(min(left, 0.2))

    def alive(self):
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                raise AssertionError("the node did not stop on " + str(sig))
        self._reader.join(2)
        return self.proc.returncode


class Peer:
    """An rclpy node with helpers to publish, collect and call services."""

    def __init__(self, domain):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node("tql_test_peer", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def publisher(self, msg_type, topic, qos=RELIABLE):
        pub = self.node.create_publisher(msg_type, topic, qos)
        self._keep = getattr(self, "_keep", []) + [pub]  # a destroyed writer may not deliver
        return pub

    def send(self, node, msg_type, topic, msg, ack, tries=5, pub=None):
        """Publishes `msg` (on `pub`, or a new publisher) until the node logs a line matching `ack`:
        a sample written just after discovery can be lost while the other side has not matched
        the writer yet."""
        pub = pub or self.publisher(msg_type, topic)
        assert self.spin_until(lambda: self.matched(pub), 10), f"no subscriber matched on {topic}"
        for _ in range(tries):
            mark = node.mark()
            pub.publish(msg)
            try:
                return node.wait_for(ack, 2.0, since=mark)
            except AssertionError:
                self.spin_for(0.2)
        raise AssertionError(f"the node never acknowledged {topic}")

    def matched(self, pub):
        """`pub` has matched every reader the graph lists on its topic, and at least one."""
        listed = len(self.node.get_subscriptions_info_by_topic(pub.topic_name))
        return pub.get_subscription_count() >= max(1, listed)

    def collect(self, msg_type, topic, qos=RELIABLE):
        box = []
        self.node.create_subscription(msg_type, topic, box.append, qos)
        return box

    def spin_until(self, predicate, timeout=10.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def spin_for(self, seconds):
        deadline = time.time() + seconds
        while time.time() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, srv_type, name, request, timeout=20.0):
        # One client per service, kept: a new client waits for discovery (a second or more
        # against the node), and a test that calls a service dozens of times need wait once.
        clients = self.__dict__.setdefault("_clients", {})
        client = clients.get((srv_type, name))
        if client is None:
            client = clients[(srv_type, name)] = self.node.create_client(srv_type, name)
        assert self.spin_until(client.service_is_ready, timeout), f"service {name} not available"
        future = client.call_async(request)
        assert self.spin_until(future.done, timeout), f"no answer from {name}"
        return future.result()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def domain():
    d, lock = _take_domain()
    yield d
    lock.close()


@pytest.fixture
def peer(domain):
    p = Peer(domain)
    yield p
    p.close()


@pytest.fixture
def start_node(domain):
    started = []

    def start(*args, env=None, ready=True):
        args = list(args)
        # These tests check the grid path itself (one pose per cell centre, 8-connected moves):
        # the node hands on its cells unsmoothed unless a test sets `smoother`.
        if not any(str(a).startswith("smoother:=") for a in args):
            args += ["--ros-args", "-p", "smoother:=none"]
        n = NodeProcess(args, domain, env)
        started.append(n)
        if ready:
            n.wait_for(r"ready:", 15)
        return n

    yield start
    for n in started:
        if n.alive():
            n.stop()


# ---- maps and paths -------------------------------------------------------------------------

def grid_msg(width, height, blocked=(), resolution=0.1, origin=(0.0, 0.0), frame="map"):
    """An OccupancyGrid with the given (x, y) cells at 100, the rest 0."""
    from nav_msgs.msg import OccupancyGrid
    m = OccupancyGrid()
    m.header.frame_id = frame
    m.info.width, m.info.height, m.info.resolution = width, height, resolution
    m.info.origin.position.x, m.info.origin.position.y = origin
    m.info.origin.orientation.w = 1.0
    data = [0] * (width * height)
    for x, y in blocked:
        data[y * width + x] = 100
    m.data = data
    return m


def moving_ai_msg(name, resolution=0.1):
    """A bundled Moving AI map as an OccupancyGrid, file row i as data row i (so cell (x, y) is the
    same cell as in the .map and .scen files)."""
    lines = (MAPS / name).read_text().splitlines()
    h, w = int(lines[1].split()[1]), int(lines[2].split()[1])
    blocked = [(x, y) for y, row in enumerate(lines[4:4 + h]) for x, ch in enumerate(row) if ch in "@OTW"]
    return grid_msg(w, h, blocked, resolution)


def scen_query(name, index):
    row = (MAPS / name).read_text().splitlines()[1 + index].split("\t")
    return (int(row[4]), int(row[5])), (int(row[6]), int(row[7]))


def cell_of(msg, x, y):
    info = msg.info
    return (math.floor((x - info.origin.position.x) / info.resolution),
            math.floor((y - info.origin.position.y) / info.resolution))


def centre(msg, cx, cy):
    info = msg.info
    return (info.origin.position.x + (cx + 0.5) * info.resolution,
            info.origin.position.y + (cy + 0.5) * info.resolution)


def shortest(msg, start, goal):
    """Moves of a cheapest path from start to goal over cells below 65, or None: 8-connected
    with octile lengths and no corner cutting, the node's default moves. (Octile costs with other
    move counts never tie, so every cheapest path has this many moves.)"""
    import heapq
    w, h = msg.info.width, msg.info.height
    free = lambda c: 0 <= c[0] < w and 0 <= c[1] < h and 0 <= msg.data[c[1] * w + c[0]] < 65
    best = {start: 0.0}
    todo = [(0.0, 0, start)]
    while todo:
        g, moves, c = heapq.heappop(todo)
        if c == goal:
            return moves
        if g > best.get(c, math.inf):
            continue
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            n = (c[0] + dx, c[1] + dy)
            if dx and dy and not (free((c[0] + dx, c[1])) and free((c[0], c[1] + dy))):
                continue
            step = math.sqrt(2) if dx and dy else 1.0
            if free(n) and g + step < best.get(n, math.inf) - 1e-9:
                best[n] = g + step
                heapq.heappush(todo, (g + step, moves + 1, n))
    return None


def path_cells(map_msg, path_msg):
    return [cell_of(map_msg, p.pose.position.x, p.pose.position.y) for p in path_msg.poses]


def assert_valid_path(map_msg, path_msg, start, goal):
    """Contiguous (8-connected, no corner cut), in bounds, free, loop-free, from start to goal, one
    pose per cell centre."""
    cells = path_cells(map_msg, path_msg)
    assert cells, "empty path"
    assert cells[0] == start and cells[-1] == goal, (cells[0], cells[-1], start, goal)
    w, h = map_msg.info.width, map_msg.info.height
    assert len(set(cells)) == len(cells), "the path revisits a cell"
    for (ax, ay), (bx, by) in zip(cells, cells[1:]):
        dx, dy = bx - ax, by - ay
        assert (dx, dy) != (0, 0) and max(abs(dx), abs(dy)) == 1, f"gap between {(ax, ay)} and {(bx, by)}"
        if dx and dy:
            assert map_msg.data[ay * w + bx] < 65 and map_msg.data[by * w + ax] < 65, \
                f"{(ax, ay)} -> {(bx, by)} cuts a corner"
    for (x, y), pose in zip(cells, path_msg.poses):
        assert 0 <= x < w and 0 <= y < h
        assert map_msg.data[y * w + x] < 65, f"cell {(x, y)} is an obstacle"
        cx, cy = centre(map_msg, x, y)
        assert abs(pose.pose.position.x - cx) < 1e-6 and abs(pose.pose.position.y - cy) < 1e-6
    assert path_msg.header.frame_id == "map"
    return cells


def pose_stamped(x, y, frame="map", yaw=0.0):
    from geometry_msgs.msg import PoseStamped
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y = x, y
    p.pose.orientation.z, p.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return p


def initial_pose(x, y, frame="map"):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    p = PoseWithCovarianceStamped()
    p.header.frame_id = frame
    p.pose.pose.position.x, p.pose.pose.position.y = x, y
    p.pose.pose.orientation.w = 1.0
    return p
