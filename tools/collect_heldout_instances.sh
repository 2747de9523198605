#!/usr/bin/env bash
# Collects the held-out agreement set (issue 17): problems (10) and (12) from
# 300 streams that no solver work was tuned on. The six heuristics (every
# policy `intman policies` had when the set was made) at 0.05, 0.1, 0.15, 0.2
# and 0.3 robots/lane/s, sim-2, kinematic backend: 8 streams per policy and
# rate at plan step 1.0 s (120 s) and 2 at plan step 0.1 s (30 s). Each stream
# has a seed of its own, 5001 ... 5300 (the tuning set,
# tools/collect_instances.sh, used seed 11 only).
# Deterministic: the same binary gives the same problems in the same order (every
# field but the measured solve_time_s).
# Usage: tools/collect_heldout_instances.sh OUT_FILE [BUILD_DIR] [--check]
#        tools/collect_heldout_instances.sh --list   (the streams, one a line)
#   --check: then solve every problem with ipm and Ipopt (intman replay
#   --compare ipopt) in JOBS processes, write OUT_FILE.agreement.csv and print
#   the totals. env: JOBS (default nproc); LIMIT: only the first LIMIT streams
#   of the list (a smoke test; the held-out set is all of them)
set -euo pipefail
usage="usage: collect_heldout_instances.sh OUT_FILE [BUILD_DIR] [--check] | --list"
out=${1:?$usage}
shift
build=build
if [ $# -gt 0 ] && [ "$1" != "--check" ]; then build=$1; shift; fi
check=false
if [ $# -gt 0 ] && [ "$1" = "--check" ]; then check=true; fi

# The policies the set was made with, in its order (a stream's seed is its
# place in the list): not the registry's list, which has grown since.
policies="fcfs cfifo ttr pdt cdt random"
list=()
seed=5000
for p in $policies; do
  for r in 0.05 0.1 0.15 0.2 0.3; do
    for _ in 1 2 3 4 5 6 7 8; do
      seed=$((seed + 1)); list+=("h1-$p-$r-$seed $p $r $seed 1.0 120")
    done
    for _ in 1 2; do
      seed=$((seed + 1)); list+=("h01-$p-$r-$seed $p $r $seed 0.1 30")
    done
  done
done
if [ "$out" = "--list" ]; then printf '%s\n' "${list[@]}"; exit 0; fi
if [ -n "${LIMIT:-}" ]; then list=("${list[@]:0:$LIMIT}"); fi
intman=$(cd "$build" && pwd)/intman
jobs=${JOBS:-$(nproc)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
one() {  # name policy rate seed plan_step duration
  "$intman" run --backend kinematic --scenario sim-2 --warmup 0 --quiet --save-problems all \
    --policy "$2" --rate "$3" --seed "$4" --plan-step "$5" --duration "$6" \
    --out "$work/$1" > "$work/$1.log" 2>&1 || {
    echo "collect_heldout_instances.sh: $1: intman run failed: $(tail -1 "$work/$1.log")" >&2
    return 255
  }
  echo "$1: $(wc -l < "$work/$1/problems.jsonl") problems" >&2
}
export -f one
export intman work
echo "collect_heldout_instances.sh: ${#list[@]} streams on $jobs jobs" >&2
printf '%s\n' "${list[@]}" | xargs -P "$jobs" -L 1 bash -c 'one "$@"' _
# Concatenate in the list's order, so the file does not depend on the schedule.
for entry in "${list[@]}"; do cat "$work/${entry%% *}/problems.jsonl"; done > "$work/all.jsonl"
mv "$work/all.jsonl" "$out"
echo "$(wc -l < "$out") problems from ${#list[@]} streams -> $out" >&2
$check || exit 0

# The check: JOBS interleaved slices (every JOBS-th line), one replay each.
n=$(wc -l < "$out")
for ((j = 0; j < jobs; ++j)); do
  awk -v j="$j" -v k="$jobs" '(NR - 1) % k == j' "$out" > "$work/slice$j.jsonl"
  "$intman" replay "$work/slice$j.jsonl" --compare ipopt --quiet --csv "$work/slice$j.csv" \
    > "$work/slice$j.log" 2>&1 &
done
wait  # replay exits 1 on a disagreement: the totals below list it
# One CSV with the line numbers of OUT_FILE (slice j's line i is line (i-1)*JOBS+j+1).
{
  head -1 "$work/slice0.csv"
  for ((j = 0; j < jobs; ++j)); do
    awk -F, -v OFS=, -v j="$j" -v k="$jobs" 'NR > 1 { $1 = ($1 - 1) * k + j + 1; print }' \
      "$work/slice$j.csv"
  done | sort -t, -k1,1n
} > "$out.agreement.csv"
for ((j = 0; j < jobs; ++j)); do tail -1 "$work/slice$j.log"; done
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  { n++; r = $c["reference_status"]; s = $c["candidate_status"]; ref[r]++
    if (r == "optimal" && s != "optimal") bad++
    if (r == "optimal" && s == "optimal") {
      both++; if ($c["objective_rel_diff"] + 0 > worst) worst = $c["objective_rel_diff"] + 0 }
    if ($c["candidate_violation"] + 0 > viol) viol = $c["candidate_violation"] + 0 }
  END {
    printf "held-out set: %d problems; Ipopt:", n
    for (r in ref) printf " %s %d", r, ref[r]
    printf "\n  ipm not optimal where Ipopt is: %d; both optimal: %d; largest relative objective difference: %.3g; largest constraint violation of ipm: %.3g\n", bad, both, worst, viol
  }' "$out.agreement.csv"
echo "-> $out.agreement.csv" >&2
