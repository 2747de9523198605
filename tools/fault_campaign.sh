#!/usr/bin/env bash
# Issue 33's fault campaign: Sim-2 with fault tolerance on
# (docs/design.md §17.4), every heuristic and cml x three rates x both worlds, each run with
# the faults of scenarios/faults/sim-2-campaign.toml (stalls on the approach,
# in the intersection and on the exit, lags, closures announced and not,
# random stalls and lags drawn from each run's seed); every run checked with
# intman-check; then tools/fault_campaign_report.py prints the figures
# (faults per kind, collisions, violations of the guarantee, robots left in
# the RoI, recovery and throughput lost per kind) and writes runs.csv and
# faults.csv under OUT_DIR.
# Usage: tools/fault_campaign.sh OUT_DIR [BUILD_DIR]
#   env: POLICIES, RATES, BACKENDS, SEED (each run's seed is SEED + its
#   index), DURATION, DRAIN (timing.drain_limit_s, default 1800: with fault
#   tolerance a saturated 0.15 stream needs more than Sim-2's 600 s to
#   drain, and every robot should leave), FAULTS (the faults file), JOBS
# OUT_DIR must not exist or be empty: the script writes only there.
set -euo pipefail
out=${1:?usage: fault_campaign.sh OUT_DIR [BUILD_DIR]}
build=${2:-build}
here=$(cd "$(dirname "$0")" && pwd)
intman=$(cd "$build" && pwd)/intman
check=$(cd "$build" && pwd)/intman-check
policies=${POLICIES:-"fcfs cfifo ttr pdt cdt random cml"}
rates=${RATES:-"0.05 0.1 0.15"}
backends=${BACKENDS:-"kinematic sumo"}
seed=${SEED:-1000}
duration=${DURATION:-300}
drain=${DRAIN:-1800.0}
faults=${FAULTS:-$here/../scenarios/faults/sim-2-campaign.toml}
jobs=${JOBS:-$(nproc)}
if [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then
  echo "fault_campaign: $out exists and is not empty" >&2
  exit 2
fi
mkdir -p "$out/runs"
# Sim-2 with the campaign's drain limit, its name and every other key kept
# (its cml policy file by its absolute path).
scenarios=$(cd "$here/../scenarios" && pwd)
scenario=$out/sim-2.toml
sed -e "s/^drain_limit_s = .*/drain_limit_s = $drain/" \
  -e "s|^policy_file = \"policies/|policy_file = \"$scenarios/policies/|" \
  "$scenarios/sim-2.toml" > "$scenario"
grep -q "^drain_limit_s = $drain\$" "$scenario" || {
  echo "fault_campaign: scenarios/sim-2.toml has no drain_limit_s line" >&2
  exit 2
}

run_one() {
  local backend=$1 policy=$2 rate=$3 s=$4
  local dir="$out/runs/$backend-$policy-$rate"
  local rc=0
  "$intman" run --quiet --backend "$backend" --scenario "$scenario" --fault-tolerant \
    --policy "$policy" --rate "$rate" --seed "$s" --duration "$duration" \
    --faults "$faults" --out "$dir" > "$dir.log" 2>&1 || rc=$?
  echo "$rc" > "$dir.rc"
  local crc=0
  if [ -d "$dir" ]; then "$check" "$dir" > "$dir.check" 2>&1 || crc=$?; fi
  echo "$crc" > "$dir.check.rc"
  echo "fault_campaign: $backend $policy $rate seed $s: run $rc, check $crc" >&2
}
export -f run_one
export intman check out duration faults scenario

i=0
for backend in $backends; do
  for policy in $policies; do
    for rate in $rates; do
      echo "$backend $policy $rate $((seed + i))"
      i=$((i + 1))
    done
  done
done | xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _

/usr/bin/env python3 "$here/fault_campaign_report.py" "$out"
