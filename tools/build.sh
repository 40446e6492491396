#!/usr/bin/env bash
# tools/build.sh: configure and build ScrollGrid in Release into build/ (binaries in build/bin/).
#
#   tools/build.sh [EXTRA CMAKE ARGS...]     e.g. tools/build.sh -DSCROLLGRID_WERROR=ON
#
# Environment: SCROLLGRID_BUILD_DIR (default build), SCROLLGRID_JOBS (default 2: the machines have 2 cores).
# Needs the packages of tools/setup.sh.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

build_dir=${SCROLLGRID_BUILD_DIR:-build}
jobs=${SCROLLGRID_JOBS:-2}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$build_dir" -j"$jobs"
