#!/usr/bin/env bash
# tools/latency.sh: the pipeline's latencies on this machine. (1) Per-hop transport latency between two
# processes, shared memory vs DDS inline over UDP loopback, for 80 KB and 1.5 MB payloads
# (`scrollgrid latency`). (2) One flight of the whole pipeline under supervisord with
# deploy/config/latency.yaml (the EDT runs on every map delta, the planner replans on every new field)
# and the end-to-end latency from publishing a disparity image to receiving the first trajectory planned
# on a field that reflects it, p50 / p99 (target: p99 <= 15 ms at 20 Hz), with each process's compute
# and transport latencies.
#
#   tools/latency.sh [--no-build] [--count N] [SIM ARGS...]
#
# Environment as tools/pipeline.sh; the flight's files go to SCROLLGRID_RUN_DIR (results/latency).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD
build=()
if [[ ${1:-} == --no-build ]]; then build=(--no-build); shift; fi
count=200
if [[ ${1:-} == --count ]]; then count=$2; shift 2; fi
if [[ ${#build[@]} == 0 ]]; then
  tools/setup.sh
  tools/build.sh
fi
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}
export SCROLLGRID_RUN_DIR=${SCROLLGRID_RUN_DIR:-$root/results/latency}
export SCROLLGRID_CONFIG=${SCROLLGRID_CONFIG:-$root/deploy/config/latency.yaml}
echo "== machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== per-hop transport"
"$root/${SCROLLGRID_BUILD_DIR:-build}/bin/scrollgrid" latency --count "$count"
echo
echo "== end to end: one flight of the pipeline ($SCROLLGRID_CONFIG)"
tools/pipeline.sh --no-build "$@" | sed -n '/^== flight/,$p'
/usr/bin/python3 - "$SCROLLGRID_RUN_DIR/flight/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
e = s.get("latency_ms", {}).get("end_to_end")
if not e:
    sys.exit("no end-to-end latency in " + sys.argv[1])
verdict = "met" if e["p99"] <= 15.0 else "not met"
print(f"end-to-end disparity -> trajectory: p50 {e['p50']:.2f} ms, p99 {e['p99']:.2f} ms, "
      f"max {e['max']:.2f} ms over {e['count']} trajectories (target p99 <= 15 ms: {verdict}); "
      f"flight {s['outcome']} in {s['time_s']} s")
PY
