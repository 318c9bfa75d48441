#!/usr/bin/env python3
"""A lifecycle manager like Nav2's nav2_lifecycle_manager: waits for each managed node's
`get_state`, configures them all in order, then activates them in order, bonding with each as it
becomes active (bond heartbeat 0.1 s, `--bond-timeout` 4 s); when a bond breaks (no heartbeat
for bond_timeout, or the server says it broke it) it resets every node (deactivate, cleanup of
those still answering), as Nav2's manager does; on Ctrl-C it shuts the nodes down in reverse
order (deactivate, cleanup, shutdown) and exits.

  lifecycle_manager.py NODE [NODE ...] [--bond-timeout 4.0] [--service-timeout 5.0]
                       [--wait 30.0] [--no-autostart]

Prints one line per step on stdout ("configuring tql_planner", "server tql_planner connected
with bond", "managed nodes are active (bring-up 812 ms)", "CRITICAL FAILURE: SERVER ... IS
DOWN ...") as Nav2's manager logs them. Exits 1 when a node cannot be brought up.
"""
import argparse
import sys
import threading
import time
import uuid

import rclpy
from bond.msg import Status
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ros_common import stop_on_signals

# bondcpp: publisher KeepLast(5), subscription depth 100, reliable, volatile.
BOND_PUB_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
BOND_SUB_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
HEARTBEAT_PERIOD = 0.10  # what Nav2's manager sets on its side of each bond

# The state each requested transition ends in, as Nav2's manager checks after each call.
GOAL_OF = {
    Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
    Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
    Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
    Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
    Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
    Transition.TRANSITION_INACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
    Transition.TRANSITION_ACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
}
LABEL = {1: "configuring", 2: "cleaning up", 3: "activating", 4: "deactivating",
         5: "shutting down", 6: "shutting down", 7: "shutting down"}


def say(line):
    print(line, flush=True)


