#!/usr/bin/env bash
# tools/pipeline.sh: the whole pipeline under supervisord for one flight. Installs what is missing and
# builds (tools/setup.sh, tools/build.sh), starts sim, mapper, edt and planner processes over Cyclone DDS
# (loopback) with bulk data through shared memory, waits until the simulator decides the flight, prints
# the summary (outcome, time, per-process rates and latencies from the logs), writes the top-down plot
# and stops everything.
#
#   tools/pipeline.sh [--no-build] [SIM ARGS...]     e.g. --seed 3 --density 0.05 --velocity 2.5
#
# Environment: SCROLLGRID_BUILD_DIR (build), SCROLLGRID_DOMAIN (random in 1-200), SCROLLGRID_SHM (1),
# SCROLLGRID_RUN_DIR (results/pipeline), SCROLLGRID_CONFIG (deploy/config/pipeline.yaml),
# SCROLLGRID_FAULTS (injected faults, docs/MESSAGES.md), SCROLLGRID_LOG_LEVEL (info).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD

build=1
if [[ ${1:-} == --no-build ]]; then build=0; shift; fi
if [[ $build == 1 ]]; then
  tools/setup.sh
  tools/build.sh
fi

export SCROLLGRID_BIN=$root/${SCROLLGRID_BUILD_DIR:-build}/bin
export SCROLLGRID_RUN_DIR=${SCROLLGRID_RUN_DIR:-$root/results/pipeline}
export SCROLLGRID_DOMAIN=${SCROLLGRID_DOMAIN:-$((1 + RANDOM % 200))}
export SCROLLGRID_CONFIG=${SCROLLGRID_CONFIG:-$root/deploy/config/pipeline.yaml}
export SCROLLGRID_SIM_ARGS="$*"
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}
rm -rf "$SCROLLGRID_RUN_DIR"
mkdir -p "$SCROLLGRID_RUN_DIR"
conf=$root/deploy/supervisord.conf
ctl() { supervisorctl -c "$conf" "$@"; }

echo "pipeline: domain $SCROLLGRID_DOMAIN, logs in $SCROLLGRID_RUN_DIR"
supervisord -c "$conf"
trap 'ctl shutdown >/dev/null 2>&1 || true' EXIT
# Wait for the simulator to finish the flight (it prints progress every second).
sleep 1
while ctl status sim | grep -qE 'RUNNING|STARTING'; do
  tail -n 1 "$SCROLLGRID_RUN_DIR/sim.log" 2>/dev/null | sed 's/^/  /'
  sleep 5
done
ctl status || true
ctl shutdown >/dev/null
trap - EXIT
for _ in $(seq 50); do [[ -e $SCROLLGRID_RUN_DIR/supervisord.pid ]] || break; sleep 0.2; done

echo
echo "== flight"
cat "$SCROLLGRID_RUN_DIR/flight/summary.json" 2>/dev/null || { echo "no summary: see $SCROLLGRID_RUN_DIR/sim.log"; exit 1; }
/usr/bin/python3 - "$SCROLLGRID_RUN_DIR/flight/summary.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])).get("latency_ms", {}).get("end_to_end")
if e:
    print(f"end-to-end latency, image -> trajectory planned on it: p50 {e['p50']:.1f} ms, p99 {e['p99']:.1f} ms "
          f"over {e['count']} trajectories")
PY
echo "== processes: rates, compute and transport latencies (last words)"
for p in sim stereo mapper edt planner planner_ewok; do
  [[ -s $SCROLLGRID_RUN_DIR/$p.log ]] || continue
  grep -E 'stopping|outcome' "$SCROLLGRID_RUN_DIR/$p.log" | tail -n 1 | sed "s/^/  /"
  grep -E ' (latency|injected faults): ' "$SCROLLGRID_RUN_DIR/$p.log" | tail -n 2 | sed "s/^/  /"
done
leftover=$(ls /dev/shm | grep -c "^scrollgrid\.$SCROLLGRID_DOMAIN\." || true)
echo "shared-memory segments left: $leftover"
# Runtime files (the mapper's crash-recovery state, the supervisor's socket and pid) go with a clean stop.
stale=$(cd "$SCROLLGRID_RUN_DIR" && ls -d mapper.state mapper.state.tmp supervisor.sock supervisord.pid 2>/dev/null || true)
echo "runtime files left: $(echo -n "$stale" | grep -c . || true)${stale:+ ($(echo $stale))}"
/usr/bin/python3 tools/plot_results.py flight "$SCROLLGRID_RUN_DIR/flight"
