#!/usr/bin/env bash
# tools/demo.sh: the main job. Installs what is missing (tools/setup.sh), builds Release (tools/build.sh)
# and runs `build/bin/scrollgrid demo`, passing every argument through.
#
#   tools/demo.sh [DEMO ARGS...]             see build/bin/scrollgrid demo --help
#
# Environment: SCROLLGRID_BUILD_DIR (default build), SCROLLGRID_JOBS (default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools/setup.sh
tools/build.sh
exec "${SCROLLGRID_BUILD_DIR:-build}/bin/scrollgrid" demo "$@"
