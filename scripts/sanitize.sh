#!/usr/bin/env bash
# Builds the project with sanitizers (gcc) and runs tests under them.
#
#   scripts/sanitize.sh address   build-asan/: ASan + UBSan, the whole ctest suite
#   scripts/sanitize.sh thread    build-tsan/: TSan, the concurrency and service tests
#
# Every error stops the test that hit it (halt_on_error; -fno-sanitize-recover=all); leaks are
# reported at exit under ASan. TSan reports inside Debian's uninstrumented gRPC, protobuf, TBB
# and Abseil are suppressed by tests/sanitizers/tsan.supp (each entry says why); our own code is
# never suppressed. Extra arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

mode=${1:-}
[ $# -gt 0 ] && shift
case "$mode" in
  address)
    build_dir=${BUILD_DIR:-build-asan}
    sanitize=address,undefined
    # service_runtime_deps_test checks the shared libraries of a release binary against the
    # container's package list; an instrumented binary also loads libasan/libubsan, which no
    # release container ships, so the check does not apply to this build.
    ctest_select=(-E '^service_runtime_deps_test$')
    targets=(all)
    ;;
  thread)
    build_dir=${BUILD_DIR:-build-tsan}
    sanitize=thread
    # The tests where threads meet: the TBB-parallel solvers, and the server's reactors, worker
    # pool and caches under concurrent clients (service_cli_test runs the real executables).
    # (The test suites of those executables, by name.)
    ctest_select=(-R '^((Concurrency|ServiceApi|ServiceStatus|ServiceScale|ServiceStop|MeshCache|MeshId|ReferenceFieldCache|ReferenceKey|WorkerPool|MeshUpload)Test\.|service_cli_test$)')
    targets=(concurrency_test service_components_test service_api_test service_status_test
             service_scale_test mesh_upload_test geodesic geodesic-server)
    ;;
  *) echo "usage: $0 address|thread [ctest args...]" >&2; exit 2 ;;
esac

args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DGEODESIC_SANITIZE="$sanitize"
      -DGEODESIC_BUILD_BENCHMARKS=OFF)
command -v ninja >/dev/null && args+=(-G Ninja)
command -v ccache >/dev/null && args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
[ -f "$build_dir/CMakeCache.txt" ] || cmake -S . -B "$build_dir" "${args[@]}"
cmake --build "$build_dir" -j "$(nproc)" --target "${targets[@]}"

export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:strict_init_order=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/sanitizers/tsan.supp"
cd "$build_dir"
# Instrumented code runs several times slower: --timeout covers tests without their own, and
# tests/CMakeLists.txt multiplies the explicit ones by GEODESIC_TEST_TIMEOUT_SCALE (4 in a
# sanitizer build).
ctest --output-on-failure -j "$(nproc)" --timeout 900 "${ctest_select[@]}" "$@"
