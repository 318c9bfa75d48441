#!/usr/bin/env python3
"""A navigator shaped like Nav2's default behaviour (navigate with replanning): serves
`navigate_to_pose` (nav2_msgs/action/NavigateToPose) and takes goals on `goal_pose` as
bt_navigator does (RViz's "2D Goal Pose"). For each goal it asks `compute_path_to_pose` for a
path from the robot's pose (TF: map -> base_link), hands the path to the robot on `cmd_path`,
and asks again once a second and whenever the map changes, until the robot is within the goal
tolerance. A refused plan is retried after clearing the global costmap's obstacle layer
(`global_costmap/clear_entirely_global_costmap`, when served), as Nav2's recovery tree does. A
newer goal preempts the running one. With --record it writes one JSON line per goal, plan and
result (what demo_report.py reads).

  navigator.py [--replan-period 1.0] [--goal-tolerance 0.1] [--record FILE] [--ns /robot1]

With --ns it is a fleet robot's navigator: its actions and topics under that namespace
(`/robot1/navigate_to_pose`, `/robot1/compute_path_to_pose`, ...), the robot's pose from
--base-frame (robot1/base_link).
"""
import argparse
import json
import math
import threading
import time

import rclpy
from nav2_msgs.action import ComputePathToPose, NavigateToPose
from nav2_msgs.srv import ClearEntireCostmap
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from geometry_msgs.msg import PoseStamped
from tql_planner.msg import PlannerStatus

from ros_common import LATCHED, RELIABLE, Tf2d, set_yaw, stop_on_signals

PLAN_TIMEOUT_S = 30.0
TF_TIMEOUT_S = 5.0
RETRY_S = 0.5
# A goal is given up once its plans have been refused this long (Nav2's default tree retries too,
# with recoveries between, one of them a 5 s wait). Four refusals 0.5 s apart (1.5 s) once gave
# up before the managed demo's costmap server had published its first costmap (3.2 s after the map).
GIVE_UP_S = 5.0


