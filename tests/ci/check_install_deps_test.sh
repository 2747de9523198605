#!/usr/bin/env bash
# usage: check_install_deps_test.sh SOURCE_DIR SCRATCH_DIR
# .ci/check_install_deps.sh with its tool missing, failing and passing: a
# missing tool is one line and a non-zero exit (issue 33 item 7; it warned and
# passed before), and the tool's verdict is CI's.
set -uo pipefail
src=$1 scratch=$2
rm -rf "$scratch" && mkdir -p "$scratch"
fail() { echo "FAIL: $*"; exit 1; }

out=$(INTMAN_CHECK_INSTALL_DEPS=$scratch/no-such-tool bash "$src/.ci/check_install_deps.sh" build 2>&1)
rc=$?
[ "$rc" -ne 0 ] || fail "a missing tool passed: $out"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "not one line: $out"
[[ $out == *check-install-deps*no-such-tool* ]] || fail "the line does not name the tool: $out"

printf '#!/bin/sh\necho "$@" > %s/args\nexit %s\n' "$scratch" 0 > "$scratch/pass"
printf '#!/bin/sh\nexit 3\n' > "$scratch/broken"
chmod +x "$scratch/pass" "$scratch/broken"
INTMAN_CHECK_INSTALL_DEPS=$scratch/pass bash "$src/.ci/check_install_deps.sh" some-build >/dev/null ||
  fail "a passing tool failed"
[ "$(cat "$scratch/args")" = "some-build scripts/install-deps.sh" ] || fail "tool got: $(cat "$scratch/args")"
INTMAN_CHECK_INSTALL_DEPS=$scratch/broken bash "$src/.ci/check_install_deps.sh" build >/dev/null &&
  fail "a failing tool passed"
echo "ok"
