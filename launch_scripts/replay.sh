#!/usr/bin/env bash
# Plays a rosbag2 bag into the running tql_planner_node over DDS, like `ros2 bag play`, and with
# --record keeps what the node answers (plan, planner_status, q_value_markers, with the inputs
# played) in a new bag; check it with launch_scripts/check_bag.py OUT.
#
#   launch_scripts/replay.sh BAG [--rate R] [--clock] [--record OUT] [--storage mcap|sqlite3]
#
# With --clock the node should run with use_sim_time:=true, so that TF is looked up at the
# bag's time. Ctrl-C stops the player and closes the recorded bag.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
[ $# -ge 1 ] || { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
BAG=$1; shift
PLAY=()
RECORD=""
STORAGE=mcap
while [ $# -gt 0 ]; do
  case "$1" in
    --rate) PLAY+=(--rate "${2:?--rate needs a number}"); shift 2 ;;
    --clock) PLAY+=(--clock); shift ;;
    --record) RECORD=${2:?--record needs a directory}; shift 2 ;;
    --storage) STORAGE=${2:?--storage needs mcap or sqlite3}; shift 2 ;;
    *) echo "replay.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -e "$BAG" ] || { echo "replay.sh: no bag at '$BAG'" >&2; exit 2; }
BAG=$(cd "$(dirname "$BAG")" && pwd)/$(basename "$BAG")
[ -z "$RECORD" ] || case "$RECORD" in /*) ;; *) RECORD=$ROOT/$RECORD ;; esac
bash launch_scripts/setup_python.sh
bash launch_scripts/setup_interfaces.sh >/dev/null
source launch_scripts/ros_env.sh
cd launch_scripts
rec=""
cleanup() {
  trap - INT TERM EXIT
  [ -z "$rec" ] || { kill -INT "$rec" 2>/dev/null || true; wait "$rec" 2>/dev/null || true; }
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT TERM
INPUTS=(map goal_pose initialpose tf tf_static)
if [ -n "$RECORD" ]; then
  "$PY" recorder.py "$RECORD" --storage "$STORAGE" plan planner_status q_value_markers "${INPUTS[@]}" &
  rec=$!
  # The player starts only once the recorder subscribes to every input topic it plays.
  PLAY+=(--recorder-topics "$(IFS=,; echo "${INPUTS[*]}")")
fi
status=0
"$PY" replay.py "$BAG" "${PLAY[@]}" || status=$?
cleanup
exit $status
