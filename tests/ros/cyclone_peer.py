"""A Cyclone DDS peer for what rclpy cannot do here: /tf (no tf2_msgs wheel), this project's own
PlannerStatus message, and a map and get_plan from a peer of another vendor than Fast DDS. The IDL
structs use ROS 2's DDS type names, so they interoperate with ROS."""
import threading
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float32, float64, int8, int32, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class MapMetaData(IdlStruct, typename="nav_msgs::msg::dds_::MapMetaData_"):
    map_load_time: Time
    resolution: float32
    width: uint32
    height: uint32
    origin: Pose


@dataclass
class OccupancyGrid(IdlStruct, typename="nav_msgs::msg::dds_::OccupancyGrid_"):
    header: Header
    info: MapMetaData
    data: sequence[int8]


@dataclass
class Path(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header
    poses: sequence[PoseStamped]


@dataclass
class GetPlanRequest(IdlStruct, typename="nav_msgs::srv::dds_::GetPlan_Request_"):
    start: PoseStamped
    goal: PoseStamped
    tolerance: float32


@dataclass
class GetPlanResponse(IdlStruct, typename="nav_msgs::srv::dds_::GetPlan_Response_"):
    plan: Path


@dataclass
class CostmapMetaData(IdlStruct, typename="nav2_msgs::msg::dds_::CostmapMetaData_"):
    map_load_time: Time
    update_time: Time
    layer: str
    resolution: float32
    size_x: uint32
    size_y: uint32
    origin: Pose


@dataclass
class Costmap(IdlStruct, typename="nav2_msgs::msg::dds_::Costmap_"):
    """nav2_msgs/msg/Costmap, as nav2_costmap_2d publishes on costmap_raw (costs 0..255)."""
    header: Header
    metadata: CostmapMetaData
    data: sequence[uint8]


@dataclass
class CostmapUpdate(IdlStruct, typename="nav2_msgs::msg::dds_::CostmapUpdate_"):
    header: Header
    x: uint32
    y: uint32
    size_x: uint32
    size_y: uint32
    data: sequence[uint8]


def grid_sample(width, height, resolution=0.1, frame="map"):
    """A free width x height OccupancyGrid with its origin at (0, 0), as conftest.grid_msg."""
    origin = Pose(Point(0.0, 0.0, 0.0), Quaternion(0.0, 0.0, 0.0, 1.0))
    return OccupancyGrid(Header(now_stamp(), frame), MapMetaData(now_stamp(), resolution, width, height, origin),
                         [0] * (width * height))


def pose_stamped_sample(x, y, frame="map"):
    return PoseStamped(Header(now_stamp(), frame), Pose(Point(x, y, 0.0), Quaternion(0.0, 0.0, 0.0, 1.0)))


@dataclass
class PlannerStatus(IdlStruct, typename="tql_planner::msg::dds_::PlannerStatus_"):
    """msg/PlannerStatus.msg, field for field."""
    stamp: Time
    state: uint8
    method: str
    episode: uint32
    episode_steps: uint64
    path_length: int32
    optimal_length: int32
    path_cost: float64
    optimal_cost: float64
    converged: bool
    replan_episodes: uint32
    cells_tested: uint64
    is_replan: bool
    fell_back: bool
    goal_cached: bool
    astar_expanded: uint64
    message: str


IDLE, LEARNING, SUCCEEDED, FAILED, REJECTED = range(5)


def now_stamp(offset=0.0):
    t = time.time() + offset
    return Time(int(t), int((t % 1) * 1e9))


def transform(parent, child, x, y, yaw=0.0, stamp=None):
    import math
    return TransformStamped(Header(stamp or now_stamp(), parent), child,
                            Transform(Vector3(x, y, 0.0),
                                      Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))


class CyclonePeer:
    def __init__(self, domain):
        self.dp = DomainParticipant(domain)
        self._stop = threading.Event()
        self._threads = []

    def tf_static(self, transforms):
        """Latches static transforms on /tf_static."""
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal,
                  Policy.History.KeepLast(100))
        self._static_writer = DataWriter(self.dp, Topic(self.dp, "rt/tf_static", TFMessage, qos=qos), qos=qos)
        self._static_writer.write(TFMessage(transforms))

    def tf_broadcast(self, make_transforms, hz=20.0):
        """Publishes make_transforms() on /tf at hz until close()."""
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(100))
        writer = DataWriter(self.dp, Topic(self.dp, "rt/tf", TFMessage, qos=qos), qos=qos)

        def loop():
            while not self._stop.is_set():
                writer.write(TFMessage(make_transforms()))
                self._stop.wait(1.0 / hz)

        t = threading.Thread(target=loop, daemon=True)
        t.start()
        self._threads.append(t)

    def raw_costmap_writers(self, topic="rt/global_costmap/costmap_raw"):
        """Writers of a raw costmap and its patches with nav2_costmap_2d's QoS (reliable,
        transient local, depth 1: `Costmap2DPublisher`'s custom_qos)."""
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal,
                  Policy.History.KeepLast(1))
        maps = DataWriter(self.dp, Topic(self.dp, topic, Costmap, qos=qos), qos=qos)
        updates = DataWriter(self.dp, Topic(self.dp, topic + "_updates", CostmapUpdate, qos=qos), qos=qos)
        return maps, updates

    def status_reader(self, topic="rt/planner_status"):
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(100))
        return StatusCollector(DataReader(self.dp, Topic(self.dp, topic, PlannerStatus, qos=qos), qos=qos))

    def close(self):
        self._stop.set()
        for t in self._threads:
            t.join(2)


class StatusCollector:
    def __init__(self, reader):
        self.reader = reader
        self.seen = []

    def poll(self):
        for s in self.reader.take(N=100):
            if isinstance(s, PlannerStatus):
                self.seen.append(s)
        return self.seen

    def wait_matched(self, timeout=15.0):
        """Waits until the reader has matched the node's planner_status writer: a volatile status
        written before the match never reaches it."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.reader.get_matched_publications():
                return self
            time.sleep(0.05)
        raise AssertionError("the node's planner_status writer never matched the Cyclone DDS reader")

    def wait_for(self, predicate, timeout=15.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            for s in self.poll():
                if predicate(s):
                    return s
            time.sleep(0.05)
        raise AssertionError("no matching status; saw: " + repr([(s.state, s.message) for s in self.seen]))
