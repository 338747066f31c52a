# Generated C++ for the geodesic.v1 API, plus the grpc.health.v1 client stubs (from Debian's
# grpc-proto package) used by `geodesic health` and the tests.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

set(GEODESIC_HEALTH_PROTO_DIR "/usr/share/grpc-proto" CACHE PATH
    "Directory holding grpc/health/v1/health.proto (Debian package grpc-proto)")
if(NOT EXISTS "${GEODESIC_HEALTH_PROTO_DIR}/grpc/health/v1/health.proto")
  message(FATAL_ERROR "grpc/health/v1/health.proto not found under ${GEODESIC_HEALTH_PROTO_DIR}; "
                      "install the grpc-proto package (scripts/install-deps.sh)")
endif()

set(_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${_gen_dir}")

# geodesic_generate_proto(<import dir> <path of the .proto relative to it> <output list var>)
# Runs protoc with the C++ and gRPC generators; outputs keep the proto's relative path, so the
# generated headers are included as e.g. "geodesic/v1/geodesic.grpc.pb.h".
function(geodesic_generate_proto import_dir rel_proto out_var)
  string(REGEX REPLACE "\\.proto$" "" _stem "${rel_proto}")
  set(_outs
    "${_gen_dir}/${_stem}.pb.h" "${_gen_dir}/${_stem}.pb.cc"
    "${_gen_dir}/${_stem}.grpc.pb.h" "${_gen_dir}/${_stem}.grpc.pb.cc")
  add_custom_command(
    OUTPUT ${_outs}
    COMMAND protobuf::protoc
      --proto_path=${import_dir}
      --cpp_out=${_gen_dir}
      --grpc_out=${_gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${import_dir}/${rel_proto}
    DEPENDS "${import_dir}/${rel_proto}" protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "Generating C++ from ${rel_proto}"
    VERBATIM)
  set(${out_var} ${_outs} PARENT_SCOPE)
endfunction()

geodesic_generate_proto("${CMAKE_CURRENT_SOURCE_DIR}" "geodesic/v1/geodesic.proto" _geodesic_srcs)
geodesic_generate_proto("${GEODESIC_HEALTH_PROTO_DIR}" "grpc/health/v1/health.proto" _health_srcs)

add_library(geodesic_proto STATIC ${_geodesic_srcs} ${_health_srcs})
add_library(geodesic::proto ALIAS geodesic_proto)
target_include_directories(geodesic_proto PUBLIC "${_gen_dir}")
target_link_libraries(geodesic_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(geodesic_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# proto <-> core conversions and status mapping, shared by the server and the client library.
add_library(geodesic_proto_conversions STATIC conversions.cpp)
add_library(geodesic::proto_conversions ALIAS geodesic_proto_conversions)
target_compile_options(geodesic_proto_conversions PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_proto_conversions PUBLIC geodesic::proto geodesic::common geodesic::core)
