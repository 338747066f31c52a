#!/usr/bin/env bash
# Builds everything (Release) into build/ and runs the whole test suite with ctest.
# Installs the Debian packages it needs first (scripts/install-deps.sh; as root or with sudo).
#
#   scripts/test.sh                  install, configure, build, test
#   BUILD_DIR=... CTEST_ARGS="-R FastMarching" scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
scripts/install-deps.sh --bench  # --bench: CGAL, the exact ground truth some tests use
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
[ -f "$BUILD_DIR/CMakeCache.txt" ] || cmake -S . -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j "$(nproc)"
cd "$BUILD_DIR"
# shellcheck disable=SC2086
ctest --output-on-failure -j "$(nproc)" ${CTEST_ARGS:-}