class Bond:
    """The manager's side of one bond (bondcpp's state machine, reduced to what Nav2 uses):
    heartbeats out every 0.1 s, formed on the server's first heartbeat, broken when none came
    for `timeout` seconds or the server said `active: false`."""

    def __init__(self, node, server, timeout):
        self.node, self.id, self.timeout = node, server, timeout
        self.instance_id = str(uuid.uuid4())
        self.lock = threading.Lock()
        self.formed = False
        self.broken = False
        self.last_heard = None
        self.pub = node.create_publisher(Status, "bond", BOND_PUB_QOS)
        self.sub = node.create_subscription(Status, "bond", self._on_status, BOND_SUB_QOS)
        self.timer = node.create_timer(HEARTBEAT_PERIOD, lambda: self._publish(True))

    def _publish(self, active):
        msg = Status()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.id, msg.instance_id, msg.active = self.id, self.instance_id, active
        msg.heartbeat_timeout, msg.heartbeat_period = float(self.timeout), HEARTBEAT_PERIOD
        self.pub.publish(msg)

    def _on_status(self, msg):
        if msg.id != self.id or msg.instance_id == self.instance_id:
            return
        with self.lock:
            if msg.active:
                self.formed = True
                self.last_heard = time.monotonic()
            elif self.formed:
                self.broken = True

    def wait_formed(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            with self.lock:
                if self.formed:
                    return True
            time.sleep(0.02)
        return False

    def is_broken(self):
        with self.lock:
            if self.broken:
                return True
            if self.formed and time.monotonic() - self.last_heard > self.timeout:
                self.broken = True
            return self.broken

    def close(self):
        """Breaks the bond from this side (as bondcpp's destructor does) and stops sending. The
        timer is cancelled, not destroyed: the executor may be waiting on it in another thread;
        the entities go with the node."""
        self.timer.cancel()
        for _ in range(3):
            self._publish(False)
            time.sleep(0.05)


class Manager:
    def __init__(self, node, names, bond_timeout, service_timeout):
        self.node, self.names = node, names
        self.bond_timeout, self.service_timeout = bond_timeout, service_timeout
        self.change = {n: node.create_client(ChangeState, f"{n}/change_state") for n in names}
        self.get = {n: node.create_client(GetState, f"{n}/get_state") for n in names}
        self.bonds = {}

    def _call(self, client, request):
        if not client.wait_for_service(timeout_sec=self.service_timeout):
            return None
        future = client.call_async(request)
        deadline = time.monotonic() + self.service_timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        return future.result() if future.done() else None

    def state_of(self, name):
        r = self._call(self.get[name], GetState.Request())
        return None if r is None else r.current_state.id

    def wait_for_nodes(self, seconds):
        for name in self.names:
            say(f"waiting for {name}/get_state")
            if not self.get[name].wait_for_service(timeout_sec=seconds):
                say(f"{name}/get_state did not appear within {seconds:g} s")
                return False
        return True

    def change_state(self, name, transition):
        say(f"{LABEL[transition]} {name}")
        req = ChangeState.Request()
        req.transition.id = transition
        r = self._call(self.change[name], req)
        if r is None or not r.success or self.state_of(name) != GOAL_OF[transition]:
            say(f"failed to change state for node: {name}")
            return False
        if transition == Transition.TRANSITION_ACTIVATE and self.bond_timeout > 0:
            bond = Bond(self.node, name, self.bond_timeout)
            if not bond.wait_formed(self.bond_timeout / 2):
                say(f"server {name} was unable to be reached after {self.bond_timeout:.2f}s by bond")
                bond.close()
                return False
            self.bonds[name] = bond
            say(f"server {name} connected with bond")
        elif transition == Transition.TRANSITION_DEACTIVATE and name in self.bonds:
            self.bonds.pop(name).close()
        return True

    def startup(self):
        t0 = time.monotonic()
        for transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE):
            for name in self.names:
                if not self.change_state(name, transition):
                    say("failed to bring up all requested nodes; aborting bring-up")
                    return False
        say(f"managed nodes are active (bring-up {(time.monotonic() - t0) * 1e3:.0f} ms)")
        return True

    def broken_bond(self):
        for name, bond in self.bonds.items():
            if bond.is_broken():
                return name
        return None

    def reset(self):
        """Nav2's hard reset: every node still answering is deactivated and cleaned up."""
        for bond in self.bonds.values():
            bond.close()
        self.bonds.clear()
        for name in reversed(self.names):
            self.take_down(name)
        say("managed nodes have been reset")

    def take_down(self, name):
        """Deactivates `name` if active, then cleans it up if inactive; returns its state."""
        state = self.state_of(name)
        if state == State.PRIMARY_STATE_ACTIVE:
            self.change_state(name, Transition.TRANSITION_DEACTIVATE)
            state = self.state_of(name)
        if state == State.PRIMARY_STATE_INACTIVE:
            self.change_state(name, Transition.TRANSITION_CLEANUP)
            state = self.state_of(name)
        return state

    def shutdown(self):
        say("shutting down managed nodes")
        for name in reversed(self.names):
            if self.take_down(name) == State.PRIMARY_STATE_UNCONFIGURED:
                self.change_state(name, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        for bond in self.bonds.values():
            bond.close()
        self.bonds.clear()
        say("managed nodes have been shut down")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("nodes", nargs="+", help="managed node names, in bring-up order")
    ap.add_argument("--bond-timeout", type=float, default=4.0, help="seconds; 0 disables bonds")
    ap.add_argument("--service-timeout", type=float, default=5.0)
    ap.add_argument("--wait", type=float, default=30.0, help="seconds to wait for each node")
    ap.add_argument("--no-autostart", action="store_true", help="only wait for the nodes")
    a = ap.parse_args()
    if a.bond_timeout < 0 or a.service_timeout <= 0 or a.wait <= 0:
        sys.exit("lifecycle_manager: timeouts must be positive (bond timeout 0 disables bonds)")
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("lifecycle_manager")
    executor = MultiThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    stop = threading.Event()
    stop_on_signals(stop)
    manager = Manager(node, a.nodes, a.bond_timeout, a.service_timeout)
    code = 0
    try:
        if not manager.wait_for_nodes(a.wait):
            code = 1
        elif not a.no_autostart and not manager.startup():
            code = 1
        while code == 0 and not stop.wait(0.2):
            down = manager.broken_bond()
            if down is not None:
                say(f"CRITICAL FAILURE: SERVER {down} IS DOWN after not receiving a heartbeat "
                    f"for {a.bond_timeout * 1e3:.0f} ms. Shutting down related nodes.")
                manager.reset()
        if code == 0:
            manager.shutdown()
    finally:
        # The spinning thread ends before the node and context go: destroying them under a
        # running wait set aborted the process ("terminate called without an active exception",
        # one exit in three under load).
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
