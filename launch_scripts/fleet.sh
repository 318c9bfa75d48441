# shellcheck shell=bash
# demo.sh --fleet N: one planner node for N namespaced robots. Sourced by demo.sh after its
# setup steps (it reads FLEET, MAP, GOALS, SEED, SPEED, CONFIG, ROOT, OUT and PY, and uses its
# `start`, `step` and the stack's waits); `fleet_run` returns 0 when every robot reached every
# goal on cost-optimal plans.

fleet_run() {
  local names=() i
  for i in $(seq "$FLEET"); do names+=("robot$i"); done
  local list
  list=$(IFS=,; echo "${names[*]}")
  # Each robot's start station and goals, drawn from stations the fleet shares.
  local plan
  plan=$(cd launch_scripts && "$PY" fleet_report.py stations "$MAP" --robots "$FLEET" --goals "$GOALS" \
    --seed "$SEED") || return 1
  mapfile -t LINES <<<"$plan"

  step 4/5 "starting one planner for $FLEET robots ($list) on $MAP (logs in $OUT/logs)"
  start node target/release/tql_planner_node --ros-args --params-file "$CONFIG" \
    -p map_topic:=global_costmap/costmap -p "robot_namespaces:=$list" -r goal_pose:=tql_planner/goal_pose
  cd launch_scripts
  start map_server "$PY" map_server.py "$MAP"
  for i in $(seq "$FLEET"); do
    local ns=robot$i line=${LINES[$((i - 1))]}
    local at=${line%% *}
    start "sim_robot$i" "$PY" sim_robot.py --ns "/$ns" --x "${at%,*}" --y "${at#*,}" --speed "$SPEED" \
      --scan-rate 0 --odom-frame "$ns/odom" --base-frame "$ns/base_link" --laser-frame "$ns/base_scan"
    start "navigator$i" "$PY" navigator.py --ns "/$ns" --base-frame "$ns/base_link" \
      --map-topic /global_costmap/costmap --clear-service /global_costmap/clear_entirely_global_costmap \
      --record "$OUT/$ns.jsonl"
  done
  # The static and inflation layers (no laser in the fleet demo).
  start costmap_server "$PY" costmap_server.py --cli "$ROOT/target/release/tql_planner" --scan-topic "" \
    --save "$OUT"
  stack_wait_map
  grep -h "fleet of" "$OUT/logs/node.log" | sed 's/^/    /' || true

  step 5/5 "driving $GOALS station-to-station goals with each of $FLEET robots (seed $SEED)"
  local senders=() ok=0
  for i in $(seq "$FLEET"); do
    local line=${LINES[$((i - 1))]} goals=() g
    # Each goal X,Y with a space in front: argparse would take "-1.2,3.4" for an option.
    for g in ${line#* }; do goals+=(" $g"); done
    "$PY" goal_sender.py --ns "/robot$i" --timeout 120 --sequence "${goals[@]}" \
      >"$OUT/logs/goals_robot$i.log" 2>&1 &
    senders+=($!)
  done
  for i in "${!senders[@]}"; do
    if ! wait "${senders[$i]}"; then
      ok=1
      echo "    robot$((i + 1)): $(tail -n 1 "$OUT/logs/goals_robot$((i + 1)).log")"
    fi
  done
  cd "$ROOT"
  local report=0
  (cd launch_scripts && "$PY" fleet_report.py report "$OUT" --map "$MAP" \
    --cli "$ROOT/target/release/tql_planner" --robots "$FLEET") || report=$?
  echo "demo took $(( $(date +%s) - t_start )) s"
  if [ "$ok" != 0 ] || [ "$report" != 0 ]; then
    echo "demo.sh: not every robot reached every goal on a cost-optimal plan (see $OUT/logs)" >&2
    return 1
  fi
}
