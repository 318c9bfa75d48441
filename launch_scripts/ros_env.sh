# Sourced from the repository root by the scripts that run ROS peers (after setup_python.sh and
# setup_interfaces.sh): the typed interfaces' environment, Fast DDS, and $PY, the venv's Python.
set +u
source .venv/interfaces/env.sh
set -u
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
export PYTHONUNBUFFERED=1
PY=$PWD/.venv/bin/python
