#!/usr/bin/env bash
# Runs every policy of the registry (intman policies) at several rates (300 s streams) on a backend
# (SUMO by default), checks each run with intman-check, and prints a table of
# J, weighted TTC, throughput, safety violations (controller monitor, SUMO's
# collision list, the independent checker), failed solves and wall time.
# Usage: tools/policy_matrix.sh OUT_ROOT [BUILD_DIR]
#   env: POLICIES, RATES, PLAN_STEP, SEED, SCENARIO, BACKEND (sumo|kinematic), DURATION
set -euo pipefail
out_root=${1:?usage: policy_matrix.sh OUT_ROOT [BUILD_DIR]}
build=${2:-build}
policies=${POLICIES:-$("$build/intman" policies --names | tr '\n' ' ')}
rates=${RATES:-"0.05 0.1 0.2"}
plan_step=${PLAN_STEP:-1.0}
seed=${SEED:-7}
scenario=${SCENARIO:-sim-2}
backend=${BACKEND:-sumo}
duration=${DURATION:-300}
mkdir -p "$out_root"
table="$out_root/table.csv"
echo "policy,rate,plan_step_s,backend,robots,counted,objective_m,ttc_weighted_s,throughput_per_s,safety_violations,world_collisions,checker_violations,solver_failures,fallbacks,wall_s" > "$table"
for policy in $policies; do
  for rate in $rates; do
    dir="$out_root/${policy}-r${rate}-h${plan_step}"
    echo ">> $policy rate $rate h $plan_step ($backend)" >&2
    # Exit status 3 (a violation) still leaves a run directory to tabulate.
    "$build/intman" run --quiet --backend "$backend" --scenario "$scenario" --policy "$policy" \
      --rate "$rate" --plan-step "$plan_step" --seed "$seed" --duration "$duration" \
      --out "$dir" >/dev/null || [ $? -eq 3 ]
    checker=$("$build/intman-check" "$dir" --json "$dir/check.json" >/dev/null; jq '.total_violations' "$dir/check.json" 2>/dev/null || echo "?")
    jq -r --arg p "$policy" --arg r "$rate" --arg h "$plan_step" --arg c "$checker" \
      '[$p, $r, $h, .backend, .robots_admitted, .counted_robots, (.objective|.*1000|round/1000),
        (.ttc_weighted|.*1000|round/1000), (.throughput|.*10000|round/10000), .safety_violations,
        (.world_collisions // 0), $c,
        .solver_failures, .fallbacks, (.wall_time_s|.*10|round/10)] | @csv' "$dir/summary.json" | tr -d '"' >> "$table"
  done
done
column -s, -t < "$table"
