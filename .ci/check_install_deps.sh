#!/usr/bin/env bash
# usage: .ci/check_install_deps.sh BUILD_DIR
# Checks that every Debian package the build in BUILD_DIR used is one that
# scripts/install-deps.sh installs (a fresh machine has nothing else), with the
# project's shared tool. CI always has that tool, so a missing one is a broken
# set-up: one line, exit 2. INTMAN_CHECK_INSTALL_DEPS names the tool exactly
# (no search); otherwise ../shared/tools/check-install-deps beside the clone,
# then /work/shared/tools/check-install-deps.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: .ci/check_install_deps.sh BUILD_DIR}

if [ -n "${INTMAN_CHECK_INSTALL_DEPS:-}" ]; then
  candidates=("$INTMAN_CHECK_INSTALL_DEPS")
else
  candidates=(../shared/tools/check-install-deps /work/shared/tools/check-install-deps)
fi
tool=""
for candidate in "${candidates[@]}"; do
  if [ -x "$candidate" ]; then
    tool=$candidate
    break
  fi
done
if [ -z "$tool" ]; then
  echo "ci: error: check-install-deps not found (looked at ${candidates[*]}; INTMAN_CHECK_INSTALL_DEPS names it): $build cannot be checked" >&2
  exit 2
fi
echo "ci: $tool $build"
exec "$tool" "$build" scripts/install-deps.sh
