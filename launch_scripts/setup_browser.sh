#!/usr/bin/env bash
# Installs Debian's Chromium for the live view's browser test (tests/ros/test_live_view.py), when
# it is not there yet. Needs root (or sudo) for apt-get; does nothing when chromium is installed.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
  exit 0
fi
SUDO=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || {
    echo "setup_browser.sh: chromium is missing and installing it needs root: apt-get install chromium" >&2
    exit 1
  }
  SUDO=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
echo "setup_browser.sh: installing Debian's chromium (for the live view's browser test)" >&2
if ! "${SUDO[@]}" apt-get install -y --no-install-recommends chromium >/dev/null; then
  "${SUDO[@]}" apt-get update >/dev/null
  "${SUDO[@]}" apt-get install -y --no-install-recommends chromium >/dev/null
fi
command -v chromium >/dev/null 2>&1 || { echo "setup_browser.sh: chromium did not install" >&2; exit 1; }
