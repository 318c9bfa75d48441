#!/usr/bin/env bash
# Runs the node's rclpy / Cyclone DDS tests (tests/ros) N times in a row with both cores loaded,
# and reports each test that failed in any run: a flaky test shows up here before CI meets it.
#
#   launch_scripts/stress_suite.sh N [--load burn|cargo|none] [--out DIR] [-- PYTEST_ARGS...]
#
# --load burn (default) keeps one busy loop per core running beside the tests; --load cargo
# rebuilds the crate from scratch in a loop (into target/stress_load); --load none runs unloaded.
# Each run's JUnit report is kept in DIR (default target/stress); exits 1 if any run failed.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 1 ] || usage
N=$1; shift
case "$N" in '' | *[!0-9]*) echo "stress_suite.sh: N must be a number of runs, not '$N'" >&2; exit 2 ;; esac
[ "$N" -ge 1 ] || { echo "stress_suite.sh: N must be at least 1" >&2; exit 2; }
LOAD=burn
OUT=target/stress
PYTEST_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --load) LOAD=${2:?--load needs burn, cargo or none}; shift 2 ;;
    --out) OUT=${2:?--out needs a directory}; shift 2 ;;
    --) shift; PYTEST_ARGS=("$@"); break ;;
    *) echo "stress_suite.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$LOAD" in burn | cargo | none) ;; *) echo "stress_suite.sh: --load takes burn, cargo or none" >&2; exit 2 ;; esac
[ ${#PYTEST_ARGS[@]} -gt 0 ] || PYTEST_ARGS=(tests/ros)

cargo build --release --bins
bash launch_scripts/setup_interfaces.sh >/dev/null
bash launch_scripts/setup_browser.sh
source launch_scripts/ros_env.sh
mkdir -p "$OUT"
rm -f "$OUT"/run_*.xml

LOADERS=()
stop_load() {
  trap - INT TERM EXIT
  for p in "${LOADERS[@]}"; do kill -- "-$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_load EXIT
trap 'stop_load; exit 130' INT TERM
cores=$(nproc)
case "$LOAD" in
  burn)
    for _ in $(seq "$cores"); do setsid bash -c 'while :; do :; done' & LOADERS+=($!); done ;;
  cargo)
    setsid bash -c 'while :; do
        cargo clean --release --target-dir target/stress_load -p tql_planner >/dev/null 2>&1
        cargo build --release --all-targets --target-dir target/stress_load >/dev/null 2>&1
      done' & LOADERS+=($!) ;;
esac
echo "stress_suite.sh: $N runs of ${PYTEST_ARGS[*]} under load '$LOAD' ($cores cores)"

failed_runs=0
for i in $(seq "$N"); do
  t0=$(date +%s)
  rc=0
  "$PY" -m pytest -p no:cacheprovider -q --junitxml="$OUT/run_$i.xml" "${PYTEST_ARGS[@]}" \
    >"$OUT/run_$i.log" 2>&1 || rc=$?
  echo "run $i/$N: exit $rc in $(( $(date +%s) - t0 )) s ($(tail -n 1 "$OUT/run_$i.log"))"
  [ "$rc" = 0 ] || failed_runs=$((failed_runs + 1))
done
stop_load

# Per-test failures over all runs, from the JUnit reports.
"$PY" - "$OUT" "$N" <<'EOF'
import pathlib, sys, xml.etree.ElementTree as ET
out, n = pathlib.Path(sys.argv[1]), int(sys.argv[2])
failures = {}
for i in range(1, n + 1):
    report = out / f"run_{i}.xml"
    if not report.exists():
        failures.setdefault("(no report: pytest did not run)", []).append(i)
        continue
    for case in ET.parse(report).getroot().iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            failures.setdefault(f"{case.get('classname')}::{case.get('name')}", []).append(i)
if failures:
    print("failed tests (runs):")
    for name, runs in sorted(failures.items()):
        print(f"  {name}: {len(runs)}/{n} (runs {', '.join(map(str, runs))})")
else:
    print(f"no test failed in {n} runs")
EOF
echo "logs and reports in $OUT"
[ "$failed_runs" = 0 ]
