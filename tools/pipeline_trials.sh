#!/usr/bin/env bash
# tools/pipeline_trials.sh: the whole pipeline (tools/pipeline.sh: sim, stereo, mapper, edt and planner
# processes under supervisord, over Cyclone DDS and shared memory) flown once per forest seed; prints a
# line per flight and the totals, and writes results/pipeline_trials/runs.csv (each flight's logs and plot
# in results/pipeline_trials/seed_<S>/).
#
#   tools/pipeline_trials.sh [--no-build] [--seeds FIRST:COUNT] [SIM ARGS...]   (default 1:20)
#
# SIM ARGS go to every flight's simulator (e.g. --velocity 2 --density 0.1). Exit 0 when every flight
# reached the goal, 3 otherwise.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD

build=1 first=1 count=20
args=()
while (($#)); do
  case $1 in
    --no-build) build=0 ;;
    --seeds)
      [[ ${2:-} =~ ^([0-9]+):([0-9]+)$ ]] || { echo "pipeline_trials.sh: --seeds FIRST:COUNT" >&2; exit 2; }
      first=${BASH_REMATCH[1]} count=${BASH_REMATCH[2]}
      shift ;;
    *) args+=("$1") ;;
  esac
  shift
done
if [[ $build == 1 ]]; then
  tools/setup.sh
  tools/build.sh
fi

out=$root/results/pipeline_trials
mkdir -p "$out"
csv=$out/runs.csv
echo "seed,outcome,time_s,min_tree_clearance_m,latency_p50_ms,latency_p99_ms" > "$csv"
arrived=0
for ((i = 0; i < count; ++i)); do
  seed=$((first + i))
  dir=$out/seed_$seed
  SCROLLGRID_RUN_DIR=$dir tools/pipeline.sh --no-build --seed "$seed" "${args[@]}" > "$out/seed_$seed.log" 2>&1 || true
  line=$(/usr/bin/python3 - "$dir/flight/summary.json" "$seed" <<'PY'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    print(f"{sys.argv[2]},no_summary,,,,")
    sys.exit()
e = s.get("latency_ms", {}).get("end_to_end") or {}
f = lambda v: "" if v is None else f"{v:.3f}"
print(f"{sys.argv[2]},{s.get('outcome', 'unknown')},{f(s.get('time_s'))},{f(s.get('min_tree_clearance_m'))},"
      f"{f(e.get('p50'))},{f(e.get('p99'))}")
PY
)
  echo "$line" >> "$csv"
  [[ $line == *,success,* ]] && arrived=$((arrived + 1))
  IFS=, read -r s outcome t clearance p50 p99 <<< "$line"
  printf 'pipeline_trials: [%d/%d] seed %s: %s after %s s, min clearance %s m, latency p50 %s / p99 %s ms\n' \
    $((i + 1)) "$count" "$s" "$outcome" "${t:--}" "${clearance:--}" "${p50:--}" "${p99:--}"
done
echo "pipeline_trials: $arrived of $count flights reached the goal (runs in $csv)"
((arrived == count)) || exit 3
