#!/usr/bin/env bash
# Runs goal_sender.py with the project's rclpy (installs it into .venv on first use).
set -euo pipefail
cd "$(dirname "$0")/.."
bash launch_scripts/setup_python.sh
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
exec .venv/bin/python launch_scripts/goal_sender.py "$@"
