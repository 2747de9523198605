#!/usr/bin/env bash
# The general policy (scenarios/policies/general.policy.json; docs/design.md §8.6)
# against every heuristic (issue 35's "must show"): on each junction of
# scenarios/junctions/ that training never saw, at rates from light to
# saturated, beside the junction's own policy where OWN_DIR holds one
# (OWN_DIR/NAME/best.policy.json, from `intman-train cml --scenario` on that
# junction alone); and on Sim-2, Sim-6 ... Sim-9 beside the Sim-2 policy. Every
# comparison runs on the kinematic world with E(p) against the general policy
# (`--base general`, the name its policy spec is given below).
# Usage: tools/general_policy_compare.sh OUT_ROOT [BUILD_DIR] [JOBS] [CAMPAIGN ...]
#   campaigns: unseen (the five unseen junctions), sims (Sim-2, Sim-6 ... Sim-9);
#   default both
#   env: STREAMS (default 10), RATES (the unseen junctions'; default
#        0.04,0.08,0.12,0.16,0.2), SIM_RATES (Sim-2, Sim-6, Sim-7's instead of
#        their sweep sets), JUNCTIONS (the unseen junctions to compare on;
#        default every unseen-* of scenarios/junctions/), SIMS (default
#        sim-2 sim-6 sim-7 sim-8 sim-9), OWN_DIR (default none)
set -euo pipefail
out=${1:?usage: tools/general_policy_compare.sh OUT_ROOT [BUILD_DIR] [JOBS] [CAMPAIGN ...]}
build=${2:-build}
jobs=${3:-2}
shift $(($# < 3 ? $# : 3))
campaigns=${*:-unseen sims}
root=$(cd "$(dirname "$0")/.." && pwd)
intman="$build/intman"
general="cml:file=$root/scenarios/policies/general.policy.json"
heuristics=fcfs,cfifo,ttr,pdt,cdt
streams=${STREAMS:-10}
rates=${RATES:-0.04,0.08,0.12,0.16,0.2}
mkdir -p "$out"
compare() {  # NAME SCENARIO POLICIES BASE [RATES]
  local given=() base=$4
  [ -n "${5:-}" ] && given=(--rates "$5")
  /usr/bin/time -f "$1: %e s wall, %U s user" \
    "$intman" compare --scenario "$2" --policies "$3" "${given[@]}" --streams "$streams" \
      --backend kinematic --base "$base" -j "$jobs" --quiet --out "$out/$1"
}
case " $campaigns " in *" unseen "*)
  for s in "$root"/scenarios/junctions/unseen-*.toml; do
    name=$(basename "$s" .toml)
    case " ${JUNCTIONS:-$name} " in *" $name "*) ;; *) continue ;; esac
    policies="$general,$heuristics"
    own=${OWN_DIR:+$OWN_DIR/$name/best.policy.json}
    [ -n "$own" ] && [ -f "$own" ] && policies="$policies,cml:file=$own"
    compare "$name" "$s" "$policies" "$general" "$rates"
  done ;;
esac
case " $campaigns " in *" sims "*)
  for sim in ${SIMS:-sim-2 sim-6 sim-7 sim-8 sim-9}; do
    case $sim in
      sim-2) sim_rates=${SIM_RATES:-0.11,0.12,0.13,0.14,0.15,0.16,0.17,0.18,0.19,0.2} ;;
      sim-6) sim_rates=${SIM_RATES:-0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1} ;;
      sim-7) sim_rates=${SIM_RATES:-0.125,0.175,0.21,0.22,0.23,0.24,0.25,0.26,0.27,0.28,0.29,0.3} ;;
      *) sim_rates="" ;;  # Sim-8, Sim-9: their own traffic
    esac
    compare "$sim" "$sim" "$general,cml,$heuristics" "$general" "$sim_rates"
  done ;;
esac
