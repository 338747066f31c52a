# The gRPC server: mesh cache, reference-field cache, compute pool, and the geodesic-server
# executable.
find_package(gRPC CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

# Content-derived mesh ids; the client library computes them too (to route by mesh id).
add_library(geodesic_mesh_id STATIC mesh_id.cpp)
add_library(geodesic::mesh_id ALIAS geodesic_mesh_id)
target_compile_options(geodesic_mesh_id PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_mesh_id PUBLIC geodesic::core PRIVATE PkgConfig::XXHASH)

# TLS files and bearer tokens: the server checks them, the client library and CLI send them.
find_package(OpenSSL REQUIRED)
add_library(geodesic_security STATIC auth_token.cpp tls_files.cpp)
add_library(geodesic::security ALIAS geodesic_security)
target_compile_options(geodesic_security PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_security PUBLIC geodesic::core
  PRIVATE OpenSSL::SSL OpenSSL::Crypto)
# UploadMesh's stream assembly, without transport (the fuzzers link it alone).
add_library(geodesic_mesh_upload STATIC mesh_upload.cpp)
add_library(geodesic::mesh_upload ALIAS geodesic_mesh_upload)
target_compile_options(geodesic_mesh_upload PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_mesh_upload PUBLIC geodesic::proto geodesic::core)

add_library(geodesic_server_lib STATIC
  distance_query.cpp
  geodesic_server.cpp
  geodesic_service.cpp
  mesh_cache.cpp
  mesh_store.cpp
  reference_cache.cpp
  request_log.cpp
  worker_pool.cpp
)
add_library(geodesic::server ALIAS geodesic_server_lib)
target_compile_options(geodesic_server_lib PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_server_lib
  PUBLIC geodesic::proto_conversions geodesic::core gRPC::grpc++ TBB::tbb absl::time
  PUBLIC geodesic::mesh_id geodesic::security
  PRIVATE geodesic::mesh_upload gRPC::grpc++_reflection PkgConfig::XXHASH)

add_executable(geodesic-server main.cpp)
target_link_libraries(geodesic-server PRIVATE geodesic::server)