class Navigator:
    def __init__(self, node, a):
        self.node, self.a = node, a
        group = ReentrantCallbackGroup()
        self.tf = Tf2d(node)
        self.lock = threading.Lock()
        self.map_version = 0
        self.map_digest = None
        self.statuses = []
        self.current = None  # the goal handle being navigated
        self.goals = 0
        self.stopping = threading.Event()
        self.record = open(a.record, "a", buffering=1) if a.record else None
        node.create_subscription(OccupancyGrid, a.map_topic, self.on_map, LATCHED, callback_group=group)
        node.create_subscription(PlannerStatus, "planner_status", self.on_status, RELIABLE,
                                 callback_group=group)
        node.create_subscription(PoseStamped, "goal_pose", self.on_goal_pose, RELIABLE,
                                 callback_group=group)
        self.cmd = node.create_publisher(Path, "cmd_path", RELIABLE)
        self.planner = ActionClient(node, ComputePathToPose, "compute_path_to_pose",
                                    callback_group=group)
        self.own = ActionClient(node, NavigateToPose, "navigate_to_pose", callback_group=group)
        self.clear = node.create_client(ClearEntireCostmap, a.clear_service, callback_group=group)
        self.server = ActionServer(node, NavigateToPose, "navigate_to_pose", self.execute,
                                   goal_callback=lambda _: GoalResponse.ACCEPT,
                                   handle_accepted_callback=self.on_accepted,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT,
                                   callback_group=group)

    def log(self, **event):
        if self.record:
            self.record.write(json.dumps(event) + "\n")

    def on_map(self, msg):
        digest = (msg.info.width, msg.info.height, msg.info.resolution, bytes(bytearray(
            v & 0xFF for v in msg.data)))
        with self.lock:
            if digest != self.map_digest:
                if self.map_digest is not None:
                    self.map_version += 1
                    self.node.get_logger().info("map changed: replanning")
                self.map_digest = digest

    def on_status(self, msg):
        with self.lock:
            self.statuses.append((time.time(), msg))
            del self.statuses[:-50]

    def on_goal_pose(self, msg):
        # As bt_navigator does: a goal on the topic becomes a navigate_to_pose goal.
        if not self.own.wait_for_server(timeout_sec=2.0):
            self.node.get_logger().error("navigate_to_pose is not available")
            return
        self.own.send_goal_async(NavigateToPose.Goal(pose=msg))

    def on_accepted(self, handle):
        with self.lock:
            self.current = handle  # the running goal sees it is no longer current and stops
        handle.execute()

    def clear_costmap(self):
        """As the recovery of Nav2's tree around ComputePathToPose (ClearGlobalCostmap-Context):
        asks the global costmap to clear its obstacle layer before the retry, when it serves that
        (a mark the laser no longer reaches, a person's ghost, can block the goal for good)."""
        if self.clear.service_is_ready():
            self.clear.call_async(ClearEntireCostmap.Request())
            self.node.get_logger().info("plan refused: clearing the global costmap")

    def robot_pose(self, frame):
        return self.tf.lookup(frame, self.a.base_frame)

    def stop_robot(self):
        self.cmd.publish(Path())

    def send_plan_request(self, request, attempts=3):
        """send_goal_async, sent again when rclpy's action client races an answer that comes
        back before its own bookkeeping of the request (ros2/rclpy#1123: with a multithreaded
        executor taking the response, send_goal_async raises ValueError "list.remove(x): x not
        in list"; a soak lost one goal of 77 to it). None when every attempt raced."""
        for _ in range(attempts):
            try:
                return self.planner.send_goal_async(request)
            except ValueError as e:
                self.node.get_logger().warn(
                    f"compute_path_to_pose: send_goal_async raced its answer ({e}); sending again")
        return None

    def plan(self, goal, index, reason, pose):
        """One compute_path_to_pose round trip: (path or None, error code, message)."""
        if not self.planner.wait_for_server(timeout_sec=5.0):
            return None, NavigateToPose.Result.UNKNOWN, "compute_path_to_pose is not available"
        sent = time.time()
        request = ComputePathToPose.Goal(goal=goal, use_start=False)
        future = self.send_plan_request(request)
        deadline = sent + PLAN_TIMEOUT_S
        while future is not None and not future.done() and time.time() < deadline:
            time.sleep(0.002)
        handle = future.result() if future is not None and future.done() else None
        if handle is None or not handle.accepted:
            return None, NavigateToPose.Result.UNKNOWN, "compute_path_to_pose did not accept the goal"
        rf = handle.get_result_async()
        while not rf.done() and time.time() < deadline:
            time.sleep(0.002)
        if not rf.done():
            return None, NavigateToPose.Result.TIMEOUT, "compute_path_to_pose did not answer"
        res = rf.result().result
        rtt_ms = (time.time() - sent) * 1e3
        path = [(p.pose.position.x, p.pose.position.y) for p in res.path.poses]
        # The status describes a learning run; a query the node refuses (no transform for the
        # robot, a start outside) publishes none, and waiting the full second for it delayed the
        # retry: once under load the map-change replan then came after the robot had arrived.
        status = self.status_after(sent) if res.error_code == 0 and path else None
        self.log(event="plan", goal_index=index, t=sent, reason=reason, start=list(pose[:2]),
                 error_code=res.error_code, error_msg=res.error_msg,
                 planning_ms=res.planning_time.sec * 1e3 + res.planning_time.nanosec / 1e6,
                 round_trip_ms=rtt_ms, path=path, status=status)
        if res.error_code != 0 or not path:
            return None, res.error_code, res.error_msg or "no path"
        return res.path, 0, ""

    def status_after(self, sent):
        """The planner_status the node published for the request sent at `sent`."""
        deadline = time.time() + 1.0
        while time.time() < deadline:
            with self.lock:
                for t, s in self.statuses:
                    stamp = s.stamp.sec + s.stamp.nanosec * 1e-9
                    # `compute_path_to_pose: ...`, or a fleet robot's `robot1/compute_path_to_pose: ...`.
                    what = s.message.split(":", 1)[0]
                    if what.split("/")[-1] == "compute_path_to_pose" and stamp >= sent - 0.05:
                        return dict(state=s.state, episode=s.episode, path_length=s.path_length,
                                    optimal_length=s.optimal_length, path_cost=s.path_cost,
                                    optimal_cost=s.optimal_cost, converged=s.converged,
                                    replan_episodes=s.replan_episodes, cells_tested=s.cells_tested,
                                    is_replan=s.is_replan, fell_back=s.fell_back,
                                    astar_expanded=s.astar_expanded, goal_cached=s.goal_cached,
                                    message=s.message)
            time.sleep(0.005)
        return None

    def execute(self, handle):
        goal = handle.request.pose
        frame = goal.header.frame_id or "map"
        with self.lock:
            self.goals += 1
            index = self.goals
        gx, gy = goal.pose.position.x, goal.pose.position.y
        t0 = time.time()
        self.log(event="goal", goal_index=index, t=t0, goal=[gx, gy])
        self.node.get_logger().info(f"goal {index}: ({gx:.2f}, {gy:.2f})")
        trajectory = []
        path, seen_version, last_plan, retry_at, failing_since, recoveries = None, None, 0.0, 0.0, None, 0
        waypoints = []
        result = NavigateToPose.Result()

        def end(state, code=0, message=""):
            self.stop_robot()
            result.error_code, result.error_msg = code, message
            self.log(event="result", goal_index=index, t=time.time(), arrived=state == "succeeded",
                     state=state, error_code=code, error_msg=message, trajectory=trajectory)
            getattr(handle, {"succeeded": "succeed", "aborted": "abort", "canceled": "canceled"}[state])()
            self.node.get_logger().info(f"goal {index}: {state} {message}")
            return result

        last_feedback = 0.0
        while not self.stopping.is_set():
            if handle.is_cancel_requested:
                return end("canceled")
            with self.lock:
                preempted = self.current is not handle
                version = self.map_version
            if preempted:
                return end("aborted", NavigateToPose.Result.UNKNOWN, "preempted by a newer goal")
            pose = self.robot_pose(frame)
            now = time.time()
            if pose is None:
                if now - t0 > TF_TIMEOUT_S:
                    return end("aborted", NavigateToPose.Result.TF_ERROR,
                               f"no transform from {self.a.base_frame} to {frame}")
                time.sleep(0.05)
                continue
            if not trajectory or math.hypot(pose[0] - trajectory[-1][0], pose[1] - trajectory[-1][1]) > 0.01:
                trajectory.append([pose[0], pose[1], now])
            remaining = math.hypot(gx - pose[0], gy - pose[1])
            if remaining <= self.a.goal_tolerance:
                return end("succeeded")
            reason = None
            if now < retry_at:
                pass
            elif path is None:
                reason = "new goal"
            elif version != seen_version:
                reason = "map changed"
            elif now - last_plan >= self.a.replan_period:
                reason = "periodic"
            if reason:
                last_plan = now
                new_path, code, message = self.plan(goal, index, reason, pose)
                if new_path is None:
                    # As Nav2's tree retries the planner before giving up (e.g. the planner has
                    # no transform for the robot yet): keep the last path and ask again after
                    # RETRY_S. A map change stays owed until a plan for it succeeds: waiting for
                    # the next periodic plan instead let the robot, under load, drive past the
                    # new obstacle before the planner saw it.
                    retry_at = now + RETRY_S
                    failing_since = now if failing_since is None else failing_since
                    self.clear_costmap()
                    if now - failing_since >= GIVE_UP_S:
                        return end("aborted", code or NavigateToPose.Result.UNKNOWN, message)
                    recoveries += 1
                else:
                    seen_version = version
                    failing_since = None
                    path = new_path
                    waypoints = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
                    self.cmd.publish(path)
            if now - last_feedback > 0.2:
                last_feedback = now
                fb = NavigateToPose.Feedback()
                fb.current_pose.header.frame_id = frame
                fb.current_pose.pose.position.x, fb.current_pose.pose.position.y = pose[0], pose[1]
                set_yaw(fb.current_pose.pose.orientation, pose[2])
                el = now - t0
                fb.navigation_time.sec, fb.navigation_time.nanosec = int(el), int((el % 1) * 1e9)
                fb.distance_remaining = float(path_remaining(waypoints, pose))
                fb.number_of_recoveries = recoveries
                handle.publish_feedback(fb)
            time.sleep(0.02)
        return end("aborted", NavigateToPose.Result.UNKNOWN, "shutting down")


