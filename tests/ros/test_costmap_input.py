"""The global costmap as input, as nav2_costmap_2d publishes it: `global_costmap/costmap`
(OccupancyGrid after Nav2's cost translation, transient local) and its patches on
`global_costmap/costmap_updates` (map_msgs/OccupancyGridUpdate, built from navigation_msgs'
definition), published by rclpy with the generated types."""
import time

from conftest import LATCHED, RELIABLE, assert_valid_path, centre, grid_msg, initial_pose, path_cells, pose_stamped
from cyclone_peer import (REJECTED, SUCCEEDED, Costmap, CostmapMetaData, CostmapUpdate, CyclonePeer, Header,
                          Point, Pose, Quaternion, now_stamp)
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid, Path

COSTMAP = ("--ros-args", "-p", "map_topic:=global_costmap/costmap")
W, H = 16, 12
START, GOAL = (1, 5), (14, 5)


def costmap():
    """A 16x12 costmap: a lethal wall (100) at x = 7 with its inscribed ring (99) and a cost
    fall-off (60, 30) around it, a gap for y in 9..11."""
    m = grid_msg(W, H)
    data = [0] * (W * H)
    for y in range(0, 8):
        data[y * W + 7] = 100
        for x, v in ((6, 99), (8, 99), (5, 60), (9, 60), (4, 30), (10, 30)):
            data[y * W + x] = v
    m.data = data
    return m


def patch(x, y, w, h, value=100):
    u = OccupancyGridUpdate()
    u.header.frame_id = "map"
    u.x, u.y, u.width, u.height = x, y, w, h
    u.data = [value] * (w * h)
    return u


class CostmapSession:
    def __init__(self, peer, start_node, domain, send_costmap=True):
        self.peer = peer
        self.cyclone = CyclonePeer(domain)
        self.status = self.cyclone.status_reader()
        self.node = start_node(*COSTMAP)
        self.node.wait_for(r"ready: map /global_costmap/costmap")
        self.costmap_pub = peer.publisher(OccupancyGrid, "/global_costmap/costmap", LATCHED)
        self.update_pub = peer.publisher(OccupancyGridUpdate, "/global_costmap/costmap_updates", RELIABLE)
        assert peer.spin_until(lambda: peer.matched(self.costmap_pub) and peer.matched(self.update_pub), 10)
        self.status.wait_matched()
        self.plans = peer.collect(Path, "/plan", LATCHED)
        self.m = costmap()
        if send_costmap:
            self.costmap_pub.publish(self.m)
            self.node.wait_for(r"map 16x12 at")
        peer.send(self.node, PoseWithCovarianceStamped, "/initialpose",
                  initial_pose(*centre(self.m, *START)), r"initial pose")

    def next_status(self, state, after=0):
        return self.status.wait_for(lambda s: s.state == state and self.status.seen.index(s) >= after)

    def close(self):
        self.cyclone.close()


def test_a_costmap_blocks_inscribed_and_lethal_cells_and_an_update_on_the_path_replans_with_transfer(peer, start_node, domain):
    s = CostmapSession(peer, start_node, domain)
    try:
        s.peer.send(s.node, PoseStamped, "/goal_pose", pose_stamped(*centre(s.m, *GOAL)), r"new goal")
        first = s.next_status(SUCCEEDED)
        assert s.peer.spin_until(lambda: s.plans, 10)
        cells = assert_valid_path(s.m, s.plans[-1], START, GOAL)
        # 99 (inscribed) is an obstacle for a costmap input, as 100 is: the path uses the gap.
        assert all(s.m.data[y * W + x] < 99 for x, y in cells)
        assert any(y >= 8 for x, y in cells if x == 7), cells
        # A patch that closes the gap: the kept table is repaired, not relearned.
        gap = [(x, y) for x, y in cells if x == 7]
        x0, y0 = gap[0]
        n_plans, mark = len(s.plans), len(s.status.poll())
        t0 = time.monotonic()
        s.update_pub.publish(patch(7, 8, 1, 2))
        st = s.next_status(SUCCEEDED, after=mark)
        assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
        print(f"costmap update to a new plan: {(time.monotonic() - t0) * 1e3:.0f} ms")
        s.node.wait_for(r"map update: 1x2 cells at \(7, 8\)")
        assert st.is_replan and not st.fell_back, st.message
        assert "replan after 2 new obstacle cells" in st.message, st.message
        patched = costmap()
        for y in (8, 9):
            patched.data[y * W + 7] = 100
        new_cells = assert_valid_path(patched, s.plans[-1], START, GOAL)
        assert (7, 8) not in new_cells and (7, 9) not in new_cells
        assert abs(st.path_cost - st.optimal_cost) <= 1e-6 * st.optimal_cost, st.message
        assert first.astar_expanded > 0
    finally:
        s.close()


