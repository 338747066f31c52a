# Fuzz targets. Each target is one source defining LLVMFuzzerTestOneInput and has its kept
# corpus in corpus/<target>/ (and, for the text formats, a dictionary <format>.dict).
#
# GEODESIC_BUILD_FUZZERS (clang): <target>_fuzzer executables linked with libFuzzer, and the
#   fuzz_smoke_<target> tests: a short run from the kept corpus.
# GEODESIC_BUILD_TESTS (any compiler): <target>_replay executables with a plain main, and the
#   fuzz_corpus_<target> tests: every corpus file through the same target function.

set(GEODESIC_FUZZ_SMOKE_SECONDS 10 CACHE STRING "Seconds each fuzz_smoke_<target> test fuzzes")

# The checks shared by the targets.
add_library(geodesic_fuzz_invariants STATIC mesh_invariants.cpp)
target_link_libraries(geodesic_fuzz_invariants PUBLIC geodesic::core)

set(_fuzz_targets mesh_obj mesh_off mesh_ply mesh_stl mesh_validation)
if(GEODESIC_BUILD_SERVICE)
  list(APPEND _fuzz_targets mesh_upload)
endif()

# geodesic_fuzz_target_sources(<target> <exe>): sources, definitions and libraries of a target.
function(geodesic_fuzz_target_sources target exe)
  if(target MATCHES "^mesh_(obj|off|ply|stl)$")
    target_sources(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/mesh_loader_fuzzer.cpp)
    target_compile_definitions(${exe} PRIVATE GEODESIC_FUZZ_FORMAT="${CMAKE_MATCH_1}")
  else()
    target_sources(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${target}_fuzzer.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE geodesic_fuzz_invariants geodesic::core)
  if(target STREQUAL "mesh_upload")
    target_link_libraries(${exe} PRIVATE geodesic::mesh_upload)
  endif()
  target_compile_options(${exe} PRIVATE -Wall -Wextra)
endfunction()

if(GEODESIC_BUILD_FUZZERS)
  add_custom_target(geodesic_fuzzers)
  foreach(target IN LISTS _fuzz_targets)
    add_executable(${target}_fuzzer)
    geodesic_fuzz_target_sources(${target} ${target}_fuzzer)
    target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
    add_dependencies(geodesic_fuzzers ${target}_fuzzer)

    # New inputs go to a scratch directory (listed first, emptied for each run); the kept corpus
    # is only read.
    set(_scratch "${CMAKE_CURRENT_BINARY_DIR}/smoke/${target}")
    set(_dict_args "")
    if(target MATCHES "^mesh_(obj|off|ply|stl)$")
      set(_dict_args "-dict=${CMAKE_CURRENT_SOURCE_DIR}/${CMAKE_MATCH_1}.dict")
    endif()
    add_test(NAME fuzz_smoke_${target}
      COMMAND bash -c "rm -rf \"$1\" && mkdir -p \"$1\" && shift && exec \"$@\"" _ ${_scratch}
              $<TARGET_FILE:${target}_fuzzer>
              -max_total_time=${GEODESIC_FUZZ_SMOKE_SECONDS} -timeout=10 -rss_limit_mb=2048
              -print_final_stats=1 ${_dict_args}
              -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/smoke/${target}-
              ${_scratch} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    math(EXPR _timeout "${GEODESIC_FUZZ_SMOKE_SECONDS} + 110")
    set_tests_properties(fuzz_smoke_${target} PROPERTIES TIMEOUT ${_timeout} LABELS fuzz)
  endforeach()
endif()

if(GEODESIC_BUILD_TESTS)
  foreach(target IN LISTS _fuzz_targets)
    add_executable(${target}_replay replay_main.cpp)
    geodesic_fuzz_target_sources(${target} ${target}_replay)
    add_test(NAME fuzz_corpus_${target}
             COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz_corpus_${target} PROPERTIES TIMEOUT 120)
  endforeach()
endif()
