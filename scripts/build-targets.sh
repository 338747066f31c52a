#!/usr/bin/env bash
# Configures BUILD_DIR (Release, Ninja when present) unless it is configured already, then builds
# the given targets, quietly: what the demo and the figure script need before they run.
#
#   scripts/build-targets.sh NAME BUILD_DIR TARGET...    (NAME prefixes the progress lines)
set -euo pipefail
name=${1:?usage: build-targets.sh NAME BUILD_DIR TARGET...}
build_dir=${2:?usage: build-targets.sh NAME BUILD_DIR TARGET...}
shift 2
cd "$(dirname "$0")/.."
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  echo "$name: configuring $build_dir/"
  generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$build_dir" --target "$@" -j "$(nproc)" >/dev/null
