#!/usr/bin/env bash
# The paper's Fig. 14: the reduction in throughput that a tracking error bound
# b costs (the controller plans with L̂ = L + 2b, robots.tracking_error_bound_m),
# against b = 0, per arrival rate, for Sim-1 and Sim-2. As the paper does, the
# robots are fixed across b: `intman scenario generate` writes one scenario
# directory (its own route file) per rate, seed and b, and `intman compare`
# runs every policy on each; the report averages the throughput over the
# policies and seeds of a rate and b, and plots the reduction (gnuplot).
# Usage: tools/tracking_error_sweep.sh OUT_DIR [BUILD_DIR]
#   env: SEEDS (1-10), POLICIES (the six heuristics and ocp), BACKEND (kinematic),
#        B_FRACTIONS (b / L: 0,0.05,0.1,0.2,0.3), JOBS (cores),
#        RATES (instead of each setting's five)
set -euo pipefail
out=${1:?usage: tracking_error_sweep.sh OUT_DIR [BUILD_DIR]}
build=${2:-build}
here=$(cd "$(dirname "$0")" && pwd)
seeds=${SEEDS:-1-10}
policies=${POLICIES:-fcfs,cfifo,ttr,pdt,cdt,random,ocp}
fractions=${B_FRACTIONS:-0,0.05,0.1,0.2,0.3}
mkdir -p "$out"
for sim in sim-1 sim-2; do
  case $sim in
    sim-1) rates=0.02,0.04,0.06,0.08,0.1 ;;
    sim-2) rates=0.11,0.13,0.15,0.17,0.2 ;;
  esac
  rates=${RATES:-$rates}
  # L of the preset, or the default robot's 0.75 m.
  length=$(awk '/^length_m/ { print $3; exit }' "$here/../scenarios/$sim.toml")
  length=${length:-0.75}
  bs=$(echo "$fractions" | tr ',' '\n' | awk -v L="$length" '{ printf "%s%g", (NR > 1 ? "," : ""), $1 * L }')
  echo "== $sim: L = $length m, b = $bs m, rates $rates, seeds $seeds" >&2
  "$build/intman" scenario generate --quiet --scenario "$sim" --rates "$rates" --seeds "$seeds" \
    --set "robots.tracking_error_bound_m=$bs" --out "$out/$sim-grid"
  "$build/intman" compare --scenario "$out/$sim-grid" --policies "$policies" --streams 1 \
    --backend "${BACKEND:-kinematic}" ${JOBS:+-j "$JOBS"} --out "$out/$sim-compare" |
    grep -E "streams \(" >&2
done
python3 "$here/tracking_error_report.py" "$out"
