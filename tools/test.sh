#!/usr/bin/env bash
# tools/test.sh: install what is missing (tools/setup.sh), build Release (tools/build.sh) and run every
# test with CTest. This is the test command of the README and of CI (.ci/run).
#
#   tools/test.sh [EXTRA CTEST ARGS...]      e.g. tools/test.sh -R grid
#
# Then the fuzz targets run briefly (tools/fuzz.sh, SCROLLGRID_FUZZ_SECONDS per target, default 10; 0
# skips them). Environment: SCROLLGRID_BUILD_DIR (default build), SCROLLGRID_JOBS (default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

start=$SECONDS
tools/setup.sh
tools/build.sh
rc=0
ctest --test-dir "${SCROLLGRID_BUILD_DIR:-build}" --output-on-failure -j"${SCROLLGRID_JOBS:-2}" "$@" || rc=$?
fuzz_s=${SCROLLGRID_FUZZ_SECONDS:-10}
if [[ $fuzz_s -gt 0 ]]; then
  tools/fuzz.sh "$fuzz_s" || rc=1
fi
echo "test.sh: setup, build and tests took $((SECONDS - start)) s (exit code $rc)"
exit "$rc"
