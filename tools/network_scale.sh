#!/usr/bin/env bash
# What a network run costs against the network's size (issue 32, item 9;
# docs/design.md §18.5): square grids of N x N junctions made by
# `intman network grid` (the paper's junction, links of 14 m), each run at one
# demand per entry lane for DURATION seconds of arrivals, in each world. Per
# run: junctions, robots, the most in the network at once (from
# trajectories.csv), simulated time, the run loop's wall time (summary.json
# wall_time_s) and the whole command's, peak memory, the real-time factor,
# the wall time per simulated second and per junction-step.
#
#   tools/network_scale.sh OUT [--sizes 1,2,3,5,10] [--rate 0.12]
#                              [--duration 600] [--worlds kinematic,sumo]
#                              [--policy ttr] [--seed 1]
#
# Writes OUT/scale.csv (pandas reads it) and prints it as a table. One run at
# a time (a run is one thread): run it on an idle machine. Needs GNU time
# (/usr/bin/time, Debian package `time`) for the peak memory.
set -euo pipefail

usage() {
  sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'
  exit "${1:-2}"
}
[[ ${1:-} == -h || ${1:-} == --help ]] && usage 0
[[ $# -ge 1 && $1 != -* ]] || usage
out=$1
shift
sizes=1,2,3,5,10 rate=0.12 duration=600 worlds=kinematic,sumo policy=ttr seed=1
while [[ $# -gt 0 ]]; do
  [[ $1 == -h || $1 == --help ]] && usage 0
  [[ $# -ge 2 ]] || { echo "network_scale.sh: $1 needs a value" >&2; exit 2; }
  case $1 in
    --sizes) sizes=$2 ;;
    --rate) rate=$2 ;;
    --duration) duration=$2 ;;
    --worlds) worlds=$2 ;;
    --policy) policy=$2 ;;
    --seed) seed=$2 ;;
    *) echo "network_scale.sh: unknown option $1" >&2 && exit 2 ;;
  esac
  shift 2
done
here=$(cd "$(dirname "$0")/.." && pwd)
intman=${INTMAN:-$here/build/intman}
[[ -x $intman ]] || { echo "network_scale.sh: $intman: not built (set INTMAN)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "network_scale.sh: needs GNU time (apt install time)" >&2; exit 2; }
mkdir -p "$out"
csv=$out/scale.csv
echo "world,grid,junctions,robots,max_robots_at_once,sim_time_s,run_loop_wall_s,command_wall_s,peak_rss_mb,real_time_factor,wall_per_sim_s,us_per_junction_step" >"$csv"
IFS=, read -ra size_list <<<"$sizes"
IFS=, read -ra world_list <<<"$worlds"
for n in "${size_list[@]}"; do
  grid=$out/grid${n}x${n}
  "$intman" network grid --quiet --columns "$n" --rows "$n" --out "$grid"
  for world in "${world_list[@]}"; do
    run=$out/run_${world}_${n}x${n}
    echo "network_scale.sh: ${n} x ${n}, $world ..." >&2
    /usr/bin/time -f "%e %M" -o "$out/time.txt" "$intman" run --quiet --backend "$world" \
      --scenario grid3x3 --network "$grid/grid${n}x${n}.net.xml" --policy "$policy" \
      --rate "$rate" --duration "$duration" --warmup 0 --seed "$seed" --out "$run" >/dev/null
    read -r command_s rss_kb <"$out/time.txt"
    at_once=$(awk -F, 'NR > 1 { c[$1]++ } END { m = 0; for (t in c) if (c[t] > m) m = c[t]; print m }' \
      "$run/trajectories.csv")
    python3 - "$run/summary.json" "$world" "$n" "$at_once" "$command_s" "$rss_kb" >>"$csv" <<'EOF'
import json, sys
summary, world, n, at_once, command_s, rss_kb = sys.argv[1:]
s = json.load(open(summary))
n = int(n)
junctions = len(s.get("junctions", [])) or 1
sim, wall = s["end_time_s"], s["wall_time_s"]
steps = sim / s["sim_step_s"]
print(f"{world},{n}x{n},{junctions},{s['robots_admitted']},{at_once},{sim:.1f},{wall:.3f},"
      f"{float(command_s):.2f},{int(rss_kb) / 1024:.0f},{sim / wall:.1f},{wall / sim:.5f},"
      f"{wall * 1e6 / (junctions * steps):.2f}")
EOF
    rm -rf "$run"
  done
done
rm -f "$out/time.txt"
column -s, -t <"$csv"
