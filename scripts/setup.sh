#!/usr/bin/env bash
# Installs the Debian packages the build needs (only those missing), then configures and
# builds everything in build/ with two jobs. Sourced by start.sh and test.sh.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Installs those of the named Debian packages that are missing (as root, with apt).
install_missing() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
}

install_missing g++ cmake make pkg-config python3 libeigen3-dev libbullet-dev nlohmann-json3-dev libcli11-dev libnlopt-dev libnlopt-cxx-dev \
  libgtest-dev libbenchmark-dev libboost1.81-dev libosmesa6-dev libpng-dev libfreetype-dev \
  fonts-dejavu-core libzstd-dev zlib1g-dev

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
source scripts/setup_web.sh
