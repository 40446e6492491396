#!/usr/bin/env bash
# tools/demo.sh: the main job. Installs what is missing (tools/setup.sh), builds Release (tools/build.sh)
# and runs `build/bin/scrollgrid fly`: one flight through a generated forest (noisy stereo depth, the
# multiresolution grid and EDT, the planner, the simulated vehicle), with a summary on stdout and a
# top-down plot in results/fly/flight.svg (and flight.png when matplotlib is there). Arguments go to
# `scrollgrid fly` (see build/bin/scrollgrid fly --help).
#
# Environment: SCROLLGRID_BUILD_DIR (default build), SCROLLGRID_JOBS (default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools/setup.sh
tools/build.sh
status=0
"${SCROLLGRID_BUILD_DIR:-build}/bin/scrollgrid" fly --out results/fly "$@" || status=$?
# 0: the goal was reached; 3: the flight ended in a collision or a timeout (a result, not an error).
if [[ $status -ne 0 && $status -ne 3 ]]; then exit "$status"; fi
# Debian's interpreter, which sees python3-matplotlib (a python3 earlier on PATH may not).
/usr/bin/python3 tools/plot_results.py flight results/fly