def person_patch(base, old, new, value=60):
    """A costmap_updates patch over the 2x2 person at `old` (its cells back to `base`) and at
    `new`: one update that lowers some cells and raises others, as a person walking past."""
    xs = [c[0] + d for c in (old, new) if c for d in (0, 1)]
    ys = [c[1] + d for c in (old, new) if c for d in (0, 1)]
    x0, y0, x1, y1 = max(0, min(xs)), max(0, min(ys)), min(W - 1, max(xs)), min(H - 1, max(ys))
    u = patch(x0, y0, x1 - x0 + 1, y1 - y0 + 1)
    person = {(new[0] + dx, new[1] + dy) for dx in (0, 1) for dy in (0, 1)}
    u.data = [value if (x, y) in person else base.data[y * W + x]
              for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)]
    return u


def test_a_person_walking_across_the_path_replans_each_patch_from_the_kept_table_optimally(peer, start_node, domain):
    # Each patch moves a 2x2 "person" of cost 60 (dearer, not blocked) a cell on: the cells it
    # leaves get cheaper and the ones it enters dearer in one update. Under the held goal each
    # update replans from the kept Q-table (the values the move makes too low raised by
    # propagation), not afresh, and every plan costs the optimum of the patched costmap. Once
    # the goal's layer is completed (off the executor, after the first plan) the replans are
    # the searches its floor values guide.
    s = CostmapSession(peer, start_node, domain)
    guided = []
    try:
        s.peer.send(s.node, PoseStamped, "/goal_pose", pose_stamped(*centre(s.m, *GOAL)), r"new goal")
        s.next_status(SUCCEEDED)
        assert s.peer.spin_until(lambda: s.plans, 10)
        cells = assert_valid_path(s.m, s.plans[-1], START, GOAL)
        on_path = [c for c in cells if 11 <= c[0] <= 12 and 1 <= c[1] <= H - 3]
        assert on_path, cells
        old, (x, y) = None, on_path[0]
        current = costmap()
        for step in range(4):
            new = (x, max(1, y - 1 + step))
            u = person_patch(s.m, old, new)
            for i, v in enumerate(u.data):
                current.data[(u.y + i // u.width) * W + u.x + i % u.width] = v
            n_plans, mark = len(s.plans), len(s.status.poll())
            s.update_pub.publish(u)
            st = s.next_status(SUCCEEDED, after=mark)
            assert st.is_replan and not st.fell_back, st.message
            assert "against a fresh plan's estimate" in st.message, st.message
            assert abs(st.path_cost - st.optimal_cost) <= 1e-6 * st.optimal_cost, st.message
            guided.append("guided by the goal's floor values" in st.message)
            assert s.peer.spin_until(lambda: len(s.plans) > n_plans, 10)
            assert_valid_path(current, s.plans[-1], START, GOAL)
            old = new
        assert guided[-1], guided
    finally:
        s.close()


def test_updates_outside_the_grid_of_the_wrong_size_or_before_a_costmap_are_refused_and_the_grid_kept(peer, start_node, domain):
    s = CostmapSession(peer, start_node, domain, send_costmap=False)
    try:
        mark = len(s.status.poll())
        s.update_pub.publish(patch(0, 0, 2, 2))
        assert "no full map received yet" in s.next_status(REJECTED, after=mark).message
        s.costmap_pub.publish(s.m)
        s.node.wait_for(r"map 16x12 at")
        bad_size = patch(0, 0, 2, 2)
        bad_size.data = [100] * 3
        for bad, why in ((patch(15, 0, 2, 1), "reaches past the 16x12 map"),
                         (patch(-1, 0, 1, 1), "outside the map"),
                         (bad_size, "holds 3 values, not 2x2")):
            mark = len(s.status.poll())
            s.update_pub.publish(bad)
            st = s.next_status(REJECTED, after=mark)
            assert "map update rejected" in st.message and why in st.message, st.message
        # The grid is as the costmap left it: the plan goes through the gap.
        s.peer.send(s.node, PoseStamped, "/goal_pose", pose_stamped(*centre(s.m, *GOAL)), r"new goal")
        s.next_status(SUCCEEDED)
        assert s.peer.spin_until(lambda: s.plans, 10)
        assert_valid_path(s.m, s.plans[-1], START, GOAL)
    finally:
        s.close()


def raw_costmap(cost_of):
    """The 16x12 costmap of costmap() in nav2_costmap_2d's raw values: lethal 254, inscribed 253,
    the fall-off as raw costs (`cost_of` gives each OccupancyGrid value's raw cost)."""
    m = costmap()
    data = [cost_of[v] for v in m.data]
    origin = Pose(Point(0.0, 0.0, 0.0), Quaternion(0.0, 0.0, 0.0, 1.0))
    meta = CostmapMetaData(now_stamp(), now_stamp(), "master", m.info.resolution, W, H, origin)
    return Costmap(Header(now_stamp(), "map"), meta, data)


def test_the_raw_costmap_and_its_raw_patches_are_read_as_nav2_translates_them(peer, start_node, domain):
    """`map_topic:=global_costmap/costmap_raw`: nav2_msgs/Costmap (0..255) from a Cyclone DDS peer
    with nav2_costmap_2d's QoS, published before the node starts. 253 (inscribed) and 254 (lethal)
    block as 99 and 100 do on `costmap`, raw costs are translated by Nav2's table (150 -> 58,
    76 -> 29: the path is the one the translated costmap gives), and a nav2_msgs/CostmapUpdate
    patch on `costmap_raw_updates` that closes the gap replans around it."""
    cyclone = CyclonePeer(domain)
    try:
        maps, updates = cyclone.raw_costmap_writers()
        cost_of = {0: 0, 100: 254, 99: 253, 60: 150, 30: 76}
        maps.write(raw_costmap(cost_of))
        status = cyclone.status_reader()
        node = start_node("--ros-args", "-p", "map_topic:=global_costmap/costmap_raw")
        node.wait_for(r"ready: map /global_costmap/costmap_raw")
        node.wait_for(r"map 16x12 at")
        status.wait_matched()
        plans = peer.collect(Path, "/plan", LATCHED)
        m = costmap()
        # Nav2's translation of the raw costs above, which the node's grid should equal.
        translated = {0: 0, 100: 100, 99: 99, 60: 1 + (97 * 149) // 251, 30: 1 + (97 * 75) // 251}
        m.data = [translated[v] for v in m.data]
        peer.send(node, PoseWithCovarianceStamped, "/initialpose", initial_pose(*centre(m, *START)), r"initial pose")
        peer.send(node, PoseStamped, "/goal_pose", pose_stamped(*centre(m, *GOAL)), r"new goal")
        first = status.wait_for(lambda s: s.state == SUCCEEDED)
        assert peer.spin_until(lambda: plans, 10)
        cells = assert_valid_path(m, plans[-1], START, GOAL)
        assert all(m.data[y * W + x] < 99 for x, y in cells)
        gap = [(x, y) for x, y in cells if x == 7]
        assert gap and all(y >= 8 for _, y in gap), cells
        assert abs(first.path_cost - first.optimal_cost) <= 1e-6 * first.optimal_cost, first.message
        mark = len(status.poll())
        n_plans = len(plans)
        updates.write(CostmapUpdate(Header(now_stamp(), "map"), 7, 8, 1, 2, [254, 254]))
        node.wait_for(r"map update: 1x2 cells at \(7, 8\)")
        st = status.wait_for(lambda s: s.state == SUCCEEDED and status.seen.index(s) >= mark)
        assert peer.spin_until(lambda: len(plans) > n_plans, 10)
        for y in (8, 9):
            m.data[y * W + 7] = 100
        new_cells = assert_valid_path(m, plans[-1], START, GOAL)
        assert (7, 8) not in new_cells and (7, 9) not in new_cells
        assert st.is_replan, st.message
        assert node.alive()
    finally:
        cyclone.close()
