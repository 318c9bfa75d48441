#!/usr/bin/env bash
# Builds, with colcon and the rosidl generators from PyPI wheels (no ROS install), the ROS 2
# packages the typed rclpy peers use: this project's own (the root package.xml and CMakeLists.txt:
# tql_planner/msg/PlannerStatus, and the node installed as lib/tql_planner/tql_planner_node) and
# the official nav2_msgs, tf2_msgs, map_msgs, bond and geographic_msgs definitions in
# tests/ros/interfaces. Cached in .venv/interfaces: rebuilt only when a definition or build file
# changes. Writes .venv/interfaces/env.sh to source.
#
#   setup_interfaces.sh [--all] [--messages-only]
#
# --all (test.sh) also builds the nav2_msgs interfaces only Nav2's BasicNavigator imports
# (tests/ros/test_basic_navigator.py): most of the build's time, which the demo does without; a
# build with them serves both. --messages-only builds the interface packages and this project's
# package without the node (its message and parameters), so that it can run beside the cargo
# build; a later call without it installs the binaries cargo built, as colcon's install would.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
ALL=0
MESSAGES_ONLY=0
for arg in "$@"; do
  case "$arg" in
    --all) ALL=1 ;;
    --messages-only) MESSAGES_ONLY=1 ;;
    *) echo "setup_interfaces.sh: unknown argument '$arg' (--all, --messages-only)" >&2; exit 2 ;;
  esac
