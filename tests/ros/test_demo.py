"""The simulated robot stack of launch_scripts/demo.sh, run for real in a shorter form: the
node planning on a costmap server's global costmap (static and inflation layers), map server,
kinematic robot, navigator, obstacle injector, goal sender and recorder; under Nav2's way also the
costmap's obstacle layer fed by the laser (people walking) and the lifecycle manager."""
import json
import os
import signal
import subprocess
import time

from conftest import ROOT


def test_demo_reaches_every_goal_and_replans_around_the_injected_obstacle(domain, tmp_path):
    out = tmp_path / "demo"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    run = subprocess.Popen(["bash", str(ROOT / "launch_scripts" / "demo.sh"), "--headless", "--goals", "2",
                            "--speed", "1.5", "--seed", "1", "--out", str(out)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    run.stdout, run.stderr = run.communicate(timeout=300)
    print(run.stdout[-3000:])
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    goals = summary["goals"]
    assert len(goals) == 2 and all(g["arrived"] for g in goals), goals
    # Every plan of the run was checked against the map in force (valid moves through free
    # cells from the robot to the goal; after the injection, none through the new obstacle).
    assert summary["problems"] == []
    for g in goals:
        assert g["path_length"] == g["optimal_length"] > 0, g
        assert g["path_cost_m"] == g["optimal_cost_m"] > 0, g  # cost-optimal, in metres
    replanned = [g for g in goals if g["replanned"]]
    assert len(replanned) == 1 and summary["obstacle"]["cells"], goals
    r = replanned[0]
    # The replan learns from the kept table with formula 5 and is optimal on the changed map.
    # The demo plans on the costmap, where the goal-rooted layer repairs the values and the path
    # is read out of it (0 episodes); it must never take more episodes than a fresh learner.
    assert r["replan_path_length"] == r["replan_optimal_length"] == r["cold_path_length"], r
    assert 0 <= r["replan_episodes"] <= r["cold_episodes"], r
    for png in ("run.png", "learning.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "bag" / "metadata.yaml").exists()
    assert_nothing_left(run.pid)


def test_the_demo_with_people_run_nav2s_way_reaches_every_goal_replanning_on_costmap_patches(domain, tmp_path):
    # demo.sh --managed: the node as planner_server (lifecycle, Nav2's nav2_params.yaml) on the
    # global costmap of launch_scripts/costmap_server.py, brought up and bonded by
    # launch_scripts/lifecycle_manager.py; the injected wall reaches it as a costmap_updates patch,
    # and so, up to 5 times a second, what the robot's laser sees of 3 people walking about.
    out = tmp_path / "demo"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    run = subprocess.Popen(["bash", str(ROOT / "launch_scripts" / "demo.sh"), "--headless", "--managed",
                            "--goals", "2", "--speed", "1.0", "--seed", "1", "--out", str(out)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    run.stdout, run.stderr = run.communicate(timeout=300)
    print(run.stdout[-3000:])
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "managed nodes are active (bring-up" in run.stdout
    assert "among 3 people" in run.stdout
    summary = json.loads((out / "summary.json").read_text())
    goals = summary["goals"]
    assert len(goals) == 2 and all(g["arrived"] for g in goals), goals
    assert summary["problems"] == []
    # Optimal on the costmap the planner had (its own tuned A* on the same grid).
    for g in goals:
        assert g["path_cost_m"] == g["optimal_cost_m"] > 0, g
    assert len([g for g in goals if g["replanned"]]) == 1, goals  # the wall's replan
    # Every goal was replanned from the moving robot (1 Hz and on costmap changes) and the table
    # has those replans' times beside fresh plans on the costmap each of them had.
    for g in goals:
        assert g["replans"] >= 1 and g["replans_ms_median"] is not None, g
        assert g["fresh_samples"] >= 1 and g["fresh_ms_median"] is not None, g
    assert "replans ms med/p95" in run.stdout
    node_log = (out / "logs" / "node.log").read_text()
    assert "bond 'planner_server': formed with the lifecycle manager" in node_log
    assert "lifecycle: inactive -> active" in node_log
    patch = (out / "logs" / "costmap_server.log").read_text()
    assert "costmap update:" in patch and "map update:" in node_log, node_log[-2000:]
    assert "from the map" in patch and "from the scan" in patch, patch[-2000:]
    assert len((out / "people.jsonl").read_text().splitlines()) > 10
    assert "managed nodes have been shut down" in (out / "logs" / "lifecycle_manager.log").read_text()
    assert_nothing_left(run.pid)


def assert_nothing_left(group):
    """No process of the demo's process group (the node and every part) is still running, within
    5 s of the demo's exit (a part may still be closing)."""
    deadline = time.time() + 5.0
    while True:
        left = subprocess.run(["pgrep", "-a", "-g", str(group)], capture_output=True, text=True)
        if not left.stdout.strip() or time.time() > deadline:
            break
        time.sleep(0.1)
    assert left.stdout.strip() == "", left.stdout


def test_ctrl_c_stops_the_demo_and_every_part_it_started(domain, tmp_path):
    out = tmp_path / "demo"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    run = subprocess.Popen(["bash", str(ROOT / "launch_scripts" / "demo.sh"), "--headless", "--out", str(out)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           start_new_session=True)
    seen = []
    for line in run.stdout:
        seen.append(line)
        if line.startswith("goal 1/"):
            break
    time.sleep(1.0)  # the robot is driving
    os.killpg(run.pid, signal.SIGINT)  # as a terminal's Ctrl-C does: the whole foreground group
    rest, _ = run.communicate(timeout=30)
    assert run.returncode == 130, "".join(seen) + rest
    assert "interrupted, stopping the stack" in rest
    assert_nothing_left(run.pid)


def test_the_rviz_config_shows_the_topics_the_stack_publishes():
    import yaml

    view = yaml.safe_load((ROOT / "config" / "tql_planner.rviz").read_text())["Visualization Manager"]
    topics = {d["Topic"]["Value"] for d in view["Displays"] if "Topic" in d}
    assert topics == {"/map", "/plan", "/q_value_markers", "/cmd_path", "/odom"}
    goal_tool = [t for t in view["Tools"] if t["Class"] == "rviz_default_plugins/SetGoal"]
    assert goal_tool[0]["Topic"]["Value"] == "/goal_pose"  # the navigator takes goals there
    assert view["Global Options"]["Fixed Frame"] == "map"
