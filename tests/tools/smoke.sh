#!/usr/bin/env bash
# Smoke tests of the scripts under tools/: each runs one script on a tiny input
# (one policy, one rate, one seed, short streams, the options and environment
# the script has for that) and checks that it exits 0 and writes what it says
# it writes. tests/tools/smoke.cmake registers one ctest per script.
#   smoke.sh NAME SOURCE_DIR BUILD_DIR WORK_DIR [SETUP_WORK_DIR]
# BUILD_DIR holds intman, intman-check and intman-fleet; WORK_DIR is emptied
# first; SETUP_WORK_DIR is the work directory of the test whose output a report
# script reads (a ctest fixture).
set -euo pipefail
name=${1:?usage: smoke.sh NAME SOURCE_DIR BUILD_DIR WORK_DIR [SETUP_WORK_DIR]}
src=$(cd "$2" && pwd)
bin=$(cd "$3" && pwd)
work=$4
setup=${5:-}
tools=$src/tools
rm -rf "$work"
mkdir -p "$work"
cd "$work"

fail() {
  echo "smoke $name: $*" >&2
  exit 1
}
# Fails unless FILE exists and has at least N lines (default 1).
lines_at_least() {
  [ -f "$1" ] || fail "$1: not written"
  local n
  n=$(wc -l < "$1")
  [ "$n" -ge "${2:-1}" ] || fail "$1: $n lines, expected at least ${2:-1}"
}
# Fails unless FILE has a line matching the extended regular expression.
has_line() {
  grep -qE -- "$2" "$1" || { cat "$1" >&2; fail "$1: no line matches '$2'"; }
}
# Copies the fixture's output here, so that a report writes into a copy.
from_setup() {
  [ -d "$setup/$1" ] || fail "$setup/$1: the fixture's output is missing"
  cp -r "$setup/$1" .
}

case $name in
behaviour_fingerprint)
  # Two fingerprints of the same build are equal.
  for k in 1 2; do
    POLICIES=ttr RATES=0.1 BACKENDS=kinematic DURATION=100 JOBS=1 \
      bash "$tools/behaviour_fingerprint.sh" "runs$k" "$bin/intman" > "fp$k.txt"
  done
  [ "$(wc -l < fp1.txt)" -eq 4 ] || fail "fp1.txt: $(wc -l < fp1.txt) lines, expected 4"
  for f in robots.csv trajectories.csv collisions.csv phases.csv-untimed; do
    has_line fp1.txt "^kinematic ttr 0.1 $f [0-9a-f]{64}$"
  done
  cmp fp1.txt fp2.txt || fail "two fingerprints of one build differ"
  ;;
collect_heldout_instances)
  # The fixed list of the held-out set: 300 streams, the six heuristics in
  # their order, seeds 5001 ... 5300 by place in the list.
  bash "$tools/collect_heldout_instances.sh" --list > list.txt
  [ "$(wc -l < list.txt)" -eq 300 ] || fail "list.txt: $(wc -l < list.txt) streams, expected 300"
  [ "$(awk '{ print $2 }' list.txt | uniq | tr '\n' ' ')" = "fcfs cfifo ttr pdt cdt random " ] ||
    fail "list.txt: policies $(awk '{ print $2 }' list.txt | uniq | tr '\n' ' ')"
  awk '$4 != 5000 + NR { exit 1 }' list.txt || fail "list.txt: a seed is not 5000 + its line"
  has_line list.txt "^h1-fcfs-0.05-5001 fcfs 0.05 5001 1.0 120$"
  has_line list.txt "^h1-cfifo-0.05-5051 cfifo 0.05 5051 1.0 120$"
  has_line list.txt "^h01-random-0.3-5300 random 0.3 5300 0.1 30$"
  # Its first stream, collected and checked against Ipopt.
  LIMIT=1 JOBS=1 bash "$tools/collect_heldout_instances.sh" set.jsonl "$bin" --check > check.log 2>&1 ||
    { cat check.log >&2; fail "the script failed"; }
  lines_at_least set.jsonl 10
  n=$(wc -l < set.jsonl)
  [ "$(wc -l < set.jsonl.agreement.csv)" -eq $((n + 1)) ] || fail "agreement.csv: not one row per problem"
  has_line check.log "^held-out set: $n problems; Ipopt: "
  has_line check.log "ipm not optimal where Ipopt is: 0;"
  jq -e 'select(.problem.kind != "provisional" and .problem.kind != "coordinated")' set.jsonl > /dev/null &&
    fail "set.jsonl: a record that is not a problem (10) or (12)"
  ;;
