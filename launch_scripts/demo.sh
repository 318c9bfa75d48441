#!/usr/bin/env bash
# The simulated robot stack around tql_planner_node, in one command: a map server, a kinematic
# differential-drive robot, a Nav2-shaped navigator (compute_path_to_pose, replanning once a
# second and on map changes), an obstacle injector and a goal sender drive N goals with one
# obstacle put across the robot's path; a recorder keeps the node's outputs as a rosbag2 bag.
# Prints a table, writes DIR/summary.json, DIR/run.png and DIR/learning.png, and exits 0 when
# every goal was reached.
#
#   launch_scripts/demo.sh [--map YAML] [--goals N] [--seed N] [--out DIR] [--headless]
#                          [--start X,Y] [--speed M_PER_S] [--config PARAMS] [--managed]
#                          [--people N] [--on-map] [--fleet N]
#
# The planner plans on the global costmap of a costmap server (static and inflation layers, as
# Nav2 plans), so its paths keep the robot's radius and the inflation's costs off walls; the
# injected obstacle reaches it as a costmap_updates patch. --on-map plans on map_server's map
# instead, as before.
#
# --managed runs it Nav2's way: the node as planner_server (lifecycle: true, Nav2's
# nav2_params.yaml after PARAMS, whose section must then be `planner_server` or `/**`) planning
# on the global costmap of a costmap server (the injected obstacle arrives as a costmap_updates
# patch), brought up and bonded by a lifecycle manager. The robot's laser sees --people people
# (default 3, seeded by --seed; 0: none) walking at 1 m/s, and the costmap's obstacle layer
# sends what it marks and clears as costmap_updates patches, up to 5 a second.
#
# --fleet N runs one planner node for N robots (Nav2's multi-robot way: robot1, robot2, ...,
# `robot_namespaces`) on the costmap of the AWS small warehouse (unless --map): each robot a
# simulated robot and a navigator under its namespace (TF frames robotI/odom, robotI/base_link),
# each driving --goals goals (default 5) from station to station among 6 stations shared by the
# fleet, so that goals come back and the planner's cache of goals' values serves them. Prints the
# table per robot, the cache's hit rate and the planner's time against a fresh A* on the same
# requests; writes DIR/fleet_summary.json and DIR/fleet.png (each robot's driven paths).
#
# Without --headless, RViz is started with config/tql_planner.rviz when rviz2 is on the PATH.
# Sets up what it needs on first use (cargo build, .venv, the typed interfaces). Ctrl-C stops
# every part it started.
set -euo pipefail
CALLER=$PWD
cd "$(dirname "$0")/.."
ROOT=$PWD
# Paths given on the command line are relative to where demo.sh was started.
from_caller() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s' "$CALLER/$1" ;; esac; }

DEFAULT_MAP=$ROOT/config/maps/turtlebot3_world.yaml
MAP=$DEFAULT_MAP
GOALS=3
SEED=1
OUT=$ROOT/out/demo
HEADLESS=0
START=""
SPEED=0.5
CONFIG=$ROOT/config/tql_planner.yaml
usage() { sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-2}"; }
MANAGED=0
PEOPLE=3
COSTMAP=1
FLEET=0
GOALS_GIVEN=0
MAP_GIVEN=0
while [ $# -gt 0 ]; do
  case "$1" in
    --map) MAP=$(from_caller "${2:?--map needs a file}"); MAP_GIVEN=1; shift 2 ;;
    --goals) GOALS=${2:?--goals needs N}; GOALS_GIVEN=1; shift 2 ;;
    --seed) SEED=${2:?--seed needs N}; shift 2 ;;
    --out) OUT=$(from_caller "${2:?--out needs a directory}"); shift 2 ;;
    --start) START=${2:?--start needs X,Y}; shift 2 ;;
    --speed) SPEED=${2:?--speed needs m/s}; shift 2 ;;
    --config) CONFIG=$(from_caller "${2:?--config needs a file}"); shift 2 ;;
    --headless) HEADLESS=1; shift ;;
    --managed) MANAGED=1; shift ;;
    --people) PEOPLE=${2:?--people needs N}; shift 2 ;;
    --on-map) COSTMAP=0; shift ;;
    --fleet) FLEET=${2:?--fleet needs a number of robots}; shift 2 ;;
    -h|--help) usage 0 ;;
    *) echo "demo.sh: unknown argument '$1'" >&2; usage 2 ;;
  esac
