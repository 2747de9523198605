#!/usr/bin/env bash
# The paper's snapshot experiments (§VII.B, Fig. 17c) on the fleet emulator in
# lock step: initializations (i), (ii), (iii) of lab/snapshot-*.toml, 3 runs
# each (seeds 1-3: the emulator's noise and the priorities) per policy, each
# run checked by intman-check; then tools/lab_snapshot_report.py draws the TTC
# box plots per policy.
#   tools/lab_snapshots.sh OUT [BUILD_DIR] [POLICY...]
#   env: INITS (default "i ii iii"), SEEDS (default "1 2 3")
set -euo pipefail
out=${1:?usage: tools/lab_snapshots.sh OUT [BUILD_DIR] [POLICY...]}
build=${2:-build}
shift $(( $# < 2 ? $# : 2 ))
policies=("$@")
[ ${#policies[@]} -gt 0 ] || policies=(cml cfifo ttr pdt cdt ocp bestseq combined)
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
for init in ${INITS:-i ii iii}; do
  for policy in "${policies[@]}"; do
    for seed in ${SEEDS:-1 2 3}; do
      run="$out/$init-$policy-seed$seed"
      "$build/intman" run --scenario lab --backend lab --lab-config "$here/lab/snapshot-$init.toml" \
        --policy "$policy" --seed "$seed" --duration 120 --warmup 0 --quiet --out "$run" >/dev/null
      "$build/intman-check" "$run" --no-dynamics --zone-margin 0.075 --max-tracking-error 0.075 \
        --pose-tol 0.005 -q
    done
  done
done
python3 "$here/tools/lab_snapshot_report.py" "$out"