collect_instances)
  LIMIT=1 bash "$tools/collect_instances.sh" set.jsonl "$bin" 2> log.txt
  lines_at_least set.jsonl 10
  [ "$(grep -c ': [0-9]* problems$' log.txt)" -eq 1 ] || fail "log.txt: not one run"
  has_line log.txt "^h1-fcfs-0.01: [0-9]+ problems$"
  has_line log.txt "^$(wc -l < set.jsonl) problems -> set.jsonl$"
  jq -e '.problem.node_times | length > 1' set.jsonl > /dev/null || fail "set.jsonl: not problems"
  ;;
fuzz)
  # Builds the fuzz targets (clang, libFuzzer) in a directory kept between runs.
  command -v clang++ > /dev/null || { echo "smoke fuzz: no clang++: skipped"; exit 77; }
  FUZZ_BUILD="$setup" bash "$tools/fuzz.sh" 50 > log.txt 2>&1 || { tail -30 log.txt >&2; fail "exit"; }
  [ "$(grep -c '^Done 50 runs' log.txt)" -eq 5 ] || fail "log.txt: not 5 fuzzers of 50 runs each"
  ;;
lab_compute_times)
  python3 "$tools/lab_compute_times.py" out --build "$bin" --rates 0.1 --seeds 1 > log.txt
  [ "$(wc -l < out/lab_compute_times.csv)" -eq 5 ] || fail "lab_compute_times.csv: not 4 measures"
  has_line out/lab_compute_times.csv "^measure,count,median_s,p999_s,max_s"
  has_line log.txt "^provisional solve per robot"
  ;;
lab_realtime)
  # One second of arrivals in real time (UDP on this host), then the replay.
  bash "$tools/lab_realtime.sh" run 1 "$bin" > log.txt 2>&1 || { cat log.txt >&2; fail "exit"; }
  has_line log.txt "result: OK"
  has_line log.txt "^control loop lateness over [0-9]+ steps"
  has_line log.txt "^replay: [0-9]+ events .* the same$"
  lines_at_least run.fleet.jsonl
  [ -f run/summary.json ] && [ -f run.replay/summary.json ] || fail "no run or replay"
  ;;
lab_snapshots)
  INITS=i SEEDS=1 bash "$tools/lab_snapshots.sh" out "$bin" cfifo > log.txt
  [ -f out/i-cfifo-seed1/robots.csv ] || fail "no run directory"
  lines_at_least out/snapshot_ttc.csv 2
  [ -s out/snapshot_ttc.png ] || fail "no snapshot_ttc.png"
  has_line log.txt "^cfifo +1 +[0-9]+ "
  ;;
lab_snapshot_report)
  from_setup out
  rm out/snapshot_ttc.csv out/snapshot_ttc.png
  python3 "$tools/lab_snapshot_report.py" out > log.txt
  lines_at_least out/snapshot_ttc.csv 2
  [ -s out/snapshot_ttc.png ] || fail "no snapshot_ttc.png"
  has_line log.txt "^cfifo +1 +[0-9]+ "
  ;;
learning_compare)
  STREAMS=1 HEURISTICS=ttr RATES=0.15 bash "$tools/learning_compare.sh" out "$bin" 1 sim-2 \
    > log.txt 2>&1 || { cat log.txt >&2; fail "exit"; }
  # cml, cmlcen and ttr on one stream.
  [ "$(tail -n +2 out/sim-2/streams.csv | wc -l)" -eq 3 ] || fail "streams.csv: not 3 streams"
  has_line log.txt "^sim-2: [0-9.]+ s wall"
  [ ! -e out/sim-6 ] || fail "ran a campaign it was not given"
  ;;
