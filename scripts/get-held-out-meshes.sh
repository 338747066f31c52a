#!/usr/bin/env bash
# Collects the twelve closed meshes the hole-aware method is checked on beside the shared ones
# (docs/benchmarks.md, "Meshes held out"): none of its choices was tuned on them. They come from
# two public collections of test meshes, which state their licences per model:
#
#   alecjacobson/common-3d-test-models: cheburashka, homer, nefertiti, rocker-arm, spot (.obj)
#   libigl/libigl-tutorial-data: arm, armadillo, bumpy-cube, decimated-max, elephant (.obj),
#                                fertility, screwdriver (.off)
#
#   scripts/get-held-out-meshes.sh DIR
#
# Clones both (shallow) into a temporary folder and copies the meshes into DIR, then checks each
# with `geodesic info` when a build is at hand. Needs git and network access; the repositories
# can be given as local clones with COMMON_MODELS_REPO and LIBIGL_DATA_REPO.
set -euo pipefail

if [ $# -ne 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
  [ $# -eq 1 ] && exit 0 || exit 2
fi
target="$(realpath -m "$1")"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
common_repo="${COMMON_MODELS_REPO:-https://github.com/alecjacobson/common-3d-test-models.git}"
libigl_repo="${LIBIGL_DATA_REPO:-https://github.com/libigl/libigl-tutorial-data.git}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
common_files=(data/cheburashka.obj data/homer.obj data/nefertiti.obj data/rocker-arm.obj
  data/spot.obj)
libigl_files=(arm.obj armadillo.obj bumpy-cube.obj decimated-max.obj elephant.obj fertility.off
  screwdriver.off)
# fetch URL DIR FILES...: only those files of the repository's newest commit (the collections
# hold far larger models than these).
fetch() {
  local url=$1 dir=$2
  shift 2
  git clone --quiet --depth 1 --filter=blob:none --no-checkout "$url" "$dir"
  git -C "$dir" checkout --quiet HEAD -- "$@"
}
fetch "$common_repo" "$work/common" "${common_files[@]}"
fetch "$libigl_repo" "$work/libigl" "${libigl_files[@]}"

mkdir -p "$target"
for file in "${common_files[@]}"; do cp "$work/common/$file" "$target/"; done
for file in "${libigl_files[@]}"; do cp "$work/libigl/$file" "$target/"; done

cli="$root/build/client/cli/geodesic"
if [ -x "$cli" ]; then
  for mesh in "$target"/*; do
    loops="$("$cli" info "$mesh" | sed -n 's/^boundary loops: //p')"
    if [ "$loops" != "0" ]; then
      echo "get-held-out-meshes: $mesh is not closed (boundary loops: ${loops:-?})" >&2
      exit 1
    fi
  done
fi
echo "get-held-out-meshes: 12 closed meshes in $target"
