#!/usr/bin/env bash
# tools/kill_test.sh: kill -9 each service in turn during a flight of the pipeline under supervisord, and
# report per service: how often the supervisor restarted it, what shows it rejoined (the EDT
# resynchronising from a keyframe, the planner back on a full field), the flight's outcome and minimum
# clearance, and the shared-memory segments and runtime files (tools/pipeline.sh) left after the clean
# shutdown of everything.
#
#   tools/kill_test.sh [--no-build] [SERVICE...]     (default: mapper edt planner stereo)
#
# Each service gets its own flight and is killed twice (2 s and 8 s after the flight starts). The stereo
# service only works in the sgbm camera mode, so its flight runs with --camera sgbm (the others: noisy).
# Environment: SCROLLGRID_BUILD_DIR (build). Exit code 1 when a flight collides, a service was not
# restarted, or shared memory was left.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

build=1
if [[ ${1:-} == --no-build ]]; then build=0; shift; fi
services=("$@")
[[ ${#services[@]} -gt 0 ]] || services=(mapper edt planner stereo)
if [[ $build == 1 ]]; then
  tools/setup.sh
  tools/build.sh
fi
conf=deploy/supervisord.conf
rc=0
rows=()
for svc in "${services[@]}"; do
  export SCROLLGRID_RUN_DIR=$(mktemp -d /tmp/scrollgrid-kill.XXXXXX)
  export SCROLLGRID_DOMAIN=$((1 + RANDOM % 200))
  out=$SCROLLGRID_RUN_DIR.out
  args=(--side 24 --density 0.02 --seed 2 --velocity 1.0 --camera noisy)
  [[ $svc == stereo ]] && args=(--side 24 --density 0.02 --seed 2 --velocity 1.0 --camera sgbm)
  echo "== kill -9 $svc (domain $SCROLLGRID_DOMAIN, logs in $SCROLLGRID_RUN_DIR)"
  tools/pipeline.sh --no-build "${args[@]}" >"$out" 2>&1 &
  launcher=$!
  for _ in $(seq 60); do grep -q "flying" "$SCROLLGRID_RUN_DIR/sim.log" 2>/dev/null && break; sleep 0.5; done
  restarts=0
  for wait_s in 2 6; do
    sleep "$wait_s"
    pid=$(supervisorctl -c "$conf" pid "$svc" 2>/dev/null || echo 0)
    [[ $pid =~ ^[0-9]+$ && $pid != 0 ]] || break
    kill -9 "$pid" && echo "  killed $svc ($pid)"
    sleep 3
    now=$(supervisorctl -c "$conf" pid "$svc" 2>/dev/null || echo 0)
    [[ $now != "$pid" && $now != 0 ]] && restarts=$((restarts + 1))
  done
  wait "$launcher" || true
  summary=$SCROLLGRID_RUN_DIR/flight/summary.json
  read -r outcome time_s clearance < <(/usr/bin/python3 - "$summary" <<'PY' 2>/dev/null || echo "none 0 0"
import json, sys
s = json.load(open(sys.argv[1]))
print(s["outcome"], f'{s["time_s"]:.1f}', f'{s["min_tree_clearance_m"]:.2f}')
PY
)
  resyncs=$(grep -c "resynchronised from keyframe" "$SCROLLGRID_RUN_DIR/edt.log" 2>/dev/null || true)
  full=$(grep -c "full field requested" "$SCROLLGRID_RUN_DIR/edt.log" 2>/dev/null || true)
  left=$(grep -o "shared-memory segments left: [0-9]*" "$out" | grep -o "[0-9]*$" || echo "?")
  files=$(grep -o "runtime files left: [0-9]*" "$out" | grep -o "[0-9]*$" || echo "?")
  rows+=("| $svc | 2 | $restarts | ${resyncs:-0} | ${full:-0} | $outcome after $time_s s | $clearance m | $left | $files |")
  [[ $restarts == 2 && $outcome != collision && $left == 0 && $files == 0 ]] || rc=1
  if [[ $outcome == success && $rc == 0 ]]; then rm -rf "$SCROLLGRID_RUN_DIR" "$out"; else echo "  kept $SCROLLGRID_RUN_DIR"; fi
done
echo
echo "| killed | kills | restarted | EDT resyncs from keyframes | full fields requested of the EDT | flight | min clearance | segments left | runtime files left |"
echo "|---|---:|---:|---:|---:|---|---:|---:|---:|"
printf '%s\n' "${rows[@]}"
exit "$rc"
