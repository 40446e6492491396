#!/usr/bin/env bash
# Integration test: the pipeline split across two network namespaces (tools/two_hosts.sh) flies a short
# forest to the goal with DDS over a veth pair. Skipped (exit 77, with the reason) where namespaces
# cannot be created. Usage: two_hosts_test.sh BUILD/bin/scrollgrid-sim
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
export SCROLLGRID_BUILD_DIR=$(realpath --relative-to="$PWD" "$(dirname "$(dirname "$1")")")
export SCROLLGRID_RUN_DIR=$(mktemp -d /tmp/scrollgrid-two-hosts.XXXXXX)
export SCROLLGRID_DOMAIN=$((171 + $$ % 30))
rc=0
tools/two_hosts.sh --no-build || rc=$?
if [[ $rc != 0 && $rc != 77 ]]; then
  tail -n 20 "$SCROLLGRID_RUN_DIR"/*.log
fi
rm -rf "$SCROLLGRID_RUN_DIR"
exit "$rc"
