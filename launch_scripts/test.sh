#!/usr/bin/env bash
# Runs every test: formatting and lints, the core without ROS, the Rust unit and integration
# tests, the independent map-count check, and the node's tests against real rclpy (Fast DDS) and
# Cyclone DDS peers (installed into .venv by setup_python.sh, with typed interfaces built by
# setup_interfaces.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

# Each phase's wall time goes to stderr, so a slow run says where its time went.
T_START=$(date +%s)
T_LAST=$T_START
phase_done() {
  local now
  now=$(date +%s)
  echo "test.sh: $1 took $((now - T_LAST)) s ($((now - T_START)) s in all)" >&2
  T_LAST=$now
}

# The venv, the browser and the interface packages the rclpy peers use run beside the Rust phases
# (their output in target/test-setup.log): the downloads wait on the network, and the interface
# build fills the cores where cargo leaves them idle. They are waited for before the DDS tests;
# this project's package is built there too, without the node, whose binaries are installed
# into it after cargo's build. At the lowest CPU priority: the release build is the longer path,
# and the setup fills the cores it leaves idle.
mkdir -p target
( renice -n 19 -p "$BASHPID" > /dev/null || true
  bash launch_scripts/setup_python.sh && bash launch_scripts/setup_browser.sh &&
  bash launch_scripts/setup_interfaces.sh --all --messages-only ) > target/test-setup.log 2>&1 &
SETUP_PID=$!

cargo fmt --all -- --check
phase_done "fmt"
# One release build for the tests and the binaries: `cargo test` builds the binaries too (the
# integration tests run them), with the dependencies' features unified with the dev-dependencies'
# as a separate `cargo build --bins` would not, which made it compile them twice.
cargo test --release --no-run
phase_done "the release build of the binaries and tests"

# .venv (setup_python.sh) and Debian's Chromium (setup_browser.sh, for the live view's browser
# test), started above; then the typed interfaces the rclpy peers use (our PlannerStatus,
# nav2_msgs, tf2_msgs, ..., and with --all those BasicNavigator imports), built once with the
# root CMakeLists.txt and cached.
if ! wait "$SETUP_PID"; then
  cat target/test-setup.log >&2
  echo "test.sh: setting up the venv, the browser or the interface packages failed (above)" >&2
  exit 1
fi
TQL_PLANNER_PREBUILT=1 bash launch_scripts/setup_interfaces.sh --all
phase_done "the venv, interfaces and browser"
source .venv/interfaces/env.sh
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# The demo tests use the binaries built above, as they are.
export TQL_PLANNER_PREBUILT=1
# One test at a time: two at a time (`-n 2`, pytest-xdist, each test in its own domain) took
# 104-165 s instead of 281 s, but failed now and then (a Cyclone DDS participant that would not
# start, a goal unanswered, the flood test's memory), so it waits until those are understood.
# The map-count check, the Rust tests (built above), the lints, the core's build without ROS and
# the demo's without bags (check builds, CPU-bound) run beside the DDS tests (mostly waiting on discovery, sockets and
# the node), at the lowest CPU priority so the tests keep the cores they ask for; their output
# is in target/test-rust.log. Run first, they held the cores alone for 200-300 s of a fresh
# clone's run. The DDS tests pass under a full rebuild beside them
# (launch_scripts/stress_suite.sh --load cargo).
( nice -n 19 python3 tests/tools/map_counts.py --check target/release/tql_planner config/maps/*.yaml config/maps/*.map &&
  nice -n 19 cargo test --release &&
  nice -n 19 cargo clippy --release --all-targets -- -D warnings &&
  nice -n 19 cargo check --release --no-default-features --all-targets &&
  nice -n 19 cargo check --release --no-default-features --features ros --lib --bins ) > target/test-rust.log 2>&1 &
LINTS_PID=$!
DDS_RC=0
.venv/bin/python -m pytest -p no:cacheprovider -q tests/ros || DDS_RC=$?
phase_done "the rclpy and Cyclone DDS tests"
LINTS_RC=0
wait "$LINTS_PID" || LINTS_RC=$?
phase_done "the map counts, cargo test, the lints and the core without ROS (beside the DDS tests)"
if [ "$LINTS_RC" != 0 ]; then
  cat target/test-rust.log >&2
  echo "test.sh: the map-count check, cargo test, cargo clippy or the build without ROS failed (above)" >&2
else
  grep "^test result:" target/test-rust.log | awk '{p += $4; f += $6} END {print "test.sh: cargo test: " p " passed, " f " failed"}' >&2
fi
[ "$DDS_RC" = 0 ] && [ "$LINTS_RC" = 0 ]
