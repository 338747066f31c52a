#!/usr/bin/env bash
# Regenerates all evaluation output from a clean checkout, with one command:
#   1. scripts/run-benchmarks.sh: the measured part of docs/benchmarks.md (every table, the
#      paper's Table 1 included) and docs/images/lambda-sweep.png;
#   2. scripts/make-figures.sh: docs/images/fig*.png and docs/figures.md,
# both with the same build directory and meshes.
#
#   scripts/reproduce-evaluation.sh [--quick] [--build-dir DIR] [--meshes DIR] [--held-out DIR]
#                                   [--jobs N]
#
#   --quick        only run-benchmarks.sh --quick (bunny and camel, a few minutes): results in
#                  BUILD/bench-results/, docs/ untouched, no figures (they are always written to
#                  docs/)
#   --build-dir    build directory (default: build-bench in the repository)
#   --meshes       folder of closed meshes (default: $GEODESIC_MESHES, else ../shared/meshes
#                  beside the checkout)
#   --held-out     folder of held-out closed meshes for run-benchmarks.sh (see there)
#   --jobs N       threads for the build and for exact fields not cached yet (default: nproc)
#
# A full run took 12 minutes on 2 shared cores with the exact fields of the closed meshes cached
# (25 minutes with the cache partly filled, at load average 9); the step times are in
# docs/benchmarks.md.
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/bench-args.sh"
parse_bench_args reproduce-evaluation "$@"

start=$SECONDS
args=(--build-dir "$build" --meshes "$meshes" --jobs "$jobs")
[ -n "$held_out" ] && args+=(--held-out "$held_out")
if [ "$quick" -eq 1 ]; then
  "$root/scripts/run-benchmarks.sh" --quick "${args[@]}"
  echo "reproduce-evaluation: quick run done in $((SECONDS - start)) s; docs/ untouched" >&2
  exit 0
fi
"$root/scripts/run-benchmarks.sh" "${args[@]}"
bench_seconds=$((SECONDS - start))
# make-figures.sh builds its two programs in the same (already configured) build directory; it
# runs from the repository root and prints BUILD_DIR in docs/figures.md, hence a relative path.
BUILD_DIR="$(realpath -m --relative-to="$root" "$build")" \
  MESHES="$(realpath -m --relative-to="$root" "$meshes")" \
  "$root/scripts/make-figures.sh"
echo "reproduce-evaluation: done in $((SECONDS - start)) s (benchmarks $bench_seconds s," \
  "figures $((SECONDS - start - bench_seconds)) s): docs/benchmarks.md, docs/figures.md," \
  "docs/images/" >&2
