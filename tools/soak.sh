#!/usr/bin/env bash
# tools/soak.sh: the pipeline under load for a long flight across successive forests (the simulator's
# --forests, one clock), with the camera at 30 Hz; records every process's health messages (resident
# size, per-topic backlog and transport latency) and reports whether memory stays flat after the warm-up
# and whether any queue grows: a table, and the plot DIR/soak.png.
#
#   tools/soak.sh [--no-build] [--minutes M] [--rate HZ] [--warmup-s S] [SIM ARGS...]
#
# Defaults: 30 minutes of flight, 30 Hz, warm-up 300 s (the latency windows hold 4096 samples, which at
# 30 Hz fill in about 140 s). It takes the flight time in wall time, plus about a minute.
# Environment as tools/pipeline.sh; SCROLLGRID_RUN_DIR defaults to results/soak.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD

build_arg=()
minutes=30 rate=30 warmup=300
while [[ $# -gt 0 ]]; do
  case $1 in
    --no-build) build_arg=(--no-build); shift ;;
    --minutes) minutes=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --warmup-s) warmup=$2; shift 2 ;;
    *) break ;;
  esac
done
[[ $minutes =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "soak: --minutes takes a number, got '$minutes'" >&2; exit 2; }
if [[ ${#build_arg[@]} -eq 0 ]]; then
  tools/setup.sh
  tools/build.sh
fi
export SCROLLGRID_RUN_DIR=${SCROLLGRID_RUN_DIR:-$root/results/soak}
export SCROLLGRID_DOMAIN=${SCROLLGRID_DOMAIN:-$((1 + RANDOM % 200))}
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}
bin=$root/${SCROLLGRID_BUILD_DIR:-build}/bin
flight_s=$(/usr/bin/python3 -c "print(float('$minutes') * 60)")

# pipeline.sh empties the run directory when it starts: the recording goes beside it until the end.
recording=$SCROLLGRID_RUN_DIR.health.csv
"$bin/scrollgrid" health --domain "$SCROLLGRID_DOMAIN" --out "$recording" &
recorder=$!
trap 'kill "$recorder" 2>/dev/null || true' EXIT
echo "soak: $minutes min of flight at $rate Hz, successive forests, domain $SCROLLGRID_DOMAIN"
status=0
# The disparity model unless a camera is asked for: rendered pairs do not hold 30 Hz on two cores.
camera=(--camera noisy)
for a in "$@"; do [[ $a == --camera ]] && camera=(); done
tools/pipeline.sh --no-build "${camera[@]}" --forests 100000 --flight-time "$flight_s" --rate "$rate" "$@" || status=$?
kill -INT "$recorder"
wait "$recorder" || true
trap - EXIT
mv "$recording" "$SCROLLGRID_RUN_DIR/health.csv"

echo
echo "== forests"
/usr/bin/python3 - "$SCROLLGRID_RUN_DIR/flight/summary.json" <<'PY'
import collections, json, sys
s = json.load(open(sys.argv[1]))
outcomes = collections.Counter(f["outcome"] for f in s["forests"])
print(f"{s['time_s']:.0f} s of flight, {s['path_length_m']:.0f} m, {len(s['forests'])} forests: "
      + ", ".join(f"{n} {o}" for o, n in sorted(outcomes.items())))
PY
echo "== memory and queues"
/usr/bin/python3 tools/plot_results.py soak "$SCROLLGRID_RUN_DIR" --warmup-s "$warmup"
exit "$status"
