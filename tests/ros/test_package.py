"""The colcon package: built by launch_scripts/setup_interfaces.sh with `colcon build` from the
root package.xml and CMakeLists.txt, it is found through the ament index as `ros2 run` finds it,
and the node it installed runs with the parameters file it installed."""
import os
import pathlib
import subprocess
import time

from ament_index_python.packages import get_package_prefix, get_package_share_directory


def test_ros2_run_finds_the_installed_node_and_it_starts(domain):
    prefix = pathlib.Path(get_package_prefix("tql_planner"))
    exe = prefix / "lib" / "tql_planner" / "tql_planner_node"  # where `ros2 run` looks
    assert os.access(exe, os.X_OK), exe
    params = pathlib.Path(get_package_share_directory("tql_planner")) / "config" / "tql_planner.yaml"
    assert params.is_file()
    proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(params)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)))
    try:
        deadline = time.time() + 15
        line = ""
        while time.time() < deadline and "ready" not in line:
            line = proc.stderr.readline()
        assert "ready" in line and "method tql_rwkt" in line, line
    finally:
        proc.terminate()
        proc.wait(10)
