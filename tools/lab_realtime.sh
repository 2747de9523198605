#!/usr/bin/env bash
# The lab in real time: intman-fleet (eight emulated robots, their XBee links
# and Motive, over UDP on this host) in one process, `intman run --backend
# lab` in another, for DURATION seconds of arrivals; then the checker on the
# run and the control loop's lateness (summary.json's step_lateness_s); then
# the recorded session replayed, and its decisions compared.
#   tools/lab_realtime.sh OUT [DURATION] [BUILD_DIR] [intman-fleet options...]
set -euo pipefail
out=${1:?usage: tools/lab_realtime.sh OUT [DURATION] [BUILD_DIR] [fleet options]}
duration=${2:-600}
build=${3:-build}
shift $(( $# < 3 ? $# : 3 ))
here=$(cd "$(dirname "$0")/.." && pwd)
config="$here/lab/realtime.toml"
"$build/intman-fleet" --lab-config "$config" --duration $((duration + 120)) --mocap-noise 0.001 "$@" \
  > "$out.fleet.jsonl" &
fleet=$!
trap 'kill $fleet 2>/dev/null || true' EXIT
sleep 0.5
"$build/intman" run --scenario lab --backend lab --lab-config "$config" --duration "$duration" \
  --warmup 0 --quiet --out "$out"
kill -INT $fleet 2>/dev/null || true
wait $fleet 2>/dev/null || true
"$build/intman-check" "$out" --no-dynamics --zone-margin 0.075 --max-tracking-error 0.075 \
  --pose-tol 0.005 | grep -E "tracking:|world poses:|result:"
python3 - "$out" <<'PY'
import csv, json, sys
s = json.load(open(f"{sys.argv[1]}/summary.json"))
l = s["step_lateness_s"]
print(f"control loop lateness over {l['steps']} steps [ms]: median {1e3*l['p50']:.3f}, "
      f"p90 {1e3*l['p90']:.3f}, p99 {1e3*l['p99']:.3f}, p99.9 {1e3*l['p999']:.3f}, "
      f"max {1e3*l['max']:.3f}; missed deadlines {s['missed_deadlines']}")
rows = list(csv.DictReader(open(f"{sys.argv[1]}/lab_robots.csv")))
print("crossings per robot:", " ".join(r["crossings"] for r in rows),
      "| faults:", sum(1 for r in rows if r["fault"]))
PY
tail -1 "$out.fleet.jsonl"
# The session played back through the backend and the controller: the same
# datagrams and decisions (lab/README.md, "Replaying a session").
rm -rf "$out.replay"
"$build/intman" run --scenario lab --backend lab --lab-config "$config" --duration "$duration" \
  --warmup 0 --quiet --out "$out.replay" --replay-session "$out/lab_session.jsonl.gz" | tail -2 | head -1
for f in lab_log.jsonl world_poses.csv trajectories.csv robots.csv; do
  cmp "$out/$f" "$out.replay/$f"
done
echo "replay: $(zcat "$out/lab_session.jsonl.gz" | wc -l) events of $(du -h "$out/lab_session.jsonl.gz" | cut -f1), lab_log.jsonl world_poses.csv trajectories.csv robots.csv the same"
