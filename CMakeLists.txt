cmake_minimum_required(VERSION 3.25)
project(geodesic_service VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GEODESIC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GEODESIC_BUILD_BENCHMARKS "Build the benchmarks under bench/" ON)
option(GEODESIC_BUILD_SERVICE "Build the gRPC service, client library and remote CLI commands" ON)
option(GEODESIC_BUILD_FUZZERS "Build the libFuzzer targets under tests/fuzz (requires clang)" OFF)
set(GEODESIC_SANITIZE "" CACHE STRING
    "Sanitizers for every target of the project: address,undefined | thread | empty for none")
set_property(CACHE GEODESIC_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")

# Sanitizers instrument everything the project compiles and links (not the system libraries),
# so they are the one place where flags are set for all targets.
if(GEODESIC_SANITIZE STREQUAL "address,undefined" OR GEODESIC_SANITIZE STREQUAL "thread")
  # -fno-sanitize-recover: undefined behaviour stops the test instead of scrolling past.
  add_compile_options(-fsanitize=${GEODESIC_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${GEODESIC_SANITIZE})
elseif(NOT GEODESIC_SANITIZE STREQUAL "")
  message(FATAL_ERROR "GEODESIC_SANITIZE is \"${GEODESIC_SANITIZE}\"; expected "
                      "\"address,undefined\", \"thread\" or empty")
endif()

# GEODESIC_TSAN_DEPS (scripts/sanitize.sh thread-service): the prefix holding the TSan-instrumented
# Abseil, protobuf and gRPC of scripts/build-tsan-deps.sh. All three must come from it (one
# resolved from /usr instead would mix instrumented and uninstrumented copies), and the
# reactors' happens-before annotations are compiled out (GEODESIC_TSAN_INSTRUMENTED_GRPC): TSan
# then sees gRPC's own synchronisation, and the run checks the orderings those annotations
# state instead of taking them as given.
set(GEODESIC_TSAN_DEPS "" CACHE PATH
    "Prefix of TSan-instrumented Abseil, protobuf and gRPC (scripts/build-tsan-deps.sh)")
if(GEODESIC_TSAN_DEPS)
  # The prefix first for every package, and config files first, so protobuf comes from the
  # prefix's protobuf-config.cmake (with its protoc) rather than from FindProtobuf and /usr.
  list(PREPEND CMAKE_PREFIX_PATH "${GEODESIC_TSAN_DEPS}")
  set(CMAKE_FIND_PACKAGE_PREFER_CONFIG ON)
  add_compile_definitions(GEODESIC_TSAN_INSTRUMENTED_GRPC=1)
endif()

if(GEODESIC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GEODESIC_BUILD_FUZZERS needs clang for libFuzzer, but the C++ compiler "
                        "is ${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}); configure a separate "
                        "build directory with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
  ]] GEODESIC_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT GEODESIC_HAVE_LIBFUZZER)
    message(FATAL_ERROR "clang cannot link with -fsanitize=fuzzer: install the libFuzzer "
                        "runtime (Debian package libclang-rt-14-dev, scripts/install-deps.sh)")
  endif()
  # Coverage feedback for libFuzzer in every library the targets call into.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(absl CONFIG REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)

add_subdirectory(core)
if(GEODESIC_BUILD_SERVICE)
  add_subdirectory(common)
  add_subdirectory(proto)
  add_subdirectory(server)
endif()
add_subdirectory(client)

# GEODESIC_TSAN_DEPS: Abseil, protobuf and gRPC all come from that prefix (checked here, once
# they have been found).
if(GEODESIC_TSAN_DEPS)
  if(NOT GEODESIC_SANITIZE STREQUAL "thread")
    message(FATAL_ERROR "GEODESIC_TSAN_DEPS is for GEODESIC_SANITIZE=thread builds")
  endif()
  foreach(_pkg absl Protobuf gRPC)
    if(NOT DEFINED ${_pkg}_DIR)
      continue()  # not searched in this configuration (no service)
    endif()
    string(FIND "${${_pkg}_DIR}/" "${GEODESIC_TSAN_DEPS}/" _at)
    if(NOT _at EQUAL 0)
      message(FATAL_ERROR "${_pkg} found at \"${${_pkg}_DIR}\", not under "
                          "GEODESIC_TSAN_DEPS=${GEODESIC_TSAN_DEPS}")
    endif()
  endforeach()
endif()

if(GEODESIC_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
if(GEODESIC_BUILD_FUZZERS OR GEODESIC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(GEODESIC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
