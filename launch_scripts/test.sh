#!/usr/bin/env bash
# Runs every test: formatting and lints, the Rust unit and integration tests, and the
# independent map-count check (Python standard library only).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
cargo build --release --bins
python3 tests/tools/map_counts.py --check target/release/tql_planner config/maps/*.yaml config/maps/*.map
cargo test --release
