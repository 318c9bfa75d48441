#!/usr/bin/env bash
# Builds the ROS 2 interface packages the typed rclpy peers use, from PyPI wheels (no ROS
# install): this project's own package (the root CMakeLists.txt: tql_planner/msg/PlannerStatus,
# and the node installed as a ROS package) and the official nav2_msgs ComputePathToPose and
# tf2_msgs TFMessage definitions in tests/ros/interfaces. Cached in .venv/interfaces: rebuilt only
# when a definition or build file changes. Writes .venv/interfaces/env.sh to source.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
bash launch_scripts/setup_python.sh
W=$ROOT/.venv/interfaces
INSTALL=$W/install
stamp=$W/.inputs.sha
want=$(cat CMakeLists.txt package.xml msg/*.msg \
  tests/ros/interfaces/*/CMakeLists.txt tests/ros/interfaces/*/package.xml \
  tests/ros/interfaces/*/*/* | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -f "$W/env.sh" ]; then
  exit 0
fi
echo "building ROS 2 interfaces into .venv/interfaces (once) ..." >&2
t0=$(date +%s)
rm -rf "$W"
mkdir -p "$W"
VENV=$ROOT/.venv
# The message wheels' *__rosidl_generator_pyExport.cmake name the include directories of the
# machine that built them; point them at this venv's own.
PYINC=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NPINC=$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')
{ grep -l '/opt/python/cp311-cp311' "$VENV"/share/*/cmake/*.cmake 2>/dev/null || true; } | xargs -r sed -i \
  -e "s#/opt/python/cp311-cp311/include/python3.11#$PYINC#g" \
  -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$NPINC#g"
export PATH=$VENV/bin:$PATH
export AMENT_PREFIX_PATH=$INSTALL:$VENV CMAKE_PREFIX_PATH=$INSTALL:$VENV
build() { # name, source dir, extra cmake flags...
  local name=$1 src=$2; shift 2
  local b=$W/build/$name
  mkdir -p "$b"
  if ! { cmake -S "$src" -B "$b" -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
           -DCMAKE_INSTALL_PREFIX="$INSTALL" -DPython3_EXECUTABLE="$VENV/bin/python" "$@" \
         && cmake --build "$b" && cmake --install "$b"; } > "$b/build.log" 2>&1; then
    echo "building $name failed; see $b/build.log" >&2
    tail -n 30 "$b/build.log" >&2
    exit 1
  fi
}
build tf2_msgs tests/ros/interfaces/tf2_msgs
build nav2_msgs tests/ros/interfaces/nav2_msgs
# CMake refuses include directories inside the source tree, and .venv is inside it: configure
# from a staging directory that links the package files, with the crate itself named.
stage=$W/src/tql_planner
mkdir -p "$stage"
ln -sfn "$ROOT/CMakeLists.txt" "$stage/CMakeLists.txt"
ln -sfn "$ROOT/package.xml" "$stage/package.xml"
ln -sfn "$ROOT/msg" "$stage/msg"
build tql_planner "$stage" -DTQL_PLANNER_SOURCE_DIR="$ROOT" -DTQL_PLANNER_CARGO_TARGET_DIR="$ROOT/target"
cat > "$W/env.sh" <<EOS
export AMENT_PREFIX_PATH=$INSTALL:$VENV\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}
export PYTHONPATH=$INSTALL/lib/python3.11/site-packages\${PYTHONPATH:+:\$PYTHONPATH}
export LD_LIBRARY_PATH=$INSTALL/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}
EOS
echo "$want" > "$stamp"
echo "interfaces built in $(( $(date +%s) - t0 )) s" >&2
