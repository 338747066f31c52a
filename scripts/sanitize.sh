#!/usr/bin/env bash
# Builds the project with sanitizers (gcc) and runs tests under them.
#
#   scripts/sanitize.sh address        build-asan/: ASan + UBSan, the whole ctest suite
#   scripts/sanitize.sh thread         build-tsan/: TSan gate: the tests that are clean under it
#   scripts/sanitize.sh thread-survey  build-tsan/: TSan on the service tests, counting reports
#   scripts/sanitize.sh thread-service build-tsan-service/: TSan gate for the service tests, built
#                                      against instrumented gRPC, protobuf and Abseil
#   scripts/sanitize.sh thread-service-survey   the same build, counting reports per test binary
#
# thread-service needs the prefix that scripts/build-tsan-deps.sh fills (GEODESIC_TSAN_DEPS,
# default $HOME/.cache/geodesic-tsan-deps); it builds that first if it is missing, which takes
# the better part of an hour on two cores (docs/reliability.md, "Sanitizer results").
#
# Every error stops the test that hit it (halt_on_error; -fno-sanitize-recover=all); leaks are
# reported at exit under ASan. The `thread` gate runs with no suppressions at all; the
# `thread-service` gate with the three entries of tests/sanitizers/tsan-service.supp, each for a
# library's own data (Abseil, OpenSSL, TBB). The survey is not a gate: Debian's gRPC, protobuf, Abseil and TBB are not instrumented, TSan cannot see the
# orderings they guarantee, and the service tests are not clean (docs/reliability.md,
# "Sanitizer results"); it runs each service test to the end and prints its report count.
# Extra arguments go to ctest (address, thread, thread-service) or to every test binary
# (thread-survey, thread-service-survey).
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
    # release container ships, so the check does not apply to this build. Three tests bound the
    # process's memory, which ASan itself changes: two read the heap through glibc's mallinfo2,
    # which reads 0 under ASan's allocator, and one bounds the server's RSS, which ASan's shadow
    # memory and quarantine more than triple. They run in the default suite.
    ctest_select=(-E '^(service_runtime_deps_test|ServiceStopTest\.ACancelledQueryStopsWithin50msAndFreesItsWorkspace|ServiceStopTest\.DeletingAMeshDuringAQueryLetsTheQueryFinishThenFreesTheMesh|ServiceProcessTest\.ResidentMemoryStaysUnderTheCacheBudgets)$')
    targets=(all)
    ;;
  thread)
    build_dir=${BUILD_DIR:-build-tsan}
    sanitize=thread
    # Exactly the tests with no TSan report: concurrent queries on one shared PreparedMesh from
    # std::threads, the core's ParallelFor (the crossing tables' build, and the calibration's
    # disks measured side by side), the worker pool (TBB arena) and the server's caches and ids,
    # the upload assembler. The service tests are not clean; see thread-survey.
    ctest_select=(-R '^((ConcurrencyTest|ParallelForTest|WorkerPoolTest|MeshCacheTest|MeshIdTest|ReferenceFieldCacheTest|ReferenceKeyTest|MeshUploadTest)\..*|FillCalibrationTest\.TheFactorDoesNotDependOnTheThreadCount)$')
    targets=(concurrency_test hole_fill_test service_components_test mesh_upload_test)
    ;;
  thread-survey)
    build_dir=${BUILD_DIR:-build-tsan}
    sanitize=thread
    survey=(service_api_test service_status_test service_scale_test)
    targets=("${survey[@]}")
    ;;
  thread-service|thread-service-survey)
    build_dir=${BUILD_DIR:-build-tsan-service}
    sanitize=thread
    # Every test binary that runs a server in process (service_process_test also starts the
    # instrumented geodesic-server as a child: a report there fails the child, and the test).
    service_tests=(service_components_test service_api_test service_status_test
                   service_scale_test service_bad_input_test service_limits_test
                   service_process_test service_store_test service_security_test)
    survey=("${service_tests[@]}")
    # -L: each discovered test carries its binary's name as a label (tests/CMakeLists.txt).
    # -E: out of the gate, and only these: five tests that bound what TSan itself inflates, not
    # orderings. ServiceStopTest (4) measures a cancelled query's stop within 50 ms and the
    # march's workspace through glibc's heap statistics (TSan's allocator replaces malloc, and
    # the instrumented march is 5-15x slower); ServiceProcessTest.ResidentMemory... bounds the
    # server's RSS, which TSan's shadow memory more than doubles. They still run in
    # thread-service-survey, where their only reports are those of the other tests.
    ctest_select=(-L "^($(IFS='|'; echo "${service_tests[*]}"))\$"
                  -E '^(ServiceStopTest\..*|ServiceProcessTest\.ResidentMemoryStaysUnderTheCacheBudgets)$')
    targets=("${service_tests[@]}" geodesic-server)
    tsan_deps=${GEODESIC_TSAN_DEPS:-$HOME/.cache/geodesic-tsan-deps}
    if [ ! -f "$tsan_deps/lib/cmake/grpc/gRPCConfig.cmake" ]; then
      scripts/build-tsan-deps.sh --prefix "$tsan_deps"
    fi
    tsan_deps=$(cd "$tsan_deps" && pwd)
    ;;
  *) echo "usage: $0 address|thread|thread-survey|thread-service|thread-service-survey [args...]" >&2
     exit 2 ;;
