# The Python client package `geodesic_client`, assembled in the build tree: its sources copied
# from here, its geodesic.v1 stubs generated with Debian's protoc and
# grpc_python_plugin (protobuf-compiler-grpc). The runtime needs python3-grpcio,
# python3-protobuf and python3-numpy; mesh ids also python3-xxhash.
#
# The proto is generated under geodesic_client/_proto/ (its import path rebased there), so the
# package's `geodesic.v1` Python modules are its own and shadow no other top-level package. The
# wire names (package geodesic.v1) are the proto's own.
find_program(GEODESIC_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)

# The interpreter the package is tested with and installed for: the first of these that imports
# grpc, google.protobuf, numpy, xxhash and pytest. GEODESIC_PYTHON when set; otherwise
# find_package's choice, then Debian's own python3 (where python3-grpcio and friends install),
# for when the python3 on PATH is a separate installation without them.
set(GEODESIC_PYTHON "" CACHE FILEPATH "Python interpreter for the geodesic_client package")
if(GEODESIC_PYTHON)
  set(_candidates "${GEODESIC_PYTHON}")
else()
  find_package(Python3 COMPONENTS Interpreter)
  find_program(GEODESIC_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  set(_candidates "${Python3_EXECUTABLE}" "${GEODESIC_DEBIAN_PYTHON3}")
endif()
set(_chosen "")
foreach(_python IN LISTS _candidates)
  if(NOT _python)
    continue()
  endif()
  execute_process(
    COMMAND "${_python}" -c "import grpc, google.protobuf, numpy, xxhash, pytest"
    RESULT_VARIABLE _imports OUTPUT_QUIET ERROR_QUIET)
  if(_imports EQUAL 0)
    set(_chosen "${_python}")
    break()
  endif()
endforeach()
# What tests/CMakeLists.txt runs python_client_test with (empty: the test fails, saying why).
set(GEODESIC_PYTHON_INTERPRETER "${_chosen}" CACHE INTERNAL "")
if(_chosen)
  message(STATUS "geodesic_client: Python ${_chosen}")
else()
  message(WARNING "geodesic_client: no Python 3 that imports grpc, google.protobuf, numpy, "
                  "xxhash and pytest (tried: ${_candidates}); python_client_test will fail. "
                  "Install them with scripts/install-deps.sh, or set -DGEODESIC_PYTHON=...")
endif()

set(GEODESIC_PYTHON_PACKAGE_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL
    "Directory holding the built geodesic_client package")
set(_package "${GEODESIC_PYTHON_PACKAGE_DIR}/geodesic_client")
set(_proto_root "${CMAKE_CURRENT_BINARY_DIR}/proto_src")

# geodesic_python_proto(<source .proto> <path under geodesic_client/_proto/> <outputs var>)
function(geodesic_python_proto source rel_proto out_var)
  string(REGEX REPLACE "\\.proto$" "" _stem "${rel_proto}")
  set(_rebased "${_proto_root}/geodesic_client/_proto/${rel_proto}")
  set(_outs "${GEODESIC_PYTHON_PACKAGE_DIR}/geodesic_client/_proto/${_stem}_pb2.py"
            "${GEODESIC_PYTHON_PACKAGE_DIR}/geodesic_client/_proto/${_stem}_pb2_grpc.py")
  add_custom_command(
    OUTPUT ${_outs}
    COMMAND ${CMAKE_COMMAND} -E copy "${source}" "${_rebased}"
    COMMAND protobuf::protoc
      --proto_path=${_proto_root}
      --python_out=${GEODESIC_PYTHON_PACKAGE_DIR}
      --grpc_python_out=${GEODESIC_PYTHON_PACKAGE_DIR}
      --plugin=protoc-gen-grpc_python=${GEODESIC_GRPC_PYTHON_PLUGIN}
      "${_rebased}"
    DEPENDS "${source}" protobuf::protoc
    COMMENT "Generating Python from ${rel_proto}"
    VERBATIM)
  set(${out_var} ${_outs} PARENT_SCOPE)
endfunction()

geodesic_python_proto("${PROJECT_SOURCE_DIR}/proto/geodesic/v1/geodesic.proto"
                      "geodesic/v1/geodesic.proto" _geodesic_py)

# The package's own sources, and an __init__.py in every generated folder.
set(_sources __init__.py _client.py _mesh_id.py)
set(_copied)
foreach(_source IN LISTS _sources)
  add_custom_command(
    OUTPUT "${_package}/${_source}"
    COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/geodesic_client/${_source}"
            "${_package}/${_source}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/geodesic_client/${_source}"
    VERBATIM)
  list(APPEND _copied "${_package}/${_source}")
endforeach()
foreach(_folder _proto _proto/geodesic _proto/geodesic/v1)
  file(MAKE_DIRECTORY "${_package}/${_folder}")
  file(TOUCH "${_package}/${_folder}/__init__.py")
endforeach()

add_custom_target(geodesic_python ALL DEPENDS ${_geodesic_py} ${_copied})

# `cmake --install build --component python` puts the package into the interpreter's user
# site-packages (or GEODESIC_PYTHON_SITE), where `python3 -c "import geodesic_client"` finds it.
set(GEODESIC_PYTHON_SITE "" CACHE PATH
    "Where the python install component puts geodesic_client (empty: the user site-packages)")
set(_site "${GEODESIC_PYTHON_SITE}")
if(NOT _site AND _chosen)
  execute_process(COMMAND "${_chosen}" -c "import site; print(site.getusersitepackages())"
                  OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
if(_site)
  install(DIRECTORY "${_package}" DESTINATION "${_site}" COMPONENT python EXCLUDE_FROM_ALL
          PATTERN "__pycache__" EXCLUDE)
endif()
