#!/usr/bin/env bash
# Runs every heuristic policy at several rates (300 s streams) on the kinematic
# backend, checks each run with intman-check, and prints a table of J, weighted
# TTC, throughput, safety violations, failed solves and wall time.
# Usage: tools/policy_matrix.sh OUT_ROOT [BUILD_DIR]   (env: POLICIES, RATES, PLAN_STEP, SEED, SCENARIO)
set -euo pipefail
out_root=${1:?usage: policy_matrix.sh OUT_ROOT [BUILD_DIR]}
build=${2:-build}
policies=${POLICIES:-"fcfs cfifo ttr pdt cdt random"}
rates=${RATES:-"0.05 0.1 0.2"}
plan_step=${PLAN_STEP:-1.0}
seed=${SEED:-7}
scenario=${SCENARIO:-sim-2}
mkdir -p "$out_root"
table="$out_root/table.csv"
echo "policy,rate,plan_step_s,robots,counted,objective_m,ttc_weighted_s,throughput_per_s,safety_violations,checker_violations,solver_failures,fallbacks,wall_s" > "$table"
for policy in $policies; do
  for rate in $rates; do
    dir="$out_root/${policy}-r${rate}-h${plan_step}"
    echo ">> $policy rate $rate h $plan_step" >&2
    "$build/intman" run --quiet --scenario "$scenario" --policy "$policy" --rate "$rate" \
      --plan-step "$plan_step" --seed "$seed" --duration 300 --out "$dir" >/dev/null
    checker=$("$build/intman-check" "$dir" --json "$dir/check.json" >/dev/null; jq '[.kinds[]?.count] | add // 0' "$dir/check.json" 2>/dev/null || echo "?")
    jq -r --arg p "$policy" --arg r "$rate" --arg h "$plan_step" --arg c "$checker" \
      '[$p, $r, $h, .robots_admitted, .counted_robots, (.objective|.*1000|round/1000),
        (.ttc_weighted|.*1000|round/1000), (.throughput|.*10000|round/10000), .safety_violations, $c,
        .solver_failures, .fallbacks, (.wall_time_s|.*10|round/10)] | @csv' "$dir/summary.json" | tr -d '"' >> "$table"
  done
done
column -s, -t < "$table"
