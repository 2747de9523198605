#!/usr/bin/env bash
# Builds the fuzz targets (fuzz/CMakeLists.txt, clang + libFuzzer) and runs
# each for RUNS executions (default 10^6): the NatNet decoder from the real
# datagrams as seeds, the robot link's frame reader and decoder from nothing,
# the learned policy loader, the replay buffer loader and the lab session
# reader from files of their own kind.
# Needs Debian's clang and libclang-rt-14-dev. Usage: tools/fuzz.sh [RUNS]
#   env: FUZZ_BUILD: the build directory (default build-fuzz)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-1000000}
b=${FUZZ_BUILD:-build-fuzz}
cmake -S fuzz -B "$b" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$b"
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
cp tests/data/natnet/*.bin "$corpus"/
"$b"/natnet_fuzz -runs="$runs" -max_len=4096 -print_final_stats=1 "$corpus"
"$b"/link_fuzz -runs="$runs" -max_len=512 -print_final_stats=1
# Learned policy files (from the shipped ones) and replay buffers (from a
# two-tuple buffer of tests/data/training).
policies=$(mktemp -d)
buffers=$(mktemp -d)
trap 'rm -rf "$corpus" "$policies" "$buffers"' EXIT
for p in scenarios/policies/*.policy.json; do jq -c . "$p" >"$policies/$(basename "$p")"; done
cp tests/data/training/tiny.imrb "$buffers"/
"$b"/policy_fuzz -runs="$runs" -max_len=4096 -print_final_stats=1 "$policies"
"$b"/replay_fuzz -runs="$runs" -max_len=2048 -print_final_stats=1 "$buffers"
# Recorded lab sessions (an excerpt of one, plain and gzip).
sessions=$(mktemp -d)
trap 'rm -rf "$corpus" "$policies" "$buffers" "$sessions"' EXIT
cp tests/data/lab/session-excerpt.jsonl "$sessions"/
gzip -c tests/data/lab/session-excerpt.jsonl >"$sessions/session-excerpt.jsonl.gz"
"$b"/session_fuzz -runs="$runs" -max_len=16384 -print_final_stats=1 "$sessions"
