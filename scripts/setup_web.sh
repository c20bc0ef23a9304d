#!/usr/bin/env bash
# The web dashboard's set-up: Node.js, npm and Chromium from Debian where missing, the Node
# packages from web/package-lock.json (npm ci, only when node_modules is missing or older than
# the lock; likewise tests/mcap/'s and tests/foxglove_ws/'s), and the Vite build into web/dist
# (only when a source is newer than the build).
# Sourced by setup.sh from the repository root after the C++ build; quiet when nothing changes.
set -euo pipefail

auvtune_setup_web() {
  local root
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  local web="$root/web"

  # Debian's packages, only those missing. Node.js may come from another apt source that
  # bundles npm (NodeSource's nodejs); then a working node and npm count as installed.
  local wanted=() p
  for p in nodejs npm chromium; do
    case "$p" in
      nodejs) command -v node >/dev/null 2>&1 && continue ;;
      npm) command -v npm >/dev/null 2>&1 && continue ;;
    esac
    wanted+=("$p")
  done
  if ((${#wanted[@]})); then install_missing "${wanted[@]}"; fi

  # Vite 8 needs Node.js ^20.19 or >= 22.12.
  if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number);
                process.exit((a === 20 && b >= 19) || (a === 22 && b >= 12) || a > 22 ? 0 : 1)'; then
    echo "setup: Node.js $(node --version) is too old for the dashboard's build (needs ^20.19 or >= 22.12)" >&2
    return 1
  fi

  # web/, tests/mcap/ (Foxglove's MCAP readers that check the recordings, issue 15) and
  # tests/foxglove_ws/ (Foxglove's WebSocket client that checks /foxglove).
  local dir
  for dir in "$web" "$root/tests/mcap" "$root/tests/foxglove_ws"; do
    if [[ ! -d "$dir/node_modules" || "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]]; then
      echo "setup: npm ci in ${dir#"$root"/}/"
      (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
    fi
  done

  local stale=1
  if [[ -f "$web/dist/index.html" ]]; then
    stale="$(find "$web/src" "$web/index.html" "$web/package-lock.json" "$web/vite.config.ts" "$web/tsconfig.json" \
      -newer "$web/dist/index.html" -print -quit | wc -l)"
  fi
  if ((stale)); then
    echo "setup: building the dashboard into web/dist"
    local log
    if ! log="$(cd "$web" && npm run build 2>&1)"; then
      echo "$log" >&2
      return 1
    fi
  fi
}

auvtune_setup_web
unset -f auvtune_setup_web
