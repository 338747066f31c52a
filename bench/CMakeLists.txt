# Benchmarks: accuracy harness, update-rule accuracy, solver speed, ground-truth check, the
# paper's Table 1 (time, measured RAM and error per method).
# scripts/run-benchmarks.sh builds and runs them and writes docs/benchmarks.md.
#
# CGAL (exact polyhedral geodesics, the E_exact ground truth) is optional: without it the
# accuracy harness builds without --exact and the CGAL-only programs are skipped.

find_package(benchmark CONFIG)
find_package(CGAL CONFIG QUIET)
find_package(Threads REQUIRED)

# Exact fields are cached here between runs (CGAL takes up to a minute per source on 50K
# vertices); --cache-dir overrides it.
set(GEODESIC_BENCH_CACHE_DIR "${CMAKE_BINARY_DIR}/exact-geodesics-cache" CACHE PATH
    "Directory for cached exact geodesic fields used by the benchmarks")

# process_memory: a child process measured from outside (time, sampled and peak RSS).
add_library(geodesic_bench_common STATIC bench_common.cpp process_memory.cpp)
target_link_libraries(geodesic_bench_common PUBLIC geodesic::core)
target_compile_definitions(geodesic_bench_common
  PRIVATE GEODESIC_BENCH_CACHE_DIR="${GEODESIC_BENCH_CACHE_DIR}"
          GEODESIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Warnings for every program here.
function(geodesic_bench_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
geodesic_bench_warnings(geodesic_bench_common)

if(CGAL_FOUND)
  # CGAL stays inside this library: nothing outside bench/ links it.
  add_library(geodesic_exact_geodesics STATIC exact_geodesics.cpp)
  target_link_libraries(geodesic_exact_geodesics PUBLIC geodesic::core PRIVATE CGAL::CGAL Threads::Threads)
  geodesic_bench_warnings(geodesic_exact_geodesics)
  target_compile_definitions(geodesic_exact_geodesics PUBLIC GEODESIC_HAVE_EXACT_GEODESICS=1)

  # The hole-filling baseline (CGAL's refine-and-fair fill, then plain FMM), beside the
  # open-boundary method in the accuracy tables. Its fairing needs Eigen.
  find_package(Eigen3 CONFIG REQUIRED)
  add_library(geodesic_cgal_fill STATIC cgal_hole_fill.cpp)
  target_link_libraries(geodesic_cgal_fill PUBLIC geodesic::core PRIVATE CGAL::CGAL Eigen3::Eigen)
  target_compile_definitions(geodesic_cgal_fill PRIVATE CGAL_EIGEN3_ENABLED
                             PUBLIC GEODESIC_HAVE_CGAL_FILL=1)
  geodesic_bench_warnings(geodesic_cgal_fill)

  # An oracle for the fills (the surface a punched hole removed), to measure what knowing it is
  # worth: accuracy_harness --oracle-fill.
  add_library(geodesic_hidden_surface_oracle STATIC hidden_surface_oracle.cpp)
  target_link_libraries(geodesic_hidden_surface_oracle PUBLIC geodesic::core
                        PRIVATE CGAL::CGAL absl::flat_hash_set)
  target_compile_definitions(geodesic_hidden_surface_oracle
                             PUBLIC GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE=1)
  geodesic_bench_warnings(geodesic_hidden_surface_oracle)

  add_executable(exact_reference_check exact_reference_check.cpp)
  target_link_libraries(exact_reference_check PRIVATE geodesic_bench_common geodesic_exact_geodesics)
  geodesic_bench_warnings(exact_reference_check)

  add_executable(update_rule_accuracy update_rule_accuracy.cpp)
  target_link_libraries(update_rule_accuracy PRIVATE geodesic_bench_common geodesic_exact_geodesics)
  geodesic_bench_warnings(update_rule_accuracy)

  # The paper's Table 1: exact, plain FMM, open-boundary FMM and the CGAL fill baseline on holed
  # meshes, each in a measured child process.
  add_executable(paper_table paper_table.cpp)
  target_link_libraries(paper_table PRIVATE geodesic_bench_common geodesic_exact_geodesics
                        geodesic_cgal_fill)
  geodesic_bench_warnings(paper_table)

  # Geodesic paths against exact distance, on closed and holed meshes, and their speed.
  # Exact paths as OBJ polylines, drawn beside the engine's in docs/figures.md.
  add_executable(exact_path exact_path.cpp)
  target_link_libraries(exact_path PRIVATE geodesic_exact_geodesics)
  geodesic_bench_warnings(exact_path)
  add_executable(path_accuracy path_accuracy.cpp)
  target_link_libraries(path_accuracy PRIVATE geodesic_bench_common geodesic_exact_geodesics)
  geodesic_bench_warnings(path_accuracy)
else()
  message(STATUS "CGAL not found: skipping exact_reference_check, update_rule_accuracy and paper_table; "
                 "accuracy_harness builds without --exact (scripts/install-deps.sh --bench)")
endif()

add_executable(accuracy_harness accuracy_harness.cpp)
target_link_libraries(accuracy_harness PRIVATE geodesic_bench_common)
geodesic_bench_warnings(accuracy_harness)
if(CGAL_FOUND)
  target_link_libraries(accuracy_harness PRIVATE geodesic_exact_geodesics geodesic_cgal_fill
                        geodesic_hidden_surface_oracle)
endif()

if(benchmark_FOUND)
  add_executable(fmm_speed fmm_speed.cpp)
  target_link_libraries(fmm_speed PRIVATE geodesic_bench_common benchmark::benchmark)
  geodesic_bench_warnings(fmm_speed)
else()
  message(STATUS "Google Benchmark not found: skipping fmm_speed (scripts/install-deps.sh)")
endif()

# Load benchmark of the gRPC service (own client; results in the "Service" section of
# docs/benchmarks.md).
if(GEODESIC_BUILD_SERVICE)
  add_executable(load_service load_service.cpp)
  target_link_libraries(load_service PRIVATE geodesic_bench_common geodesic::server geodesic::client)
  geodesic_bench_warnings(load_service)
  # The C++ client's round trip against a running server, for bench/python_client_bench.py.
  add_executable(client_round_trip client_round_trip.cpp)
  target_link_libraries(client_round_trip PRIVATE geodesic::client)
  geodesic_bench_warnings(client_round_trip)
endif()

# What each open-boundary design choice buys (docs/algorithm.md).
add_executable(open_boundary_ablation open_boundary_ablation.cpp)
target_link_libraries(open_boundary_ablation PRIVATE geodesic::core)
if(CGAL_FOUND)
  target_link_libraries(open_boundary_ablation PRIVATE geodesic_cgal_fill)
endif()
geodesic_bench_warnings(open_boundary_ablation)

# Error of each crossing model against the closed mesh's rim-to-rim distances.
add_executable(crossing_accuracy crossing_accuracy.cpp)
target_link_libraries(crossing_accuracy PRIVATE geodesic_bench_common)
geodesic_bench_warnings(crossing_accuracy)

# Hole-aware distance at scale: a 1M-vertex surface with 10 holes of 200-5000 rim vertices; the
# first query (every per-mesh preparation it triggers), later queries and the holes' memory
# against plain FMM on the same mesh.
add_executable(hole_scale hole_scale.cpp)
target_link_libraries(hole_scale PRIVATE geodesic::core)
geodesic_bench_warnings(hole_scale)