done
case "$GOALS" in ''|*[!0-9]*|0) echo "demo.sh: --goals needs a whole number >= 1" >&2; exit 2 ;; esac
case "$SEED" in ''|*[!0-9]*) echo "demo.sh: --seed needs a whole number" >&2; exit 2 ;; esac
case "$PEOPLE" in ''|*[!0-9]*) echo "demo.sh: --people needs a whole number" >&2; exit 2 ;; esac
case "$FLEET" in ''|*[!0-9]*) echo "demo.sh: --fleet needs a number of robots (1 to 9)" >&2; exit 2 ;; esac
if [ "$FLEET" -gt 9 ]; then echo "demo.sh: --fleet needs a number of robots (1 to 9)" >&2; exit 2; fi
if [ "$FLEET" -gt 0 ]; then
  if [ "$MANAGED" = 1 ] || [ "$COSTMAP" = 0 ]; then
    echo "demo.sh: --fleet plans on the costmap, unmanaged; --managed and --on-map do not go with it" >&2; exit 2
  fi
  [ "$MAP_GIVEN" = 1 ] || MAP=$ROOT/config/maps/aws_small_warehouse_005.yaml
  [ "$GOALS_GIVEN" = 1 ] || GOALS=5
fi
[ -f "$MAP" ] || { echo "demo.sh: no map file '$MAP'" >&2; exit 2; }
if [ "$MANAGED" = 1 ] && [ "$COSTMAP" = 0 ]; then
  echo "demo.sh: --managed plans on the costmap (Nav2's way); --on-map does not go with it" >&2; exit 2
fi
[ -f "$CONFIG" ] || { echo "demo.sh: no parameters file '$CONFIG'" >&2; exit 2; }

step() { printf '\033[1m[%s] %s\033[0m\n' "$1" "$2"; }
t_start=$(date +%s)
step 1/5 "building tql_planner (cargo build --release)"
# The venv's downloads wait on the network, not the cores, and the interface packages' build
# fills the cores where cargo leaves them idle: both set up beside the build (their output in
# target/demo-setup.log, in a process group of their own), waited for in step 2; this project's
# package is built there too, without the node, whose binaries step 3 installs into it. At the
# lowest CPU priority: cargo's build is the longer path (the setup took 67-106 s beside it, the
# build 266-314 s), so the setup takes the cores cargo leaves idle rather than slowing it.
mkdir -p target
setsid nice -n 19 bash -c 'bash launch_scripts/setup_python.sh && bash launch_scripts/setup_interfaces.sh --messages-only' \
  > target/demo-setup.log 2>&1 &
VENV_PID=$!
# Stopped with the demo if it is stopped before step 2 (the stack's own traps come later).
trap 'kill -- "-$VENV_PID" 2>/dev/null || kill "$VENV_PID" 2>/dev/null || true' EXIT
# Under test.sh the binaries are built already (its `cargo test` build, TQL_PLANNER_PREBUILT=1):
# a `cargo build --bins` would compile the dependencies again with other features.
if [ "${TQL_PLANNER_PREBUILT:-0}" = 1 ] && [ -x target/release/tql_planner_node ] && [ -x target/release/tql_planner ]; then
  echo "using the binaries in target/release"
else
  # Without the `bags` feature: the demo reads no bag, and their C libraries are a seventh of a
  # fresh build (a later default `cargo build --release` adds them).
  cargo build --release --quiet --bins --no-default-features --features ros
fi
step 2/5 "Python peers in .venv (rclpy, Fast DDS, rosbags, matplotlib) and interface packages"
if ! wait "$VENV_PID"; then
  cat target/demo-setup.log >&2
  echo "demo.sh: setting up .venv or the interface packages failed (above)" >&2
  exit 1
fi
step 3/5 "typed ROS interfaces (nav2_msgs, tf2_msgs, tql_planner) in .venv/interfaces"
bash launch_scripts/setup_interfaces.sh
source launch_scripts/ros_env.sh
source launch_scripts/stack.sh

# Only a previous demo's output (or an empty directory) is replaced.
if [ -e "$OUT" ] && ! { [ -d "$OUT/logs" ] || [ -z "$(ls -A "$OUT" 2>/dev/null)" ]; }; then
  echo "demo.sh: $OUT exists and is not a demo output directory; choose another --out" >&2
  exit 2
fi
rm -rf "$OUT"
mkdir -p "$OUT/logs"
OUT=$(cd "$OUT" && pwd)
if [ -z "$START" ]; then
  if [ "$MAP" = "$DEFAULT_MAP" ]; then
    START=-2.0,-0.5  # where TurtleBot3's simulation spawns the robot in this world
  else
    START=$(stack_start_position "$MAP" demo.sh)
  fi
