"""What the parts of the simulated stack share: QoS profiles, map_server YAML loading, poses and
a small 2-D TF buffer fed by /tf and /tf_static. No part imports another part."""
import collections
import importlib
import math
import pathlib
import signal
import threading

import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

# As Nav2's map_server publishes `map`, and as tf2 publishes /tf_static.
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
TF = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class MapFileError(Exception):
    """A map_server YAML or its image that cannot be loaded."""


def load_map_yaml(path):
    """Loads a map_server YAML and its image as Nav2's map_server does (trinary mode): returns
    dict(width, height, resolution, origin=(x, y, yaw), data=[int8 row-major, row 0 at the bottom])."""
    from PIL import Image  # pillow, with matplotlib

    path = pathlib.Path(path)
    try:
        meta = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise MapFileError(f"{path}: {e}") from e
    if not isinstance(meta, dict):
        raise MapFileError(f"{path}: not a YAML mapping")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise MapFileError(f"{path}: missing key '{key}'")
    try:
        res = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"]]
        negate = int(meta.get("negate", 0))
        occ_t = float(meta.get("occupied_thresh", 0.65))
        free_t = float(meta.get("free_thresh", 0.196))
    except (TypeError, ValueError) as e:
        raise MapFileError(f"{path}: {e}") from e
    mode = meta.get("mode", "trinary")
    if mode != "trinary":
        raise MapFileError(f"{path}: only mode 'trinary' is supported here, not '{mode}'")
    if not (res > 0 and math.isfinite(res)) or len(origin) != 3:
        raise MapFileError(f"{path}: resolution must be positive and origin [x, y, yaw]")
    try:
        img = Image.open(path.parent / meta["image"])
        img.load()
    except OSError as e:
        raise MapFileError(f"{path}: image: {e}") from e
    has_alpha = img.mode in ("LA", "RGBA")
    grey = img.convert("LA" if has_alpha else "L")
    w, h = grey.size
    px = list(grey.getdata())
    data = [0] * (w * h)
    for row in range(h):
        for col in range(w):
            v = px[(h - 1 - row) * w + col]  # the image's top row is the map's last row
            if has_alpha:
                v, a = v
                if a < 255:
                    data[row * w + col] = -1
                    continue
            p = v / 255.0 if negate else (255 - v) / 255.0
            data[row * w + col] = 100 if p > occ_t else (0 if p < free_t else -1)
    return dict(width=w, height=h, resolution=res, origin=tuple(origin), data=data)


