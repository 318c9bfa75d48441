"""The live view (issue: watch it learn): a Foxglove WebSocket server in `tql_planner plan --live`
and in the node (`foxglove_port`), read by a protocol client written here (websockets, the
well-known foxglove protobuf schemas) and drawn by headless Chromium."""
import asyncio
import json
import re
import socket
import subprocess
import time

import pytest
from conftest import CLI_BIN, LATCHED, MAPS, ROOT, grid_msg, pose_stamped, scen_query
from cyclone_peer import CyclonePeer, transform
from geometry_msgs.msg import PoseStamped
from live.foxglove_client import LiveClient, grid_cells, painted
from nav_msgs.msg import OccupancyGrid, Path

CHANNELS = {"/map": "foxglove.Grid", "/q_values": "foxglove.Grid", "/tested": "foxglove.Grid",
            "/plan": "foxglove.PosesInFrame", "/driven": "foxglove.PosesInFrame",
            "/tf": "foxglove.FrameTransforms", "/planner_status": "", "/episodes": ""}
MAP = "random-32-32-10.map"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_plan(*extra):
    """`tql_planner plan --live 0 ...` on the bundled 32x32 map under the paper's settings (some
    hundred episodes); returns the process and its live view's port."""
    proc = subprocess.Popen(
        [str(CLI_BIN), "plan", "--map", str(MAPS / MAP), "--scen", str(MAPS / (MAP + ".scen")),
         "--query", "5", "--config", str(ROOT / "config" / "paper.yaml"), "--json", "--live", "0",
         *extra], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stderr.readline()
    m = re.search(r"live view: ws://127\.0\.0\.1:(\d+)", line)
    assert m, f"no live view line: {line!r}"
    return proc, int(m.group(1))


def finish(proc):
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    return json.loads(out), err


def poses_xy(msg):
    return [(round(p.position.x, 6), round(p.position.y, 6)) for p in msg.poses]


def centres(cells, resolution=1.0, origin=(0.0, 0.0)):
    return [(round(origin[0] + (x + 0.5) * resolution, 6), round(origin[1] + (y + 0.5) * resolution, 6))
            for x, y in cells]


def test_plan_live_advertises_its_channels_and_shows_the_map_values_growing_and_the_plan_it_prints():
    async def run():
        proc, port = start_plan("--live-wait", "20", "--live-pace", "0.01", "--live-hold", "1")
        client = await LiveClient.connect(port)
        assert await client.until(lambda c: set(CHANNELS) <= set(c.channels), 10), client.channels
        for topic, schema in CHANNELS.items():
            ch = client.channels[topic]
            assert ch["schemaName"] == schema, (topic, ch)
            assert ch["encoding"] == ("json" if schema == "" else "protobuf"), (topic, ch)
        await client.subscribe(*CHANNELS)
        await client.pump(60)  # until the command closes the server
        return proc, client

    proc, client = asyncio.run(run())
    result, _ = finish(proc)
    grid = client.messages["/map"][-1]
    cols, rows, cells = grid_cells(grid)
    assert (cols, rows) == (32, 32)
    blocked = sum(1 for c in cells if c[:3] == (0, 0, 0))
    lines = (MAPS / MAP).read_text().splitlines()[4:]
    assert blocked == sum(row.count("@") + row.count("T") for row in lines)
    values = [painted(g) for g in client.messages["/q_values"]]
    assert len(values) >= 3, values
    assert values == sorted(values) and values[0] < values[-1], values
    assert any(painted(g) for g in client.messages["/tested"]) or result["lookahead_tested"] == 0
    episodes = client.messages["/episodes"]
    assert [e["episode"] for e in episodes] == sorted({e["episode"] for e in episodes})
    assert episodes[-1]["episode"] >= result["converged_at_episode"]
    assert {e["steps"] for e in episodes} <= set(result["episode_lengths"])
    assert poses_xy(client.messages["/plan"][-1]) == centres(result["path"])


def test_a_viewer_that_connects_while_the_command_holds_gets_the_map_values_and_plan_at_once():
    async def run():
        proc, port = start_plan("--live-hold", "30")
        line = ""
        while "holding" not in line:
            line = await asyncio.to_thread(proc.stderr.readline)
            assert line, "the command ended before holding"
        client = await LiveClient.connect(port)
        assert await client.until(lambda c: set(CHANNELS) <= set(c.channels), 10)
        t0 = time.time()
        await client.subscribe("/map", "/q_values", "/plan")
        got = await client.until(lambda c: all(c.messages.get(t) for t in ("/map", "/q_values", "/plan")), 5)
        took = time.time() - t0
        await client.close()
        proc.kill()
        out, _ = proc.communicate()
        return got, took, client, json.loads(out.splitlines()[0]) if out else None

    got, took, client, _ = asyncio.run(run())
    assert got, {t: len(m) for t, m in client.messages.items()}
    print(f"late viewer: map, values and plan {took * 1e3:.0f} ms after subscribing")
    assert painted(client.messages["/q_values"][-1]) > 0
    assert len(client.messages["/plan"][-1].poses) > 1


def test_experiment_live_shows_each_run_in_turn(tmp_path):
    (sx, sy), (gx, gy) = scen_query(MAP + ".scen", 5)

    async def run():
        proc = subprocess.Popen(
            [str(CLI_BIN), "experiment", "--map", str(MAPS / MAP), "--start", f"{sx},{sy}", "--goal", f"{gx},{gy}",
             "--methods", "tql,tql_rwkt", "--runs", "1", "--episodes", "30", "--out", str(tmp_path),
             "--json", "--live", "0", "--live-wait", "20", "--live-hold", "0.5"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        port = int(re.search(r":(\d+) ", proc.stderr.readline()).group(1))
        client = await LiveClient.connect(port)
        assert await client.until(lambda c: set(CHANNELS) <= set(c.channels), 10)
        await client.subscribe("/episodes", "/q_values")
        await client.pump(60)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        return client

    client = asyncio.run(run())
    runs = [e["run"] for e in client.messages["/episodes"]]
    assert runs[0] == "tql seed 1" and runs[-1] == "tql_rwkt seed 1", sorted(set(runs))
    assert len(client.messages["/q_values"]) >= 2


def test_a_port_in_use_is_a_clear_error_naming_it():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run([str(CLI_BIN), "plan", "--map", str(MAPS / MAP), "--scen",
                            str(MAPS / (MAP + ".scen")), "--query", "0", "--live", str(port)],
                           capture_output=True, text=True, timeout=30)
    assert r.returncode == 10, r
    assert f"127.0.0.1:{port}" in r.stderr and "in use" in r.stderr, r.stderr


def test_the_node_with_a_taken_foxglove_port_exits_naming_it(start_node):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        node = start_node("--ros-args", "-p", f"foxglove_port:={port}", ready=False)
        node.proc.wait(20)
    assert node.proc.returncode != 0
    assert any(f"127.0.0.1:{port}" in l and "in use" in l for l in node.lines), node.lines


# 12x12 at 0.1 m with a wall at x = 6 for y = 0..7, as in test_node_topics.
WALL = [(6, y) for y in range(8)]


async def _bad_clients(port):
    """Clients that misbehave: bytes that are no WebSocket, a handshake then junk, malformed JSON
    and unknown channels, and a frame cut off mid-message."""
    r, w = await asyncio.open_connection("127.0.0.1", port)
    w.write(b"\x00\xffnot http at all\r\n\r\n")
    await w.drain()
    w.close()
    client = await LiveClient.connect(port)
    await client.until(lambda c: c.channels, 5)
    for junk in ["{", "[]", '{"op":"subscribe","subscriptions":[{"id":1,"channelId":987654}]}',
                 '{"op":"unsubscribe","subscriptionIds":[55]}', '{"op":"nonsense"}']:
        await client.ws.send(junk)
    await client.ws.send(b"\x02\x00")
    await client.pump(0.5)
    await client.close()
    # A handshake, then half a frame, then gone.
    r, w = await asyncio.open_connection("127.0.0.1", port)
    w.write((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
             "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
             "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n").encode())
    await w.drain()
    await asyncio.wait_for(r.readuntil(b"\r\n\r\n"), 5)
    w.write(b"\x81\xfe\x10\x00\x01\x02\x03\x04{\"op\":")
    await w.drain()
    w.transport.abort()


def test_the_node_shows_map_learning_plan_status_and_robot_and_bad_clients_leave_it_planning(start_node, peer, domain):
    cyclone = CyclonePeer(domain)
    try:
        _node_view(start_node, peer, cyclone)
    finally:
        cyclone.close()


def _node_view(start_node, peer, cyclone):
    robot = [0.15, 0.15]  # cell (1, 1), driven by TF from the Cyclone peer
    cyclone.tf_broadcast(lambda: [transform("map", "base_link", robot[0], robot[1])])
    port = free_port()
    node = start_node("--ros-args", "-p", f"foxglove_port:={port}")
    node.wait_for(rf"live view: ws://127\.0\.0\.1:{port}")
    map_msg = grid_msg(12, 12, WALL)
    pub = peer.publisher(OccupancyGrid, "/map", LATCHED)
    plans = peer.collect(Path, "/plan", LATCHED)

    async def watch_and_plan():
        client = await LiveClient.connect(port)
        assert await client.until(lambda c: set(CHANNELS) <= set(c.channels), 10)
        await client.subscribe(*CHANNELS)
        await asyncio.to_thread(peer.send, node, OccupancyGrid, "/map", map_msg, r"map 12x12", 5, pub)
        assert await client.until(lambda c: c.messages.get("/map"), 10)
        await asyncio.to_thread(peer.send, node, PoseStamped, "/goal_pose", pose_stamped(1.05, 0.15),
                                r"new goal")
        ok = await client.until(lambda c: any(s.get("state") == 2 for s in c.messages.get("/planner_status", [])), 20)
        assert ok, client.messages.get("/planner_status")
        # The view shows TF once it has a map: wait for the robot at its start, then move it.
        at_start = lambda c: any(abs(m.transforms[0].translation.x - 0.15) < 1e-6 for m in c.messages.get("/tf", []))
        assert await client.until(at_start, 5)
        robot[0] = 0.45  # the robot moves three cells on
        await client.pump(1.5)
        return client

    client = asyncio.run(watch_and_plan())
    assert peer.spin_until(lambda: plans, 10)
    cols, rows, cells = grid_cells(client.messages["/map"][-1])
    assert (cols, rows) == (12, 12)
    assert sum(1 for c in cells if c[:3] == (0, 0, 0)) == len(WALL)
    assert painted(client.messages["/q_values"][-1]) > 0
    assert poses_xy(client.messages["/plan"][-1]) == [
        (round(p.pose.position.x, 6), round(p.pose.position.y, 6)) for p in plans[-1].poses]
    assert client.messages["/episodes"], "no episode lines"
    tf = client.messages["/tf"][-1].transforms[0]
    assert (tf.parent_frame_id, tf.child_frame_id) == ("map", "base_link")
    assert abs(tf.translation.x - 0.45) < 1e-6 and abs(tf.translation.y - 0.15) < 1e-6
    driven = poses_xy(client.messages["/driven"][-1])
    assert driven[0] == (0.15, 0.15) and driven[-1] == (0.45, 0.15), driven

    async def late_viewer():
        late = await LiveClient.connect(port)
        assert await late.until(lambda c: set(CHANNELS) <= set(c.channels), 10)
        await late.subscribe("/map", "/q_values", "/plan", "/planner_status")
        ok = await late.until(lambda c: all(c.messages.get(t) for t in
                                            ("/map", "/q_values", "/plan", "/planner_status")), 5)
        await late.close()
        return ok, late

    ok, late = asyncio.run(late_viewer())
    assert ok, {t: len(m) for t, m in late.messages.items()}
    assert poses_xy(late.messages["/plan"][-1]) == poses_xy(client.messages["/plan"][-1])
    assert late.messages["/planner_status"][-1]["state"] == 2

    asyncio.run(_bad_clients(port))
    assert node.alive()
    # Still planning: a second goal is learned and published.
    n = len(plans)
    peer.send(node, PoseStamped, "/goal_pose", pose_stamped(1.05, 1.05), r"new goal")
    assert peer.spin_until(lambda: len(plans) > n, 20), node.lines[-10:]
    assert node.alive()


def test_headless_chromium_draws_the_map_and_the_value_field_it_is_sent():
    from live.browser import Browser
    from PIL import Image
    import io

    proc, port = start_plan("--live-hold", "60")
    try:
        line = ""
        while "holding" not in line:
            line = proc.stderr.readline()
            assert line, "the command ended before holding"
        browser = Browser()
        try:
            page = ROOT / "tests" / "ros" / "live" / "live_page.html"
            title, png = asyncio.run(browser.screenshot(
                f"file://{page}#{port}",
                lambda t: t.startswith("drawn map=true") and "values=0 " not in t and "plan=0" not in t))
        finally:
            browser.close()
    finally:
        proc.kill()
        proc.communicate()
    shot = ROOT / "target" / "live_view.png"
    shot.write_bytes(png)
    assert title.startswith("drawn map=true"), title
    values = int(re.search(r"values=(\d+)", title).group(1))
    assert values > 0 and int(re.search(r"plan=(\d+)", title).group(1)) > 1, title
    img = Image.open(io.BytesIO(png)).convert("RGB")
    pixels = list(img.getdata())
    black = sum(1 for p in pixels if p == (0, 0, 0))
    white = sum(1 for p in pixels if min(p) >= 250)
    coloured = sum(1 for p in pixels if max(p) - min(p) > 60)
    # 32x32 cells drawn 16 px wide: the map's obstacles black, its unvisited free cells white,
    # the value field's cells in colour.
    assert black >= 16 * 16 * 20, (black, white, coloured)
    assert coloured >= 16 * 16 * 50, (black, white, coloured)
    print(f"screenshot {shot}: {black} black, {white} white, {coloured} coloured pixels; {title}")


def test_the_bundled_foxglove_layout_opens_only_channels_the_live_view_advertises():
    layout = json.loads((ROOT / "config" / "foxglove_layout.json").read_text())
    panels = layout["configById"]
    three_d = next(v for k, v in panels.items() if k.startswith("3D!"))
    named = set(three_d["topics"])
    plot = next(v for k, v in panels.items() if k.startswith("Plot!"))
    named |= {p["value"].split(".")[0] for p in plot["paths"]}
    named |= {v["topicPath"] for k, v in panels.items() if k.startswith("RawMessages!")}
    assert named <= set(CHANNELS), named - set(CHANNELS)
    assert {"/map", "/q_values", "/plan", "/episodes"} <= named
    assert set(json.dumps(layout["layout"]).split('"')) >= set(panels)
