# Unit, property and known-answer tests, run by ctest.
include(GoogleTest)

# Sanitizer builds run several times slower; the explicit test timeouts scale with them.
if(GEODESIC_SANITIZE)
  set(GEODESIC_TEST_TIMEOUT_SCALE 4)
else()
  set(GEODESIC_TEST_TIMEOUT_SCALE 1)
endif()
# geodesic_timeout(<var> <seconds>): the timeout for this build.
function(geodesic_timeout var seconds)
  math(EXPR _scaled "${seconds} * ${GEODESIC_TEST_TIMEOUT_SCALE}")
  set(${var} ${_scaled} PARENT_SCOPE)
endfunction()
geodesic_timeout(GEODESIC_TIMEOUT_120 120)
geodesic_timeout(GEODESIC_TIMEOUT_300 300)

# Meshes generated in code (plane, sphere, cylinder, with holes) shared by the tests.
add_library(geodesic_test_support STATIC analytic_meshes.cpp)
target_link_libraries(geodesic_test_support PUBLIC geodesic::core)

# geodesic_add_test(NAME SOURCES... [LIBS libs...])
function(geodesic_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE geodesic_test_support GTest::gtest_main GTest::gmock ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE GEODESIC_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  # The binary's name as a label: `ctest -L` selects a binary's tests (scripts/sanitize.sh).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

# --- core ---
geodesic_add_test(fast_marching_test fast_marching_test.cpp)
geodesic_add_test(open_boundary_test open_boundary_test.cpp)
geodesic_add_test(hole_fill_test hole_fill_test.cpp)
geodesic_add_test(polygon_triangulation_test polygon_triangulation_test.cpp)
geodesic_add_test(filled_domain_test filled_domain_test.cpp)
geodesic_add_test(hole_model_test hole_model_test.cpp)
geodesic_add_test(hole_punching_test hole_punching_test.cpp)
geodesic_add_test(triangle_mesh_test triangle_mesh_test.cpp)
geodesic_add_test(mesh_io_test mesh_io_test.cpp)
geodesic_add_test(boundary_analysis_test boundary_analysis_test.cpp)
geodesic_add_test(field_io_test field_io_test.cpp)
geodesic_add_test(surface_point_test surface_point_test.cpp)
geodesic_add_test(target_query_test target_query_test.cpp)
geodesic_add_test(geodesic_path_test geodesic_path_test.cpp)
geodesic_add_test(error_metrics_test error_metrics_test.cpp)
# Scaling a mesh scales every distance: no tolerance in absolute units.
geodesic_add_test(scale_invariance_test scale_invariance_test.cpp)
# The binaries' start on huge pages (core/huge_pages.h), through a probe that starts as they do.
add_executable(huge_pages_probe huge_pages_probe.cpp)
target_link_libraries(huge_pages_probe PRIVATE geodesic::core)
geodesic_add_test(huge_pages_test huge_pages_test.cpp)
target_compile_definitions(huge_pages_test PRIVATE HUGE_PAGES_PROBE="$<TARGET_FILE:huge_pages_probe>")
add_dependencies(huge_pages_test huge_pages_probe)

# --- CLI: the contract other tools script against, end to end ---
add_test(NAME cli_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:geodesic>
          ${PROJECT_SOURCE_DIR}/data/max_planck.obj)
set_tests_properties(cli_test PROPERTIES TIMEOUT ${GEODESIC_TIMEOUT_300})
# --- layering: no file includes from a layer above its own (docs/architecture.md) ---
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME layering_test
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering_test_self_test
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py --self-test)

# --- style: every C++ source as clang-format writes it (.clang-format) ---
find_program(GEODESIC_CLANG_FORMAT clang-format)
if(NOT GEODESIC_CLANG_FORMAT)
  message(FATAL_ERROR "clang-format not found (Debian package clang-format; scripts/install-deps.sh)")
endif()
add_test(NAME format_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format_test.sh ${GEODESIC_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})

# `geodesic render` and its rasterizer; the PNG is decoded with libpng.
geodesic_add_test(render_test render_test.cpp LIBS geodesic_mesh_renderer)
target_compile_definitions(render_test PRIVATE GEODESIC_CLI="$<TARGET_FILE:geodesic>")
add_dependencies(render_test geodesic)

