#!/usr/bin/env bash
# tools/demo.sh: the main job. Runs tools/pipeline.sh: installs what is missing (tools/setup.sh), builds
# Release (tools/build.sh), launches the pipeline (simulator, stereo, mapper, EDT and planner processes
# over Cyclone DDS and shared memory) under supervisord in a generated forest, flies to the goal, prints a
# summary (outcome, time, per-process rates and latencies) and writes the top-down plot
# results/pipeline/flight/flight.png, then stops everything. The camera renders stereo pairs of the mesh
# forest at 20 Hz, which the stereo process matches with SGBM. Arguments go to the simulator (e.g. --seed 3
# --velocity 2.5, --world FILE.world, --trees cone, or --camera noisy for the disparity model instead of
# rendered pairs). The same forest and planner in one process, in simulated time: build/bin/scrollgrid fly
# --seed 2 --planner safe.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
exec tools/pipeline.sh "$@"
