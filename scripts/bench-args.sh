# The options shared by run-benchmarks.sh and reproduce-evaluation.sh (sourced, not run).
#
#   parse_bench_args NAME "$@"   sets root, build, meshes, held_out, jobs and quick; --help prints the
#                                calling script's header; an unknown argument exits 2.
parse_bench_args() {
  local name=$1
  shift
  root="$(cd "$(dirname "${BASH_SOURCE[1]}")/.." && pwd)"
  build="$root/build-bench"
  meshes="$(realpath -m "${GEODESIC_MESHES:-$root/../shared/meshes}")"
  held_out=""
  [ -n "${GEODESIC_HELD_OUT_MESHES:-}" ] && held_out="$(realpath -m "$GEODESIC_HELD_OUT_MESHES")"
  jobs="$(nproc)"
  quick=0
  while [ $# -gt 0 ]; do
    case "$1" in
      --quick) quick=1 ;;
      --build-dir) build="$(realpath -m "$2")"; shift ;;
      --meshes) meshes="$(realpath -m "$2")"; shift ;;
      --held-out) held_out="$(realpath -m "$2")"; shift ;;
      --jobs) jobs="$2"; shift ;;
      -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[1]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
      *) echo "$name: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
  done
}