fi
SX=${START%,*}; SY=${START#*,}

stack_traps demo.sh
start() { stack_start "$@"; }

if [ "$FLEET" -gt 0 ]; then
  source launch_scripts/fleet.sh
  fleet_run
  exit $?
fi

step 4/5 "starting the stack on $MAP (logs in $OUT/logs)"
INJECT_AT=$(( (GOALS + 1) / 2 ))
if [ "$MANAGED" = 1 ]; then
  start node target/release/tql_planner_node --ros-args --params-file "$CONFIG" \
    --params-file "$ROOT/config/nav2/nav2_params.yaml" -r __node:=planner_server \
    -p lifecycle:=true -p map_topic:=global_costmap/costmap -r goal_pose:=tql_planner/goal_pose
elif [ "$COSTMAP" = 1 ]; then
  start node target/release/tql_planner_node --ros-args --params-file "$CONFIG" \
    -p map_topic:=global_costmap/costmap -r goal_pose:=tql_planner/goal_pose
else
  start node target/release/tql_planner_node --ros-args --params-file "$CONFIG" \
    -r goal_pose:=tql_planner/goal_pose
fi
cd launch_scripts
start recorder "$PY" recorder.py "$OUT/bag" plan planner_status q_value_markers map
start map_server "$PY" map_server.py "$MAP"
if [ "$MANAGED" = 1 ]; then
  # The laser (and the people it sees) feeds the costmap server's obstacle layer.
  start sim_robot "$PY" sim_robot.py --x "$SX" --y "$SY" --speed "$SPEED" --people "$PEOPLE" --seed "$SEED" \
    --save "$OUT"
else
  start sim_robot "$PY" sim_robot.py --x "$SX" --y "$SY" --speed "$SPEED" --scan-rate 0
fi
if [ "$COSTMAP" = 1 ]; then
  start navigator "$PY" navigator.py --record "$OUT/record.jsonl" --map-topic global_costmap/costmap
else
  start navigator "$PY" navigator.py --record "$OUT/record.jsonl"
fi
# The wall goes far enough ahead that the robot is not at it (nor, on the costmap, inside its
# inflation) by the time the planner has it.
# Under load the injector's pose and the map's way to the planner each lagged 0.15 s (a wall
# 0.4 m ahead of a robot at 1.5 m/s was under it by the replan); on the costmap (Nav2's way) the
# costmap server's patch and a replan refused for a late transform took 1.3 s. So: 0.6 s of
# driving ahead (at least 0.4 m), on the costmap 1.2 s (at least 0.9 m).
AHEAD=$(awk -v speed="$SPEED" -v costmap="$COSTMAP" 'BEGIN {
  least = costmap == 1 ? 0.9 : 0.4; ahead = (costmap == 1 ? 1.2 : 0.6) * speed
  if (ahead < least) ahead = least; printf "%.2f", ahead }')
start obstacle_injector "$PY" obstacle_injector.py --goal-index "$INJECT_AT" --ahead "$AHEAD" --save "$OUT"
if [ "$HEADLESS" = 0 ]; then
  if command -v rviz2 >/dev/null; then
    start rviz rviz2 -d "$ROOT/config/tql_planner.rviz"
  else
    echo "    (rviz2 is not on the PATH: running without RViz; --headless skips this check)"
  fi
fi
if [ "$MANAGED" = 1 ]; then
  start costmap_server "$PY" costmap_server.py --cli "$ROOT/target/release/tql_planner" --save "$OUT"
  start lifecycle_manager "$PY" lifecycle_manager.py planner_server
  stack_wait_active
elif [ "$COSTMAP" = 1 ]; then
  # No laser in this form (the robot's --scan-rate 0): the static and inflation layers only.
  start costmap_server "$PY" costmap_server.py --cli "$ROOT/target/release/tql_planner" --scan-topic "" \
    --save "$OUT"
fi
stack_wait_map
ok=0
if [ "$MANAGED" = 1 ]; then
  step 5/5 "driving $GOALS goals (seed $SEED) among $PEOPLE people, an obstacle on the way to goal $INJECT_AT"
else
  step 5/5 "driving $GOALS goals (seed $SEED), an obstacle on the way to goal $INJECT_AT"
fi
"$PY" goal_sender.py --random "$GOALS" --seed "$SEED" --timeout 120 || ok=$?
# A goal sender stopped by Ctrl-C exits 130 by itself, so bash does not run the INT trap.
[ "$ok" = 130 ] && stack_interrupted
# Close the bag before reading it.
kill -INT "${STACK_PIDS[1]}" 2>/dev/null || true
for _ in $(seq 50); do kill -0 "${STACK_PIDS[1]}" 2>/dev/null || break; sleep 0.1; done
cd "$ROOT"
report=0
MANAGED_REPORT=()
[ "$MANAGED" = 1 ] && MANAGED_REPORT=(--nav2-params "$ROOT/config/nav2/nav2_params.yaml")
(cd launch_scripts && "$PY" demo_report.py "$OUT" --map "$MAP" --cli "$ROOT/target/release/tql_planner" \
  --config "$CONFIG" --paper-config "$ROOT/config/paper.yaml" --seed "$SEED" \
  ${MANAGED_REPORT[@]+"${MANAGED_REPORT[@]}"}) || report=$?
echo "demo took $(( $(date +%s) - t_start )) s"
if [ "$ok" != 0 ] || [ "$report" != 0 ]; then
  echo "demo.sh: not every goal was reached on a valid path (see $OUT/logs)" >&2
  exit 1
fi
