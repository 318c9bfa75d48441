#!/usr/bin/env bash
# The main job on the bundled default: learn a path with TQL-RWKT on the Moving AI map
# random-32-32-10 (query 1 of its scenario file) and report it against A*.
# Extra arguments are passed to `tql_planner plan` (e.g. --method tql --json).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin tql_planner
exec target/release/tql_planner plan \
  --map config/maps/random-32-32-10.map \
  --scen config/maps/random-32-32-10.map.scen --query 1 "$@"
