#!/usr/bin/env bash
# The main job: set up, build, and serve the live simulation and the dashboard at
# http://127.0.0.1:8080 (extra arguments go to `auvtune serve`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/setup.sh
exec ./build/auvtune serve "$@"