general_policy_compare)
  # One stream at one rate: the unseen junctions (one with an own policy, a
  # copy of the general one) and the Sim settings.
  mkdir -p own/unseen-tee-left
  cp "$src/scenarios/policies/general.policy.json" own/unseen-tee-left/best.policy.json
  STREAMS=1 RATES=0.1 SIM_RATES=0.15 OWN_DIR="$PWD/own" JUNCTIONS="unseen-tee-left unseen-cross3" \
    SIMS="sim-2 sim-8" bash "$tools/general_policy_compare.sh" out "$bin" 1 > log.txt 2>&1 ||
    { cat log.txt >&2; fail "exit"; }
  for j in unseen-cross3 sim-2; do
    has_line log.txt "^$j: [0-9.]+ s wall"
    [ "$(tail -n +2 "out/$j/streams.csv" | wc -l)" -eq "$([ "${j#sim}" != "$j" ] && echo 7 || echo 6)" ] ||
      fail "out/$j/streams.csv: not one stream per policy"
  done
  # The own policy is a seventh.
  [ "$(tail -n +2 out/unseen-tee-left/streams.csv | wc -l)" -eq 7 ] || fail "unseen-tee-left: no own policy"
  has_line log.txt "^sim-8: [0-9.]+ s wall"
  for j in unseen-cross-lr sim-6; do [ ! -e "out/$j" ] || fail "compared on $j, not named"; done
  ;;
general_policy_report)
  from_setup out
  python3 "$tools/general_policy_report.py" out/unseen-tee-left out/sim-2 out/unseen-cross3 > report.txt
  has_line report.txt "^== unseen-tee-left \(capacity [0-9.]+ robots/s\)$"
  has_line report.txt "^rate,J_general,best_heuristic,J_best,E_vs_best_%,E_vs_best_ci95,J_own,E_vs_own_%,E_vs_own_ci95,thr_fraction_general,thr_fraction_best,thr_fraction_own$"
  # The own policy is the general one: E against it is 0.
  has_line report.txt "^0.1,[0-9.]+,[a-z]+,[0-9.]+,-?[0-9.]+,[0-9.]+,[0-9.]+,0.00,0.00,"
  has_line report.txt "^== sim-2 "
  has_line report.txt "^0.15,"
  # No own policy on cross3: no own columns.
  has_line report.txt "^rate,J_general,best_heuristic,J_best,E_vs_best_%,E_vs_best_ci95,thr_fraction_general,thr_fraction_best$"
  [ "$(grep -c '^# streams failed 0, intman-check violations 0, world collisions 0$' report.txt)" -eq 3 ] ||
    fail "report.txt: not three clean campaigns"
  ;;
learning_table)
  from_setup out
  for b in "" --b; do
    python3 "$tools/learning_table.py" out/sim-2 $b > "table$b.csv"
    [ "$(wc -l < "table$b.csv")" -eq 3 ] || fail "table$b.csv: not a header, one rate and a total"
    has_line "table$b.csv" "^rate,cmlcen,ttr,J_cml,best_other,J_best_other$"
    has_line "table$b.csv" "^0.15,"
  done
  has_line table.csv "^# streams failed 0, intman-check violations 0, world collisions 0$"
  ;;
check_design_citations)
  # A design document of one section: a comment citing it passes, one citing a
  # section it lacks fails, naming the file.
  mkdir -p root/docs root/src
  printf '%s\n' '# Design' '' '## 1. The model' > root/docs/design.md
  sec='§'
  printf '// docs/design.md %s1: the model\n' "$sec" > root/src/a.cpp
  bash "$tools/check_design_citations.sh" root > ok.txt || { cat ok.txt >&2; fail "refused a good citation"; }
  printf '// docs/design.md %s9: no such section\n' "$sec" > root/src/b.cpp
  rc=0
  bash "$tools/check_design_citations.sh" root > bad.txt 2>&1 || rc=$?
  [ "$rc" -eq 1 ] || fail "exit $rc on a citation of a missing section, expected 1"
  has_line bad.txt "^src/b.cpp:1: "
  ;;
