#!/usr/bin/env bash
# tools/sanitize.sh: build the tests with sanitizers and run them.
#
#   tools/sanitize.sh [asan|tsan|both] [EXTRA CTEST ARGS...]      (default: both)
#
#   asan: build-asan/, RelWithDebInfo, -DSCROLLGRID_ASAN=ON (AddressSanitizer, LeakSanitizer, UBSan)
#   tsan: build-tsan/, RelWithDebInfo, -DSCROLLGRID_TSAN=ON (ThreadSanitizer)
# Benchmarks are not built there. The first sanitizer failure stops a test (halt_on_error).
# Environment: SCROLLGRID_JOBS (default 2). Needs the packages of tools/setup.sh.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

which=${1:-both}
[[ $# -gt 0 ]] && shift
case $which in
  asan | tsan | both) ;;
  *) echo "usage: tools/sanitize.sh [asan|tsan|both] [EXTRA CTEST ARGS...]" >&2; exit 2 ;;
esac
jobs=${SCROLLGRID_JOBS:-2}

build() {  # build DIR CMAKE_OPTION
  cmake -S . -B "$1" -DCMAKE_BUILD_TYPE=RelWithDebInfo -D"$2"=ON -DSCROLLGRID_BUILD_BENCHMARKS=OFF
  cmake --build "$1" -j"$jobs"
}

rc=0
if [[ $which == asan || $which == both ]]; then
  build build-asan SCROLLGRID_ASAN
  ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1} \
    ctest --test-dir build-asan --output-on-failure -j"$jobs" "$@" || rc=1
fi
if [[ $which == tsan || $which == both ]]; then
  build build-tsan SCROLLGRID_TSAN
  # gcc 12's ThreadSanitizer aborts ("unexpected memory mapping") on kernels with more than 28 bits of
  # mmap randomisation; run without address randomisation there.
  run=()
  if [[ $(cat /proc/sys/vm/mmap_rnd_bits 2>/dev/null || echo 28) -gt 28 ]]; then
    run=(setarch "$(uname -m)" -R)
  fi
  # tools/tsan.supp: races inside Debian's uninstrumented Cyclone DDS (the reason is in the file).
  TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tools/tsan.supp} \
    "${run[@]}" ctest --test-dir build-tsan --output-on-failure -j"$jobs" "$@" || rc=1
fi
exit "$rc"
