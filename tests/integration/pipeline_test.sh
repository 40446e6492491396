#!/usr/bin/env bash
# Integration test: the pipeline under supervisord on loopback, in a DDS domain of its own, flies a small
# forest to the goal while every service is killed with SIGKILL once (the supervisor restarts it and it
# rejoins) and the planner is swapped for the ewok one; then everything stops and no shared-memory
# segment is left. A second flight runs without shared memory (everything over DDS). Usage: pipeline_test.sh BUILD/bin/scrollgrid-sim
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
export SCROLLGRID_BUILD_DIR=$(realpath --relative-to="$PWD" "$(dirname "$(dirname "$1")")")
export SCROLLGRID_RUN_DIR=$(mktemp -d /tmp/scrollgrid-it.XXXXXX)
export SCROLLGRID_DOMAIN=$((201 + $$ % 30))
conf=deploy/supervisord.conf
ctl() { supervisorctl -c "$conf" "$@"; }
fail() {
  echo "FAIL: $*"
  cat "$out"
  grep -h "outcome" "$SCROLLGRID_RUN_DIR/sim.log" 2>/dev/null || true
  tail -n 30 "$SCROLLGRID_RUN_DIR"/*.log
  exit 1
}

out=$(mktemp /tmp/scrollgrid-it-out.XXXXXX)
tools/pipeline.sh --no-build --camera noisy --side 24 --density 0.02 --seed 2 --velocity 1.0 > "$out" 2>&1 &
launcher=$!
# Faults once the flight runs: kill -9 each service, then swap planners.
for _ in $(seq 60); do grep -q "flying" "$SCROLLGRID_RUN_DIR/sim.log" 2>/dev/null && break; sleep 0.5; done
grep -q "flying" "$SCROLLGRID_RUN_DIR/sim.log" || fail "the flight did not start"
sleep 2  # the field and the plan settle before the first fault
for svc in edt mapper planner; do
  pid=$(ctl pid "$svc") || fail "no pid for $svc (the pipeline stopped: the flight ended?)"
  kill -9 "$pid"
  echo "killed $svc ($pid)"
  sleep 4
  [[ $(ctl pid "$svc") != "$pid" && $(ctl pid "$svc") != 0 ]] || fail "$svc was not restarted"
done
ctl stop planner || fail "the planner did not stop (the pipeline stopped: the flight ended?)"
ctl start planner_ewok || fail "the ewok planner did not start"
echo "swapped to the ewok planner"
wait "$launcher" || fail "tools/pipeline.sh failed"
cat "$out"
grep -q '"outcome": "success"' "$SCROLLGRID_RUN_DIR/flight/summary.json" || fail "the flight did not reach the goal"
grep -q "resynchronised from keyframe" "$SCROLLGRID_RUN_DIR/edt.log" || fail "the EDT never resynchronised"
grep -q "shared-memory segments left: 0" "$out" || fail "shared memory left behind"
grep -q "runtime files left: 0" "$out" || fail "runtime files left behind"
ls /dev/shm | grep -q "^scrollgrid\.$SCROLLGRID_DOMAIN\." && fail "shared memory left behind"
rm -rf "$SCROLLGRID_RUN_DIR"

echo "== without shared memory"
SCROLLGRID_SHM=0 tools/pipeline.sh --no-build --camera noisy --side 20 --density 0.03 --seed 2 > "$out" 2>&1 || fail "tools/pipeline.sh failed"
tail -n 8 "$out"
grep -q '"outcome": "success"' "$SCROLLGRID_RUN_DIR/flight/summary.json" || fail "the flight without shared memory did not reach the goal"
ls /dev/shm | grep -q "^scrollgrid\.$SCROLLGRID_DOMAIN\." && fail "shared memory used although turned off"
rm -rf "$SCROLLGRID_RUN_DIR" "$out"
echo "PASS"
