#!/usr/bin/env bash
# Configures and builds the libFuzzer targets (clang, ASan + UBSan) into build-fuzz/: only the
# core, the upload assembly and tests/fuzz. Used by scripts/test.sh (smoke) and scripts/fuzz.sh.
#
#   scripts/fuzz-build.sh            FUZZ_BUILD_DIR=... to build elsewhere
set -euo pipefail
cd "$(dirname "$0")/.."

FUZZ_BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
# shellcheck disable=SC2054  # "address,undefined" is one value
args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14
      -DGEODESIC_BUILD_FUZZERS=ON -DGEODESIC_SANITIZE=address,undefined
      -DGEODESIC_BUILD_TESTS=OFF -DGEODESIC_BUILD_BENCHMARKS=OFF)
command -v ninja >/dev/null && args+=(-G Ninja)
command -v ccache >/dev/null && args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
[ -f "$FUZZ_BUILD_DIR/CMakeCache.txt" ] || cmake -S . -B "$FUZZ_BUILD_DIR" "${args[@]}"
cmake --build "$FUZZ_BUILD_DIR" -j "$(nproc)" --target geodesic_fuzzers
