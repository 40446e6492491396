#!/usr/bin/env bash
# tools/verify_units.sh: `systemd-analyze verify` of deploy/systemd/ against the built executables,
# installed into a scratch root as the units expect (/opt/scrollgrid/bin). Exits non-zero on any finding.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=${SCROLLGRID_BUILD_DIR:-build}/bin
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/opt/scrollgrid/bin" "$root/etc/systemd/system" "$root/usr/lib/systemd"
cp -a /usr/lib/systemd/system "$root/usr/lib/systemd/"  # sysinit.target and the rest
for s in sim stereo mapper edt planner; do cp "$bin/scrollgrid-$s" "$root/opt/scrollgrid/bin/"; done
cp deploy/systemd/*.service deploy/systemd/*.target "$root/etc/systemd/system/"
out=$(cd "$root/etc/systemd/system" && systemd-analyze verify --man=no --root="$root" scrollgrid.target scrollgrid-*.service 2>&1 || true)
if [[ -n $out ]]; then
  echo "$out"
  exit 1
fi
echo "systemd units: verified ($(ls deploy/systemd/*.service deploy/systemd/*.target | wc -l) units)"
