#!/usr/bin/env bash
# The main job on the bundled default: tql_planner_node on the TurtleBot3 world map, which it
# loads and publishes on /map itself. Send it goals from RViz ("2D Goal Pose") or with
#   launch_scripts/goal_sender.sh 0.5 0.5 --start -2.0 -0.5
# Extra arguments go to the node (e.g. --ros-args -p method:=tql). Ctrl-C stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin tql_planner_node
exec target/release/tql_planner_node --ros-args \
  --params-file config/tql_planner.yaml \
  -p map_yaml:=config/maps/turtlebot3_world.yaml "$@"
