#!/usr/bin/env bash
# The learned policies against every heuristic (issue 14's figures): Sim-2 on
# 20 test streams per rate (seeds 1 ... 20, which no collection or validation
# stream used), cmlcen beside cml, and the Sim-2 policy on the Sim-6 ... Sim-9
# settings, each with E(p) and B(p) against cml (`--base cml`), on the
# kinematic world, every stream checked by intman-check.
# Usage: tools/learning_compare.sh OUT_ROOT [BUILD_DIR] [JOBS] [CAMPAIGN ...]
# (campaigns: sim-2 sim-6 sim-7 sim-8 sim-9; default all)
#   env: STREAMS (default 20), HEURISTICS (default fcfs,cfifo,ttr,pdt,cdt,ocp,random),
#        RATES (instead of each campaign's own)
set -euo pipefail
out=${1:?usage: tools/learning_compare.sh OUT_ROOT [BUILD_DIR] [JOBS] [CAMPAIGN ...]}
build=${2:-build}
jobs=${3:-2}
shift $(($# < 3 ? $# : 3))
campaigns=${*:-sim-2 sim-6 sim-7 sim-8 sim-9}
intman="$build/intman"
central="cmlcen:file=$(cd "$(dirname "$0")/.." && pwd)/scenarios/policies/sim-2-central.policy.json"
heuristics=${HEURISTICS:-fcfs,cfifo,ttr,pdt,cdt,ocp,random}
streams=${STREAMS:-20}
sim2_rates=0.11,0.12,0.13,0.14,0.15,0.16,0.17,0.18,0.19,0.2
mkdir -p "$out"
run() {  # NAME SCENARIO POLICIES [RATES]
  case " $campaigns " in *" $1 "*) ;; *) return 0 ;; esac
  local rates=() given=${RATES:-${4:-}}
  [ -n "$given" ] && rates=(--rates "$given")
  /usr/bin/time -f "$1: %e s wall, %U s user" \
    "$intman" compare --scenario "$2" --policies "$3" "${rates[@]}" --streams "$streams" \
      --backend kinematic --base cml -j "$jobs" --out "$out/$1"
}
run sim-2 sim-2 "cml,$central,$heuristics" "$sim2_rates"
run sim-6 sim-6 "cml,$heuristics" 0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1
run sim-7 sim-7 "cml,$heuristics" 0.125,0.175,0.21,0.22,0.23,0.24,0.25,0.26,0.27,0.28,0.29,0.3
run sim-8 sim-8 "cml,$heuristics"
run sim-9 sim-9 "cml,$heuristics"
