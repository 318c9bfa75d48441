#!/usr/bin/env bash
# Runs every test: formatting and lints, the core without ROS, the Rust unit and integration
# tests, the independent map-count check, and the node's tests against real rclpy (Fast DDS) and
# Cyclone DDS peers (installed into .venv by setup_python.sh, with typed interfaces built by
# setup_interfaces.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
cargo check --release --no-default-features --all-targets
cargo build --release --bins
python3 tests/tools/map_counts.py --check target/release/tql_planner config/maps/*.yaml config/maps/*.map
cargo test --release

# .venv (setup_python.sh) and the typed interfaces the rclpy peers use (our PlannerStatus,
# nav2_msgs ComputePathToPose, tf2_msgs), built once with the root CMakeLists.txt and cached.
bash launch_scripts/setup_interfaces.sh
source .venv/interfaces/env.sh
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
.venv/bin/python -m pytest -p no:cacheprovider -q tests/ros
