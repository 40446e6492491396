#!/usr/bin/env bash
# tools/full_campaign.sh: the thesis's full campaign (ch. 5) in noisy-depth mode with the ewok planner:
# 50 forests x 10 lines x 3 maps at 0.1 trees/m^2 and 1-3 m/s (7 500 runs), then at 0.05 trees/m^2 and
# 3-5 m/s (4 500 runs); about 11 and 1.5 hours on 2 cores. It resumes: the runs finished so far are kept in
# docs/results/<name>/<part>/runs.csv, each invocation goes on from there (`scrollgrid trials
# --resume`) and, when stopped or done, copies its runs.csv back and plots the figures of what is
# finished into docs/results/figures/<name>_<part>/ (<name> below).
#
#   tools/full_campaign.sh [--no-build] [--idle] [--trees mesh|cone]
#
# --idle: at idle CPU priority (chrt -i 0); on this 2-core machine its threads still took about half a core
# each from a normal-priority flight campaign beside it, so stop it (kill -STOP / -CONT) while measuring.
# --trees: the forests' trees, forest_gen's meshes (the default;
# docs/results/campaign_mesh/<part>/) or trunk-and-cone trees (docs/results/campaign_full/<part>/, where
# the cone campaign of 2026-12-24 is kept). Work files in results/<that name>/<part>/ (paths.csv there is
# not kept in docs: it grows to ~150 MB).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD
no_build=0 idle=() trees=mesh
while (($#)); do
  case $1 in
    --no-build) no_build=1 ;;
    --idle) idle=(chrt -i 0) ;;
    --trees) trees=${2:-}; shift ;;
    *) echo "usage: tools/full_campaign.sh [--no-build] [--idle] [--trees mesh|cone]" >&2; exit 2 ;;
  esac
  shift
done
case $trees in
  mesh) name=campaign_mesh ;;
  cone) name=campaign_full ;;
  *) echo "full_campaign.sh: --trees is mesh or cone" >&2; exit 2 ;;
esac
if [[ $no_build == 0 ]]; then
  tools/setup.sh
  tools/build.sh
fi
bin="$root/${SCROLLGRID_BUILD_DIR:-build}/bin/scrollgrid"

# Copies a part's finished runs and their forests' trees into docs and plots them (also when interrupted).
keep() {
  local part=$1 work=results/$name/$1 kept=docs/results/$name/$1
  [[ -f $work/runs.csv ]] || return 0
  mkdir -p "$kept"
  cp "$work/runs.csv" "$work/campaign.txt" "$kept/"
  [[ -f $work/summary.json ]] && cp "$work/summary.json" "$kept/"
  if compgen -G "$work/forests/*.csv" > /dev/null; then
    mkdir -p "$kept/forests"
    cp "$work"/forests/*.csv "$kept/forests/"
  fi
  /usr/bin/python3 tools/plot_results.py trials "$work" --out "docs/results/figures/${name}_$part" || true
  echo "== $part: $(($(wc -l < "$kept/runs.csv") - 1)) runs kept in $kept"
}

run_part() {
  local part=$1; shift
  local work=results/$name/$part kept=docs/results/$name/$part
  mkdir -p "$work"
  # Start from the kept runs unless the work directory already holds at least as many.
  if [[ -f $kept/runs.csv ]] &&
     { [[ ! -f $work/runs.csv ]] || (( $(wc -l < "$kept/runs.csv") > $(wc -l < "$work/runs.csv") )); }; then
    cp "$kept/runs.csv" "$kept/campaign.txt" "$work/"
    rm -f "$work/paths.csv"
  fi
  trap 'keep '"$part"'; exit 130' INT TERM
  "${idle[@]}" "$bin" trials --forests 50 --trials 10 --jobs 2 --camera noisy --seed 1 --trees "$trees" --out "$work" --resume "$@"
  trap - INT TERM
  keep "$part"
}

run_part d010 --density 0.1 --velocities 1,1.5,2,2.5,3
run_part d005 --density 0.05 --velocities 3,4,5
