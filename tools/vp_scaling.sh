#!/usr/bin/env bash
# How the whole coordinated phase scales with |V_p|: runs the long-approach
# scenario (40 m approaches, 0.4 robots/lane/s: queues of up to ~250 robots in
# the provisional phase), reads phases.csv (n_provisional = |V_p(k)|; the time of
# phase k = precedence_s + solve_s) and fits log(time) = a + b log|V_p| by least
# squares over the phases with |V_p| >= MIN_VP. Prints b; flat per-robot cost
# means b <= 1.
# Usage: tools/vp_scaling.sh OUT_DIR [BUILD_DIR]   (env: SEED, DURATION, MIN_VP, SOLVER)
set -euo pipefail
out=${1:?usage: vp_scaling.sh OUT_DIR [BUILD_DIR]}
build=${2:-build}
"$build/intman" run --backend kinematic --scenario long-approach --seed "${SEED:-3}" \
  --duration "${DURATION:-300}" --warmup 10 --solver "${SOLVER:-ipm}" --quiet --out "$out" >&2
awk -F, -v min_vp="${MIN_VP:-5}" '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  {
    vp = $col["n_provisional"]; s = $col["precedence_s"] + $col["solve_s"]
    if (vp >= min_vp && s > 0) { x = log(vp); y = log(s); n++; sx += x; sy += y; sxx += x * x; sxy += x * y }
    if (vp > max_vp) max_vp = vp
  }
  END {
    if (n < 3) { print "vp_scaling: fewer than 3 phases with |V_p| >= " min_vp > "/dev/stderr"; exit 1 }
    b = (n * sxy - sx * sy) / (n * sxx - sx * sx)
    printf "phases %d | max |V_p| %d | log-log slope of phase time against |V_p|: %.3f\n", n, max_vp, b
  }' "$out/phases.csv"
