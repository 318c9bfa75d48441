#!/usr/bin/env bash
# The planner without ROS: learn one query of the bundled Moving AI map random-32-32-10 with
# TQL-RWKT and report it against A*. Extra arguments go to `tql_planner plan` (e.g. --json).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin tql_planner
exec target/release/tql_planner plan \
  --map config/maps/random-32-32-10.map \
  --scen config/maps/random-32-32-10.map.scen --query 1 "$@"
