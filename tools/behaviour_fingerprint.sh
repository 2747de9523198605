#!/usr/bin/env bash
# The fingerprint of what a build does: the six heuristics x rates 0.05, 0.1,
# 0.2 x both backends (300 s streams of Sim-2, seed 7), and the SHA-256 of
# robots.csv, trajectories.csv, collisions.csv and phases.csv without its two
# timing columns. Two builds behave the same when their fingerprints are equal
# (diff them). It prints the fingerprint on stdout and keeps the runs in OUT_DIR.
# Usage: tools/behaviour_fingerprint.sh OUT_DIR [INTMAN]
#   env: POLICIES, RATES, BACKENDS, DURATION, SEED, SCENARIO, JOBS
set -euo pipefail
out=${1:?usage: behaviour_fingerprint.sh OUT_DIR [INTMAN]}
intman=${2:-build/intman}
policies=${POLICIES:-"fcfs cfifo ttr pdt cdt random"}
rates=${RATES:-"0.05 0.1 0.2"}
backends=${BACKENDS:-"kinematic sumo"}
duration=${DURATION:-300}
seed=${SEED:-7}
scenario=${SCENARIO:-sim-2}
jobs=${JOBS:-$(nproc)}
mkdir -p "$out"

run_one() {
  local intman=$1 out=$2 backend=$3 policy=$4 rate=$5
  local dir="$out/$backend-$policy-$rate"
  # Exit status 3 (a safety violation) still leaves a run to fingerprint.
  "$intman" run --quiet --backend "$backend" --scenario "$scenario" --policy "$policy" \
    --rate "$rate" --seed "$seed" --duration "$duration" --out "$dir" >/dev/null || [ $? -eq 3 ]
  {
    for f in robots.csv trajectories.csv collisions.csv; do
      echo "$backend $policy $rate $f $(sha256sum < "$dir/$f" | cut -d' ' -f1)"
    done
    echo "$backend $policy $rate phases.csv-untimed $(cut -d, -f1-5 "$dir/phases.csv" | sha256sum | cut -d' ' -f1)"
  } > "$dir.sha"
}
export -f run_one
export scenario seed duration

for backend in $backends; do
  for policy in $policies; do
    for rate in $rates; do
      echo "$intman $out $backend $policy $rate"
    done
  done
done | xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _

for backend in $backends; do
  for policy in $policies; do
    for rate in $rates; do cat "$out/$backend-$policy-$rate.sha"; done
  done
done