def path_remaining(waypoints, pose):
    """Length of the path from the waypoint nearest the robot to its end."""
    if not waypoints:
        return 0.0
    i = min(range(len(waypoints)), key=lambda k: math.hypot(waypoints[k][0] - pose[0], waypoints[k][1] - pose[1]))
    rest = waypoints[i:]
    return math.hypot(rest[0][0] - pose[0], rest[0][1] - pose[1]) + sum(
        math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(rest, rest[1:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--replan-period", type=float, default=1.0, help="s between replans (Nav2's default tree: 1)")
    ap.add_argument("--goal-tolerance", type=float, default=0.1, help="m from the goal that counts as arrived")
    ap.add_argument("--base-frame", default="base_link")
    ap.add_argument("--map-topic", default="map",
                    help="the planner's input, whose changes trigger a replan (global_costmap/costmap under Nav2)")
    ap.add_argument("--record", help="append one JSON line per goal, plan and result to this file")
    ap.add_argument("--clear-service", default="global_costmap/clear_entirely_global_costmap",
                    help="called (when served) after a refused plan, as Nav2's recovery does")
    ap.add_argument("--ns", default="", help="the robot's namespace, e.g. /robot1 (a fleet robot)")
    a = ap.parse_args()
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("navigator", namespace=a.ns or None)
    nav = Navigator(node, a)
    executor = MultiThreadedExecutor(num_threads=8)
    executor.add_node(node)
    node.get_logger().info("navigate_to_pose ready")
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    stop.wait()
    nav.stopping.set()  # running goals end (aborted) before the executor stops
    time.sleep(0.1)
    executor.shutdown(timeout_sec=2.0)
    spinner.join(timeout=2.0)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
