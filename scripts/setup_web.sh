#!/usr/bin/env bash
# The web dashboard's set-up: Node packages from the lockfile and the Vite build into web/dist.
# Sourced by setup.sh after the C++ build. (Filled in by the dashboard's issue.)
set -euo pipefail