done
bash launch_scripts/setup_python.sh
W=$ROOT/.venv/interfaces
INSTALL=$W/install
# Two steps, each cached by what it is built from: the interface packages of tests/ros/interfaces,
# then this project's package (its message and the node), which needs them. --messages-only
# (test.sh and demo.sh start it beside their Rust build) builds the package without the node.
msgs_stamp=$W/.messages.sha
pkg_stamp=$W/.package.sha
msgs_want=$(cat launch_scripts/setup_interfaces.sh tests/ros/interfaces/*.cmake \
  tests/ros/interfaces/*/CMakeLists.txt tests/ros/interfaces/*/package.xml \
  tests/ros/interfaces/*/*/* | sha256sum | cut -d' ' -f1)
pkg_want=$(cat launch_scripts/setup_interfaces.sh CMakeLists.txt package.xml msg/*.msg | sha256sum | cut -d' ' -f1)
# The messages' stamp's second word says whether they have BasicNavigator's interfaces too.
have=$(cat "$msgs_stamp" 2>/dev/null || true)
msgs_ok=0
if [ "$have" = "$msgs_want all" ] || { [ "$ALL" = 0 ] && [ "$have" = "$msgs_want min" ]; }; then
  msgs_ok=1
fi
pkg_ok=0
if [ -f "$W/env.sh" ] && [ "$(cat "$pkg_stamp" 2>/dev/null || true)" = "$pkg_want" ]; then
  pkg_ok=1
fi
if [ "$msgs_ok" = 1 ] && [ "$pkg_ok" = 1 ] && [ "$MESSAGES_ONLY" = 1 ]; then
  exit 0
fi
# Whether cargo has built both binaries.
binaries_built() { [ -x target/release/tql_planner_node ] && [ -x target/release/tql_planner ]; }
if [ "$msgs_ok" = 1 ] && [ "$pkg_ok" = 1 ] && binaries_built; then
  # Interfaces unchanged: install the node as colcon's install step would.
  mkdir -p "$INSTALL/lib/tql_planner"
  for bin in tql_planner_node tql_planner; do
    # Into place by a rename: two demos started at once may both refresh it.
    install -m 755 "target/release/$bin" "$INSTALL/lib/tql_planner/.$bin.$$"
    mv -f "$INSTALL/lib/tql_planner/.$bin.$$" "$INSTALL/lib/tql_planner/$bin"
  done
  exit 0
fi
t0=$(date +%s)
VENV=$ROOT/.venv
mkdir -p "$W"
touch "$ROOT/.venv/COLCON_IGNORE"  # a workspace that holds this clone must not see the venv
# The message wheels' *__rosidl_generator_pyExport.cmake name the include directories of the
# machine that built them; point them at this venv's own.
PYINC=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NPINC=$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')
{ grep -l '/opt/python/cp311-cp311' "$VENV"/share/*/cmake/*.cmake 2>/dev/null || true; } | xargs -r sed -i \
  -e "s#/opt/python/cp311-cp311/include/python3.11#$PYINC#g" \
  -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$NPINC#g"
export PATH=$VENV/bin:$PATH
export AMENT_PREFIX_PATH=$INSTALL:$VENV CMAKE_PREFIX_PATH=$INSTALL:$VENV
# nav2_msgs' CMakeLists.txt takes the extra interfaces with this option (geographic_msgs, two
# messages, is built either way: nav2_msgs' package.xml names it).
TQL_BASIC_NAVIGATOR=$([ "$ALL" = 1 ] && echo ON || echo OFF)
# A colcon build, as in a ROS 2 workspace: dependencies ordered from package.xml, one merged
# install prefix; the packages are found under the --base-paths given.
colcon_build() {
  (cd "$W" && colcon --log-base "$W/log" build --merge-install \
    --build-base "$W/build" --install-base "$INSTALL" \
    --event-handlers console_direct- console_stderr- "$@") >> "$W/build.log" 2>&1 || {
    echo "colcon build failed; see .venv/interfaces/build.log" >&2
    tail -n 40 "$W/build.log" >&2
    exit 1
  }
}
if [ "$msgs_ok" = 0 ]; then
  echo "building ROS 2 interfaces into .venv/interfaces (once) ..." >&2
  rm -rf "$W"
  mkdir -p "$W"
  colcon_build --base-paths "$ROOT/tests/ros/interfaces" \
    --cmake-args -G Ninja -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
      -DTQL_BASIC_NAVIGATOR="$TQL_BASIC_NAVIGATOR"
  echo "$msgs_want $([ "$ALL" = 1 ] && echo all || echo min)" > "$msgs_stamp"
  echo "interface packages built in $(( $(date +%s) - t0 )) s" >&2
  pkg_ok=0
fi
# CMake refuses include directories inside the source tree, and .venv is inside it: the package
# is built from a staging directory that links its files, with the crate itself named.
stage=$W/src/tql_planner
mkdir -p "$stage"
ln -sfn "$ROOT/CMakeLists.txt" "$stage/CMakeLists.txt"
ln -sfn "$ROOT/package.xml" "$stage/package.xml"
ln -sfn "$ROOT/msg" "$stage/msg"
# With TQL_PLANNER_PREBUILT=1 (test.sh, after its `cargo test` build) the binaries in
# target/release are installed as they are, not built again; otherwise cargo reuses target/.
# With --messages-only the node is left out (-DTQL_PLANNER_BUILD_NODE=OFF), installed by a later
# call.
PREBUILT=()
if [ "$MESSAGES_ONLY" = 1 ]; then
  PREBUILT=(-DTQL_PLANNER_BUILD_NODE=OFF)
elif [ "${TQL_PLANNER_PREBUILT:-0}" = 1 ] && binaries_built; then
  PREBUILT=(-DTQL_PLANNER_PREBUILT_BIN_DIR="$ROOT/target/release")
fi
rm -rf "$W/build/tql_planner"
colcon_build --base-paths "$W/src" \
  --cmake-args -G Ninja -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
    -DTQL_PLANNER_SOURCE_DIR="$ROOT" -DTQL_PLANNER_CARGO_TARGET_DIR="$ROOT/target" \
    "${PREBUILT[@]}"
cat > "$W/env.sh" <<EOS
export AMENT_PREFIX_PATH=$INSTALL:$VENV\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}
export PYTHONPATH=$INSTALL/lib/python3.11/site-packages\${PYTHONPATH:+:\$PYTHONPATH}
export LD_LIBRARY_PATH=$INSTALL/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}
EOS
echo "$pkg_want" > "$pkg_stamp"
echo "interfaces ready in $(( $(date +%s) - t0 )) s" >&2