esac

args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DGEODESIC_SANITIZE="$sanitize"
      -DGEODESIC_BUILD_BENCHMARKS=OFF)
# The instrumented prefix: CMakeLists.txt searches it first, fails if gRPC, protobuf or Abseil
# resolve elsewhere, and compiles out the reactors' annotations of gRPC's orderings.
if [ -n "${tsan_deps:-}" ]; then args+=(-DGEODESIC_TSAN_DEPS="$tsan_deps"); fi
command -v ninja >/dev/null && args+=(-G Ninja)
command -v ccache >/dev/null && args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
[ -f "$build_dir/CMakeCache.txt" ] || cmake -S . -B "$build_dir" "${args[@]}"
# GEODESIC_SANITIZE_JOBS: parallel build and test jobs (default: all cores).
jobs=${GEODESIC_SANITIZE_JOBS:-$(nproc)}
cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"

cd "$build_dir"
if [ -n "${tsan_deps:-}" ]; then
  # The link check: every test binary loads libgrpc, libprotobuf and libabsl from the prefix
  # only. A system copy next to an instrumented one would be an ODR mix, and uninstrumented.
  for bin in "${survey[@]/#/tests/}" server/geodesic-server; do
    stray=$(ldd "$bin" | grep -E 'lib(grpc|gpr|upb|address_sorting|protobuf|protoc|absl)' \
              | grep -v "=> $tsan_deps/lib/" || true)
    if [ -n "$stray" ]; then
      echo "sanitize: $bin loads uninstrumented copies:" >&2
      echo "$stray" >&2
      exit 1
    fi
  done
  echo "sanitize: ${#survey[@]} test binaries and geodesic-server load gRPC, protobuf and" \
       "Abseil only from $tsan_deps/lib"
fi
if [ "$mode" = thread-survey ] || [ "$mode" = thread-service-survey ]; then
  if [ "$mode" = thread-survey ]; then
    # ignore_noninstrumented_modules: TSan's interceptors (memcpy, free, ...) called from the
    # uninstrumented libraries record nothing; those libraries' own loads and stores are
    # invisible anyway. Our code and the library headers compiled into our binaries are still
    # checked.
    export TSAN_OPTIONS="halt_on_error=0:ignore_noninstrumented_modules=1:second_deadlock_stack=1:suppressions=$root/tests/sanitizers/tsan.supp"
  else
    # The gate's options, except that a report does not stop the binary and nothing is
    # suppressed: the counts are every report TSan makes.
    export TSAN_OPTIONS="halt_on_error=0:second_deadlock_stack=1"
  fi
  for test in "${survey[@]}"; do
    log=$(pwd)/Testing/tsan-survey-$test.log
    mkdir -p Testing
    rc=0
    ./tests/"$test" "$@" >"$log" 2>&1 || rc=$?
    echo "$test: exit $rc, $(grep -c 'WARNING: ThreadSanitizer' "$log") TSan reports," \
         "$(grep -c '^\[       OK \]' "$log") tests passed, $(grep -c '^\[  FAILED  \] .*(' "$log") failed ($log)"
  done
  exit 0
fi
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:strict_init_order=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# The gate: every report fails its test.
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
if [ "$mode" = thread-service ]; then
  # Three entries, each for a library's own data on stacks without our code
  # (tests/sanitizers/tsan-service.supp says which reports, measured where, and why).
  TSAN_OPTIONS+=":suppressions=$root/tests/sanitizers/tsan-service.supp"
fi
# Instrumented code runs several times slower: --timeout covers tests without their own, and
# tests/CMakeLists.txt multiplies the explicit ones by GEODESIC_TEST_TIMEOUT_SCALE (4 in a
# sanitizer build).
ctest --output-on-failure -j "$jobs" --timeout 900 "${ctest_select[@]}" "$@"