include_graph)
  # Two folders, one arrow; then a cycle and a forbidden arrow, each refused.
  mkdir -p root/src/a root/src/b
  echo '#include "b/y.hpp"' > root/src/a/x.hpp
  echo '#include "b/z.hpp"' > root/src/b/y.hpp  # its own folder's: no arrow
  bash "$tools/include_graph.sh" root > ok.txt || { cat ok.txt >&2; fail "refused a graph without a cycle"; }
  [ "$(cat ok.txt)" = "a -> b" ] || { cat ok.txt >&2; fail "ok.txt: not the one arrow a -> b"; }
  rc=0
  bash "$tools/include_graph.sh" --forbid a:b root > forbidden.txt 2>&1 || rc=$?
  [ "$rc" -eq 1 ] || fail "exit $rc on a forbidden arrow, expected 1"
  has_line forbidden.txt "forbidden arrow a -> b"
  echo '#include "a/x.hpp"' > root/src/b/y.hpp
  rc=0
  bash "$tools/include_graph.sh" root > cycle.txt 2>&1 || rc=$?
  [ "$rc" -eq 1 ] || fail "exit $rc on a cycle, expected 1"
  has_line cycle.txt "a cycle between folders"
  ;;
longest_functions)
  # A source root of one file: the two functions, longest first.
  mkdir -p root/src
  printf '%s\n' 'int Short() { return 1; }' '' 'int Long(int a) {' '  int b = a;' '  return b;' '}' \
    > root/src/a.cpp
  bash "$tools/longest_functions.sh" 5 root > out.txt
  [ "$(cat out.txt)" = "$(printf '4 src/a.cpp:3 Long\n1 src/a.cpp:1 Short')" ] ||
    { cat out.txt >&2; fail "out.txt: not the two functions, longest first"; }
  ;;
policy_matrix)
  POLICIES=ttr RATES=0.1 BACKEND=kinematic DURATION=100 bash "$tools/policy_matrix.sh" out "$bin" \
    > log.txt 2> err.txt
  [ "$(wc -l < out/table.csv)" -eq 2 ] || fail "table.csv: not a header and one run"
  has_line out/table.csv "^ttr,0.1,1.0,kinematic,[0-9]+,[0-9]+,.*,0,0,0,0,0,"
  [ -f out/ttr-r0.1-h1.0/check.json ] || fail "the run was not checked"
  ;;
fault_campaign)
  POLICIES=ttr RATES=0.1 BACKENDS=kinematic DURATION=120 JOBS=1 \
    bash "$tools/fault_campaign.sh" out "$bin" > log.txt 2>&1 || { cat log.txt >&2; fail "exit"; }
  [ -f out/runs/kinematic-ttr-0.1/faults.csv ] || fail "no run"
  [ -f out/runs/kinematic-ttr-0.1.check ] || fail "the run was not checked"
  [ "$(tail -n +2 out/runs.csv | wc -l)" -eq 1 ] || fail "runs.csv: not one run"
  has_line log.txt "^runs: 1 "
  has_line log.txt "^collisions: 0;"
  ;;
fault_campaign_report)
  from_setup out
  rm out/runs.csv out/faults.csv
  python3 "$tools/fault_campaign_report.py" out > log.txt
  [ "$(tail -n +2 out/runs.csv | wc -l)" -eq 1 ] || fail "runs.csv: not one run"
  lines_at_least out/faults.csv 2
  has_line log.txt "^faults that began: stalls "
  ;;