# --- service: a real server on 127.0.0.1 with an ephemeral port ---
if(GEODESIC_BUILD_SERVICE)
  geodesic_add_test(mesh_upload_test mesh_upload_test.cpp LIBS geodesic::mesh_upload)
  geodesic_add_test(service_components_test service_components_test.cpp LIBS geodesic::server)
  # Each with a real server in process and a client on it:
  #   service_bad_input_test: docs/reliability.md, "Bad input", one test per row of the table;
  #   service_process_test: docs/reliability.md, "Load and faults", the geodesic-server
  #   executable as a child process (resident memory under small budgets, SIGTERM under load,
  #   a client killed mid-upload).
  foreach(name api pipeline status scale bad_input process store shared_store security limits retry
               metrics)
    geodesic_add_test(service_${name}_test service_${name}_test.cpp
                      LIBS geodesic::server geodesic::client)
  endforeach()
  # The client that is killed mid-upload (truncated uploads are never stored).
  add_executable(truncated_upload_child truncated_upload_child.cpp)
  target_link_libraries(truncated_upload_child PRIVATE geodesic::client)
  # GEODESIC_TEST_TIME_SCALE: the drain period of the SIGTERM test grows with the timeouts in a
  # sanitizer build, where four queries on two workers take most of the normal 20 s.
  target_compile_definitions(service_process_test
                             PRIVATE GEODESIC_SERVER="$<TARGET_FILE:geodesic-server>"
                                     TRUNCATED_UPLOAD_CHILD="$<TARGET_FILE:truncated_upload_child>"
                                     GEODESIC_TEST_TIME_SCALE=${GEODESIC_TEST_TIMEOUT_SCALE})
  add_dependencies(service_process_test geodesic-server truncated_upload_child)
  # The executables end to end, each script given the CLI, the server and a mesh:
  #   service_cli_test: remote CLI commands, identical files, SIGTERM drain;
  #   service_store_cli_test: --store (uploads acknowledged before a kill -9 are all there after
  #   a restart) and the limit flags;
  #   service_security_cli_test: TLS and bearer tokens (certificates made with openssl at test
  #   time).
  foreach(name service_cli_test service_store_cli_test service_security_cli_test)
    add_test(NAME ${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:geodesic>
              $<TARGET_FILE:geodesic-server> ${PROJECT_SOURCE_DIR}/data/max_planck.obj)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${GEODESIC_TIMEOUT_120})
  endforeach()
  # Three geodesic-server processes behind Debian's nginx running docker/nginx-grpc.conf:
  # routing by mesh id, a replica killed mid-run, a rolling restart (scripts/test-replicas.sh,
  # docs/reliability.md, "Several replicas"). The client side is replica_driver.
  add_executable(replica_driver replica_driver.cpp)
  target_link_libraries(replica_driver PRIVATE geodesic_test_support geodesic::client)
  add_test(NAME replicas_test
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test-replicas.sh $<TARGET_FILE:geodesic-server>
            $<TARGET_FILE:geodesic> $<TARGET_FILE:replica_driver>)
  set_tests_properties(replicas_test PROPERTIES TIMEOUT ${GEODESIC_TIMEOUT_300})
  # The Python client (client/python) with pytest against a real geodesic-server. Without an
  # interpreter that has its modules the test fails, saying so, rather than being skipped.
  if(GEODESIC_PYTHON_INTERPRETER)
    add_test(NAME python_client_test
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${GEODESIC_PYTHON_PACKAGE_DIR}
              PYTHONDONTWRITEBYTECODE=1 GEODESIC_SERVER=$<TARGET_FILE:geodesic-server>
              GEODESIC_CLI=$<TARGET_FILE:geodesic> GEODESIC_DATA_DIR=${PROJECT_SOURCE_DIR}/data
              ${GEODESIC_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider
              ${PROJECT_SOURCE_DIR}/client/python/tests)
  else()
    add_test(NAME python_client_test
      COMMAND sh -c "echo 'python_client_test: no Python 3 imports grpc, google.protobuf, numpy, xxhash and pytest; run scripts/install-deps.sh (python3-grpcio python3-protobuf python3-numpy python3-xxhash python3-pytest) and re-run cmake, or set -DGEODESIC_PYTHON=PATH' >&2; exit 1")
  endif()
  set_tests_properties(python_client_test PROPERTIES TIMEOUT ${GEODESIC_TIMEOUT_120})
  # The Kubernetes manifests (docker/k8s), offline: they parse (python3-yaml), and their names,
  # ports, probes, budgets and flags agree with each other, the image and geodesic-server.
  set(_k8s_python "")
  foreach(_python IN ITEMS "${Python3_EXECUTABLE}" "${GEODESIC_DEBIAN_PYTHON3}")
    if(_python AND NOT _k8s_python)
      execute_process(COMMAND "${_python}" -c "import yaml" RESULT_VARIABLE _imports
                      OUTPUT_QUIET ERROR_QUIET)
      if(_imports EQUAL 0)
        set(_k8s_python "${_python}")
      endif()
    endif()
  endforeach()
  if(_k8s_python)
    add_test(NAME k8s_manifests_test
      COMMAND ${_k8s_python} ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifests_test.py
              $<TARGET_FILE:geodesic-server>)
  else()
    add_test(NAME k8s_manifests_test
      COMMAND sh -c "echo 'k8s_manifests_test: no Python 3 imports yaml; run scripts/install-deps.sh (python3-yaml) and re-run cmake' >&2; exit 1")
  endif()
  # The container's runtime stage installs every shared library the two binaries load.
  add_test(NAME service_runtime_deps_test
    COMMAND bash ${PROJECT_SOURCE_DIR}/docker/check-runtime-deps.sh
            $<TARGET_FILE:geodesic-server> $<TARGET_FILE:geodesic>)
  set_tests_properties(service_runtime_deps_test PROPERTIES TIMEOUT ${GEODESIC_TIMEOUT_120})
endif()

# --- benchmark ground truth: exact geodesics (CGAL), only when the benchmarks have it ---
if(GEODESIC_BUILD_BENCHMARKS)
  find_package(CGAL CONFIG QUIET)
  if(CGAL_FOUND)
    geodesic_add_test(exact_geodesics_test exact_geodesics_test.cpp LIBS geodesic_exact_geodesics)
  endif()
  # The measured child process of the Table 1 benchmark (bench/process_memory.h).
  add_executable(process_memory_test_child process_memory_test_child.cpp)
  target_link_libraries(process_memory_test_child PRIVATE geodesic_bench_common)
  geodesic_add_test(process_memory_test process_memory_test.cpp LIBS geodesic_bench_common)
  add_dependencies(process_memory_test process_memory_test_child)
  target_compile_definitions(process_memory_test
    PRIVATE PROCESS_MEMORY_TEST_CHILD="$<TARGET_FILE:process_memory_test_child>")
endif()
geodesic_add_test(concurrency_test concurrency_test.cpp)
geodesic_add_test(openmesh_crosscheck_test openmesh_crosscheck_test.cpp LIBS OpenMeshCore)
