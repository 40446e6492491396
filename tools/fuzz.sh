#!/usr/bin/env bash
# tools/fuzz.sh: build the libFuzzer targets of tests/fuzz with clang (ASan + UBSan), seed them from real
# messages (world_file: from forest_gen's worlds) and run each for a bounded time; prints the executions and
# findings per target.
#
#   tools/fuzz.sh [SECONDS_PER_TARGET]      (default 60)
#
# build-fuzz/ holds the build, build-fuzz/corpus/<target>/ the corpora (kept between runs, so a run goes
# on where the last one stopped) and build-fuzz/findings/<target>/ the inputs that crashed. Exit code 1
# when a target found something. Environment: SCROLLGRID_JOBS (default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

seconds=${1:-60}
jobs=${SCROLLGRID_JOBS:-2}
dir=build-fuzz
targets=(messages bulk config world_file octomap)

CC=clang CXX=clang++ cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only" -DSCROLLGRID_FUZZ=ON \
  -DSCROLLGRID_BUILD_TESTS=OFF -DSCROLLGRID_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$dir" -j"$jobs" --target fuzz_seeds "${targets[@]/#/fuzz_}"

seeds=$dir/seeds
rm -rf "$seeds"
ASAN_OPTIONS=detect_leaks=0 "$dir/bin/fuzz_seeds" "$seeds"
mkdir -p "$seeds/world_file" && cp common/sim/data/forest_gen/worlds/*.world "$seeds/world_file/"
mkdir -p "$seeds/octomap" && cp common/sim/data/forest_gen/octomaps/*.bt "$seeds/octomap/"
rc=0
printf '\n%-10s %12s %10s %9s  %s\n' target executions exec/s findings corpus
for t in "${targets[@]}"; do
  corpus=$dir/corpus/$t findings=$dir/findings/$t
  mkdir -p "$corpus" "$findings"
  log=$dir/fuzz_$t.log
  # -rss_limit_mb: the message target keeps a whole pipeline's nodes (about 200 MB).
  if ! "$dir/bin/fuzz_$t" "$corpus" "$seeds/$t" -max_total_time="$seconds" -print_final_stats=1 \
    -rss_limit_mb=4096 -max_len=2000000 -timeout=30 -artifact_prefix="$findings/" >"$log" 2>&1; then
    rc=1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  found=$(find "$findings" -type f | wc -l)
  printf '%-10s %12s %10s %9s  %s\n' "$t" "${execs:-?}" "${speed:-?}" "$found" "$(find "$corpus" -type f | wc -l) inputs"
  if [[ $found -gt 0 ]]; then
    rc=1
    echo "  findings in $findings (log: $log):"
    grep -m3 -E "ERROR|SUMMARY|runtime error" "$log" | sed 's/^/    /' || true
  fi
done
exit "$rc"