stream_campaign)
  POLICIES=ttr RATES=0.1 SEEDS="1 1" DURATION=30 JOBS=1 \
    bash "$tools/stream_campaign.sh" out "$bin" -- --warmup 0 > log.txt 2>&1 ||
    { cat log.txt >&2; fail "exit"; }
  [ -f out/streams/ttr-0.1-1/check.json ] || fail "the stream was not checked"
  has_line out/campaign.txt "extra run options: --warmup 0"
  [ "$(tail -n +2 out/streams.csv | wc -l)" -eq 1 ] || fail "streams.csv: not one stream"
  lines_at_least out/deferrals.csv 2
  has_line log.txt "^streams: 1; intman-check OK: 1;"
  ;;
stream_campaign_report)
  from_setup out
  rm out/streams.csv out/failures.csv out/deferrals.csv
  python3 "$tools/stream_campaign_report.py" out --before out > log.txt
  [ "$(tail -n +2 out/streams.csv | wc -l)" -eq 1 ] || fail "streams.csv: not one stream"
  lines_at_least out/failures.csv 1
  has_line out/deferrals.csv "^policy,rate,.*before"
  has_line log.txt "^streams: 1; intman-check OK: 1;"
  ;;
tracking_error_sweep)
  SEEDS=1 POLICIES=ttr B_FRACTIONS=0,0.1 RATES=0.1 JOBS=1 \
    bash "$tools/tracking_error_sweep.sh" out "$bin" > log.txt 2>&1 || { cat log.txt >&2; fail "exit"; }
  # Two settings x one rate x two bounds b.
  [ "$(wc -l < out/fig14.csv)" -eq 5 ] || fail "fig14.csv: not 4 points"
  [ -s out/fig14.png ] || fail "no fig14.png"
  has_line log.txt "^sim-2  rate 0.1 "
  ;;
tracking_error_report)
  from_setup out
  rm out/fig14.csv out/fig14.png
  python3 "$tools/tracking_error_report.py" out > log.txt
  [ "$(wc -l < out/fig14.csv)" -eq 5 ] || fail "fig14.csv: not 4 points"
  [ -s out/fig14.png ] || fail "no fig14.png"
  has_line log.txt "^sim-1  rate 0.1 +b 0 "
  ;;
network_scale)
  # Grids of 1 and 4 junctions, both worlds, short streams: a row each, the
  # most robots at once within what was admitted; its usage line.
  INTMAN=$bin/intman bash "$tools/network_scale.sh" out --sizes 1,2 --duration 30 > log.txt 2>&1 ||
    { cat log.txt >&2; fail "exit"; }
  [ "$(wc -l < out/scale.csv)" -eq 5 ] || fail "out/scale.csv: $(wc -l < out/scale.csv) lines, expected 5"
  for row in "kinematic,1x1,1," "sumo,1x1,1," "kinematic,2x2,4," "sumo,2x2,4,"; do
    has_line out/scale.csv "^$row[0-9]+,[0-9]+,"
  done
  awk -F, 'NR > 1 && !($5 > 0 && $5 <= $4 && $10 > 0) { exit 1 }' out/scale.csv ||
    { cat out/scale.csv >&2; fail "out/scale.csv: a row without robots, or more at once than admitted"; }
  bash "$tools/network_scale.sh" --help > help.txt
  has_line help.txt "^  tools/network_scale.sh OUT"
  if bash "$tools/network_scale.sh" out2 --rate > bad.txt 2>&1; then fail "--rate without a value: exit 0"; fi
  has_line bad.txt "needs a value"
  ;;
vp_scaling)
  DURATION=40 bash "$tools/vp_scaling.sh" out "$bin" > log.txt 2>&1 || { cat log.txt >&2; fail "exit"; }
  has_line log.txt "^phases [0-9]+ \| max \|V_p\| [0-9]+ \| log-log slope of phase time against \|V_p\|: -?[0-9.]+$"
  lines_at_least out/phases.csv 3
  ;;
*)
  fail "no smoke test of that name (tests/tools/smoke.sh)"
  ;;
esac
echo "smoke $name: OK"
