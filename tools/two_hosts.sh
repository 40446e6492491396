#!/usr/bin/env bash
# tools/two_hosts.sh: the pipeline split across two network namespaces on this machine, as two hosts
# joined by a veth pair: host A runs sim and mapper, host B edt and planner. DDS crosses the veth with
# static unicast peers (no multicast); the mapper sends its keyframes inline (no shared memory between the
# hosts), while each host's own bulk hops (sim -> mapper on A, edt -> planner on B) use shared memory.
# Flies a short forest to the goal, prints the outcome and tears everything down.
#
#   tools/two_hosts.sh [--no-build] [SIM ARGS...]    (default: --camera noisy --side 20 --density 0.02 --seed 2 --velocity 1.0)
#
# Needs root and `ip netns` (iproute2). Exits 77 (skipped), saying why, when namespaces cannot be made.
# Environment: SCROLLGRID_BUILD_DIR (build), SCROLLGRID_RUN_DIR (results/two_hosts), SCROLLGRID_DOMAIN.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD

build=1
if [[ ${1:-} == --no-build ]]; then build=0; shift; fi
sim_args=("$@")
[[ ${#sim_args[@]} -gt 0 ]] || sim_args=(--camera noisy --side 20 --density 0.02 --seed 2 --velocity 1.0)
if [[ $build == 1 ]]; then
  tools/setup.sh
  tools/build.sh
fi

bin=$root/${SCROLLGRID_BUILD_DIR:-build}/bin
run=${SCROLLGRID_RUN_DIR:-$root/results/two_hosts}
domain=${SCROLLGRID_DOMAIN:-$((1 + RANDOM % 200))}
config=$root/deploy/config/pipeline.yaml
a=sg-a-$$ b=sg-b-$$ va=sgva$$ vb=sgvb$$
ip_a=10.231.$((RANDOM % 250)).1
ip_b=${ip_a%.1}.2

skip() {
  echo "two_hosts: skipped: $*"
  exit 77
}
[[ $(id -u) == 0 ]] || skip "network namespaces need root"
command -v ip >/dev/null || skip "no ip command (iproute2)"
# What `ip netns exec` needs (a new network and mount namespace, / remounted as a slave), tried first
# without leaving anything behind.
if ! why=$(unshare --net --mount --propagation slave true 2>&1); then
  skip "this machine does not allow entering a new network namespace (${why:-unshare failed})"
fi
ip netns add "$a" 2>/dev/null || skip "this machine does not allow creating network namespaces"
if ! why=$(ip netns exec "$a" true 2>&1); then
  ip netns del "$a" 2>/dev/null || true
  skip "processes cannot enter a network namespace here (ip netns exec: ${why:-failed})"
fi

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  sleep 1
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  ip netns del "$a" 2>/dev/null || true
  ip netns del "$b" 2>/dev/null || true
}
trap cleanup EXIT
ip netns add "$b"
ip link add "$va" type veth peer name "$vb"
ip link set "$va" netns "$a"
ip link set "$vb" netns "$b"
ip -n "$a" addr add "$ip_a/24" dev "$va"
ip -n "$b" addr add "$ip_b/24" dev "$vb"
for ns in "$a" "$b"; do ip -n "$ns" link set lo up; done
ip -n "$a" link set "$va" up
ip -n "$b" link set "$vb" up

rm -rf "$run"
mkdir -p "$run"
# One Cyclone DDS configuration per host: its veth address, both hosts as peers.
for host in a b; do
  own=$([[ $host == a ]] && echo "$ip_a" || echo "$ip_b")
  cat >"$run/cyclonedds-$host.xml" <<XML
<?xml version="1.0" encoding="UTF-8" ?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface address="$own" multicast="false"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers><Peer address="$ip_a"/><Peer address="$ip_b"/></Peers>
    </Discovery>
    <!-- Receive buffers as in deploy/cyclonedds-loopback.xml (docs/results/reliability.md, "Soak"). -->
    <Sizing><ReceiveBufferSize>128KiB</ReceiveBufferSize><ReceiveBufferChunkSize>64KiB</ReceiveBufferChunkSize></Sizing>
    <Internal><SocketReceiveBufferSize min="4MiB"/></Internal>
  </Domain>
</CycloneDDS>
XML
done
start() {  # start HOST NAME COMMAND...
  local host=$1 name=$2 ns
  shift 2
  ns=$([[ $host == a ]] && echo "$a" || echo "$b")
  ip netns exec "$ns" env CYCLONEDDS_URI="file://$run/cyclonedds-$host.xml" SCROLLGRID_DOMAIN="$domain" \
    "$@" >"$run/$name.log" 2>&1 &
  pids+=($!)
}
echo "two_hosts: host A $ip_a (sim, mapper), host B $ip_b (edt, planner), domain $domain, logs in $run"
start a mapper "$bin/scrollgrid-mapper" --config "$config" --no-shm
start b edt "$bin/scrollgrid-edt" --config "$config"
start b planner "$bin/scrollgrid-planner" --config "$config"
sleep 2
start a sim "$bin/scrollgrid-sim" --config "$config" --out "$run/flight" "${sim_args[@]}"
sim_pid=${pids[-1]}
rc=0
wait "$sim_pid" || rc=$?
tail -n 3 "$run/sim.log" | sed 's/^/  /'
cleanup
trap - EXIT
for p in mapper edt planner; do grep -E 'stopping' "$run/$p.log" | tail -n 1 | sed 's/^/  /'; done
leftover=$(ls /dev/shm | grep -c "^scrollgrid\.$domain\." || true)
echo "shared-memory segments left: $leftover"
if [[ ! -s $run/flight/summary.json ]]; then
  echo "two_hosts: no flight summary (sim exit code $rc)"
  exit 1
fi
outcome=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["outcome"])' "$run/flight/summary.json")
echo "two_hosts: $outcome (sim exit code $rc)"
[[ $outcome == success && $leftover == 0 ]]
