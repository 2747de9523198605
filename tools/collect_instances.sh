#!/usr/bin/env bash
# Collects instances of problems (10) and (12) from real streams, for checking a
# solver against Ipopt (intman replay --compare ipopt). Every heuristic policy
# at rates 0.01 ... 0.3 on sim-2, kinematic backend, plan step 1.0 s, and a
# smaller set at plan step 0.1 s. Deterministic: the same binary gives the same
# problems (every field but the measured solve_time_s).
# Usage: tools/collect_instances.sh OUT_FILE [BUILD_DIR]
#   env: LIMIT: only the first LIMIT runs (a smoke test; the set is all 48)
set -euo pipefail
out=${1:?usage: collect_instances.sh OUT_FILE [BUILD_DIR]}
build=${2:-build}
intman="$build/intman"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The six heuristics the set was collected with (not the registry's list, which
# grows): the same command keeps giving the same set.
policies="fcfs cfifo ttr pdt cdt random"
runs=0
run() {  # name, then intman run arguments
  local name=$1; shift
  runs=$((runs + 1))
  if [ -n "${LIMIT:-}" ] && [ "$runs" -gt "$LIMIT" ]; then return 0; fi
  "$intman" run --backend kinematic --scenario sim-2 --seed 11 --warmup 0 --quiet \
    --save-problems all --out "$work/$name" "$@" > "$work/$name.log"
  cat "$work/$name/problems.jsonl" >> "$work/all.jsonl"
  echo "$name: $(wc -l < "$work/$name/problems.jsonl") problems" >&2
}
for p in $policies; do
  for r in 0.01 0.05 0.1 0.2 0.3; do
    run "h1-$p-$r" --policy "$p" --rate "$r" --duration 120 --plan-step 1
  done
  for r in 0.01 0.1 0.3; do
    run "h01-$p-$r" --policy "$p" --rate "$r" --duration 30 --plan-step 0.1
  done
done
mv "$work/all.jsonl" "$out"
echo "$(wc -l < "$out") problems -> $out" >&2
