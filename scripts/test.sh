#!/usr/bin/env bash
# Builds everything (Release) into build/ and runs the whole test suite with ctest, then the
# fuzz smoke: the libFuzzer targets built with clang into build-fuzz/ (scripts/fuzz-build.sh)
# and run by ctest for GEODESIC_FUZZ_SMOKE_SECONDS (10) each from the kept corpus.
# Installs the Debian packages it needs first (scripts/install-deps.sh; as root or with sudo).
#
#   scripts/test.sh                  install, configure, build, test, fuzz smoke
#   BUILD_DIR=... CTEST_ARGS="-R FastMarching" scripts/test.sh
#   FUZZ_SMOKE=0 scripts/test.sh     without the fuzz smoke
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
scripts/install-deps.sh --bench  # --bench: CGAL, the exact ground truth some tests use
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
[ -f "$BUILD_DIR/CMakeCache.txt" ] || cmake -S . -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j "$(nproc)"
# shellcheck disable=SC2086
(cd "$BUILD_DIR" && ctest --output-on-failure -j "$(nproc)" ${CTEST_ARGS:-})

if [ "${FUZZ_SMOKE:-1}" != 0 ]; then
  scripts/fuzz-build.sh
  (cd "${FUZZ_BUILD_DIR:-build-fuzz}" && ctest --output-on-failure -j "$(nproc)" -L fuzz)
fi
