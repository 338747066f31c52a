#!/usr/bin/env bash
# Installs every Debian bookworm package the project builds, tests and benchmarks with.
# Idempotent: packages already present are skipped, so repeated runs cost a few seconds.
#
#   scripts/install-deps.sh            build + test dependencies
#   scripts/install-deps.sh --bench    also the benchmark-only ones (CGAL ground truth, plotting)
#   scripts/install-deps.sh --runtime  only the shared libraries the binaries need at run time
set -euo pipefail

build_packages=(
  build-essential cmake ninja-build pkg-config python3 libpng-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libabsl-dev libopenmesh-dev libtbb-dev libxxhash-dev libssl-dev libeigen3-dev
  prometheus-cpp-dev  # the server's metrics endpoint (--metrics-listen)
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-grpcio python3-protobuf python3-numpy python3-xxhash python3-pytest  # client/python
  python3-yaml  # tests/k8s_manifests_test.py
  openssl
  nginx-light  # the balancer of scripts/test-replicas.sh (docker/nginx-grpc.conf)
  clang-14 libclang-rt-14-dev  # the libFuzzer targets and their smoke test (tests/fuzz)
  clang-format  # tests/format_test.sh
)
bench_packages=(libcgal-dev libgmp-dev libmpfr-dev gnuplot-nox)
runtime_packages=(libgrpc++1.51 libprotobuf32 libabsl20220623 libopenmesh1 libtbb12 libxxhash0 libpng16-16 libssl3 libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0)

packages=("${build_packages[@]}")
case "${1:-}" in
  --bench) packages+=("${bench_packages[@]}") ;;
  --runtime) packages=("${runtime_packages[@]}") ;;
  "") ;;
  *) echo "usage: $0 [--bench|--runtime]" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