def save_map_yaml(grid, stem):
    """Writes a map (as load_map_yaml returns or an OccupancyGrid's fields) as map_server YAML +
    PGM at `stem`.yaml/.pgm, so `tql_planner plan --map` reads it back cell for cell."""
    stem = pathlib.Path(stem)
    w, h = grid["width"], grid["height"]
    rows = []
    for row in range(h - 1, -1, -1):
        line = bytearray()
        for v in grid["data"][row * w:(row + 1) * w]:
            line.append(0 if v >= 65 else (254 if v == 0 else 205))
        rows.append(bytes(line))
    stem.with_suffix(".pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + b"".join(rows))
    ox, oy, oyaw = grid["origin"]
    stem.with_suffix(".yaml").write_text(
        f"image: {stem.name}.pgm\nresolution: {grid['resolution']}\n"
        f"origin: [{ox}, {oy}, {oyaw}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")


def grid_of(msg):
    """An OccupancyGrid message as the dict load_map_yaml returns."""
    o = msg.info.origin
    return dict(width=msg.info.width, height=msg.info.height, resolution=msg.info.resolution,
                origin=(o.position.x, o.position.y, yaw_of(o.orientation)), data=list(msg.data))


def cell_of(grid, x, y):
    """The (column, row) holding world point (x, y), or None off the map (origin yaw 0)."""
    ox, oy, _ = grid["origin"]
    c = math.floor((x - ox) / grid["resolution"])
    r = math.floor((y - oy) / grid["resolution"])
    if 0 <= c < grid["width"] and 0 <= r < grid["height"]:
        return c, r
    return None


def centre_of(grid, c, r):
    """The world centre of cell (column, row)."""
    ox, oy, _ = grid["origin"]
    res = grid["resolution"]
    return ox + (c + 0.5) * res, oy + (r + 0.5) * res


def is_free(grid, c, r, threshold=65):
    """Free as the node sees it with its defaults: known and below the occupied threshold."""
    if not (0 <= c < grid["width"] and 0 <= r < grid["height"]):
        return False
    v = grid["data"][r * grid["width"] + c]
    return 0 <= v < threshold


def reachable(grid, start, blocked=frozenset()):
    """The set of cells 4-connected to `start` through free cells not in `blocked`."""
    if not is_free(grid, *start) or start in blocked:
        return set()
    seen = {start}
    todo = [start]
    while todo:
        c, r = todo.pop()
        for n in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if n not in seen and n not in blocked and is_free(grid, *n):
                seen.add(n)
                todo.append(n)
    return seen


def yaw_of(q):
    """The yaw of a geometry_msgs quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def set_yaw(q, yaw):
    """Sets a geometry_msgs quaternion to a rotation by `yaw` about z."""
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def compose(a, b):
    """(x, y, yaw) of transform `b` applied after `a` (a * b)."""
    ax, ay, at = a
    bx, by, bt = b
    return (ax + math.cos(at) * bx - math.sin(at) * by,
            ay + math.sin(at) * bx + math.cos(at) * by, at + bt)


class Tf2d:
    """The latest planar transforms from /tf and /tf_static, looked up through the tree."""

    def __init__(self, node, history=0):
        from tf2_msgs.msg import TFMessage

        self._lock = threading.Lock()
        self._parent = {}  # child -> (parent, (x, y, yaw))
        # With history > 0, each child's last `history` samples as (stamp s, parent, pose), for
        # lookups at a sensor message's stamp (the robot moves on between a scan and its use).
        self._history = history
        self._samples = {}
        node.create_subscription(TFMessage, "/tf", self._on_tf, TF)
        node.create_subscription(TFMessage, "/tf_static", self._on_tf, LATCHED)

    def _on_tf(self, msg):
        with self._lock:
            for t in msg.transforms:
                tr = t.transform.translation
                link = (t.header.frame_id, (tr.x, tr.y, yaw_of(t.transform.rotation)))
                self._parent[t.child_frame_id] = link
                if self._history:
                    stamp = t.header.stamp.sec + t.header.stamp.nanosec * 1e-9
                    self._samples.setdefault(t.child_frame_id, collections.deque(maxlen=self._history)).append(
                        (stamp, *link))

    def _link(self, frame, stamp):
        if stamp is None or frame not in self._samples:
            return self._parent.get(frame)
        # The sample nearest `stamp` (a static transform has one).
        _, parent, pose = min(self._samples[frame], key=lambda s: abs(s[0] - stamp))
        return parent, pose

    def lookup(self, target, source, stamp=None):
        """The pose of frame `source` in `target` as (x, y, yaw), or None when not connected; at
        `stamp` (s, each link's sample nearest it) when given and history is kept."""
        with self._lock:
            pose = (0.0, 0.0, 0.0)
            frame = source
            for _ in range(32):
                if frame == target:
                    return pose
                link = self._link(frame, stamp)
                if link is None:
                    return None
                frame, t = link
                pose = compose(t, pose)
        return None


def stop_on_signals(event):
    """Sets `event` on SIGINT and SIGTERM, so a part's main loop ends cleanly.

    Set from a thread of its own, not in the handler: a handler runs in the main thread between
    two of its bytecodes, and `threading.Event` guards its flag with a plain lock that
    `Event.wait` holds for a moment after each timeout. A signal landing there made `set` wait
    for a lock its own thread held, for ever (the lifecycle manager, loaded, once hung so until
    killed, its main loop polling `stop.wait(0.2)`)."""
    def handler(*_):
        threading.Thread(target=event.set, daemon=True).start()

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, handler)


def clear_cells(grid, clearance_m, within=None):
    """Free cells whose square of `clearance_m` around them is free, sorted; only those in
    `within` (a set of cells) when given."""
    k = max(0, math.ceil(clearance_m / grid["resolution"]))
    cells = within if within is not None else (
        (c, r) for r in range(grid["height"]) for c in range(grid["width"]) if is_free(grid, c, r))
    return sorted(c for c in cells if all(
        is_free(grid, c[0] + dx, c[1] + dy) for dx in range(-k, k + 1) for dy in range(-k, k + 1)))


def message_class(msgtype):
    """The generated Python class of a ROS type name such as nav_msgs/msg/Path."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def writer_matched(node, pub):
    """True once `pub` has matched every reader the graph lists on its topic (at least one): the
    graph can list a reader before the writer has matched it, and a volatile sample written in
    between never reaches that reader."""
    listed = len(node.get_subscriptions_info_by_topic(pub.topic_name))
    return pub.get_subscription_count() >= max(1, listed)
