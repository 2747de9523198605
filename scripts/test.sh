#!/usr/bin/env bash
# Build (Release) and run the whole test suite with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release
cmake --build --preset release -j "$(nproc)"
ctest --preset release -j "$(nproc)"
