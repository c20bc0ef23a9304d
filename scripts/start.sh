#!/usr/bin/env bash
# The main job: set up, build, and compare both controllers on the paper's Table 4 scenario.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/setup.sh
exec ./build/auvtune compare --scenario paper-table4 "$@"
