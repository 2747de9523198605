#!/usr/bin/env bash
# Runs a campaign of streams on the kinematic backend (every policy x rate x
# seed), saves every problem the solver failed on, checks each stream with
# intman-check, asks Ipopt for its verdict on every failed problem, and writes
# a report (tools/stream_campaign_report.py): streams.csv, failures.csv,
# deferrals.csv and a printed summary. Issue 17's campaign is the default:
# sim-2, the six heuristics x 0.05 ... 0.3 x seeds 101-130, 300 s streams.
# Usage: tools/stream_campaign.sh OUT_DIR [BUILD_DIR] [-- more intman run options]
#   env: POLICIES (default: every policy of `intman policies`), RATES, SEEDS
#   (a `seq` range "FIRST LAST"), DURATION, PLAN_STEP, SCENARIO, JOBS, CHECK
#   (the intman-check to use; default BUILD_DIR/intman-check)
# OUT_DIR must not exist or be empty: the script writes only there.
set -euo pipefail
out=${1:?usage: stream_campaign.sh OUT_DIR [BUILD_DIR] [-- more intman run options]}
shift
build=build
if [ $# -gt 0 ] && [ "$1" != "--" ]; then build=$1; shift; fi
if [ $# -gt 0 ] && [ "$1" = "--" ]; then shift; fi
extra=("$@")
here=$(cd "$(dirname "$0")" && pwd)
intman=$(cd "$build" && pwd)/intman
check=${CHECK:-$(cd "$build" && pwd)/intman-check}
policies=${POLICIES:-$("$intman" policies --names | tr '\n' ' ')}
rates=${RATES:-"0.05 0.1 0.15 0.2 0.3"}
seeds=${SEEDS:-"101 130"}
duration=${DURATION:-300}
plan_step=${PLAN_STEP:-1.0}
scenario=${SCENARIO:-sim-2}
jobs=${JOBS:-$(nproc)}

if [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then
  echo "stream_campaign.sh: $out: exists and is not empty (give a new directory)" >&2
  exit 2
fi
mkdir -p "$out/streams"
{
  src=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$build/CMakeCache.txt" 2>/dev/null || true)
  echo "intman: $intman (source ${src:-?} at $(git -C "${src:-.}" describe --always --dirty 2>/dev/null || echo unknown))"
  echo "scenario: $scenario; policies: $policies; rates: $rates; seeds: $seeds"
  echo "duration_s: $duration; plan_step_s: $plan_step; extra run options: ${extra[*]:-none}"
} > "$out/campaign.txt"

# One stream: run it, check it, and replay its failed problems against Ipopt.
one() {
  local policy=$1 rate=$2 seed=$3
  local dir="$out/streams/$policy-$rate-$seed"
  local rc=0
  "$intman" run --quiet --backend kinematic --scenario "$scenario" --policy "$policy" \
    --rate "$rate" --seed "$seed" --duration "$duration" --plan-step "$plan_step" \
    --save-problems failed --out "$dir" "${extra[@]}" > "$dir.log" 2>&1 || rc=$?
  # Exit status 3 (a safety violation) still leaves a run directory to report.
  if [ $rc -ne 0 ] && [ $rc -ne 3 ]; then
    echo "stream_campaign.sh: $policy $rate $seed: intman run exit $rc: $(tail -1 "$dir.log")" >&2
    return 255  # stops xargs
  fi
  "$check" "$dir" --json "$dir/check.json" > "$dir/check.log" 2>&1 || true
  if [ -s "$dir/problems.jsonl" ]; then
    # Exit 1 means a disagreement: that is what the report lists.
    "$intman" replay "$dir/problems.jsonl" --compare ipopt --quiet --csv "$dir/verdicts.csv" \
      > "$dir/verdicts.log" 2>&1 || true
  fi
  echo "$policy $rate $seed" >&2
}
export -f one
export out intman check scenario duration plan_step
export extra_joined="${extra[*]:-}"

list=()
for p in $policies; do
  for r in $rates; do
    for s in $(seq $seeds); do list+=("$p $r $s"); done
  done
done
echo "stream_campaign.sh: ${#list[@]} streams on $jobs jobs -> $out" >&2
start=$(date +%s)
# `extra` does not cross into the subshells as an array: pass it word by word.
printf '%s\n' "${list[@]}" |
  xargs -P "$jobs" -L 1 bash -c 'extra=($extra_joined); one "$@"' _
echo "stream_campaign.sh: done in $(( $(date +%s) - start )) s" >&2
python3 "$here/stream_campaign_report.py" "$out"
