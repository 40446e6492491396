#!/usr/bin/env bash
# tools/test.sh: install what is missing (tools/setup.sh), build Release (tools/build.sh) and run every
# test with CTest. This is the test command of the README and of CI (.ci/run).
#
#   tools/test.sh [EXTRA CTEST ARGS...]      e.g. tools/test.sh -R grid
#
# Environment: SCROLLGRID_BUILD_DIR (default build), SCROLLGRID_JOBS (default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

start=$SECONDS
tools/setup.sh
tools/build.sh
rc=0
ctest --test-dir "${SCROLLGRID_BUILD_DIR:-build}" --output-on-failure -j"${SCROLLGRID_JOBS:-2}" "$@" || rc=$?
echo "test.sh: setup, build and tests took $((SECONDS - start)) s (exit code $rc)"
exit "$rc"
