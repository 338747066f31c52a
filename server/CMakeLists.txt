# The gRPC server: mesh cache, reference-field cache, compute pool, and the geodesic-server
# executable.
find_package(gRPC CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's prometheus-cpp-dev: the metrics registry (core) and its HTTP exposer (pull, civetweb).
find_package(prometheus-cpp CONFIG REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

# UploadMesh's stream assembly, without transport (the fuzzers link it alone).
add_library(geodesic_mesh_upload STATIC mesh_upload.cpp)
add_library(geodesic::mesh_upload ALIAS geodesic_mesh_upload)
target_compile_options(geodesic_mesh_upload PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_mesh_upload PUBLIC geodesic::proto geodesic::core)

add_library(geodesic_server_lib STATIC
  call_admission.cpp
  distance_reactors.cpp
  distance_request.cpp
  path_reactor.cpp
  geodesic_server.cpp
  geodesic_service.cpp
  idle_timer.cpp
  mesh_cache.cpp
  mesh_geometry_reactor.cpp
  mesh_repository.cpp
  mesh_store.cpp
  metrics_endpoint.cpp
  reference_cache.cpp
  request_log.cpp
  result_budget.cpp
  service_metrics.cpp
  upload_reactor.cpp
  worker_pool.cpp
)
add_library(geodesic::server ALIAS geodesic_server_lib)
target_compile_options(geodesic_server_lib PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_server_lib
  PUBLIC geodesic::proto_conversions geodesic::core gRPC::grpc++ TBB::tbb absl::time
  PUBLIC geodesic::common
  PRIVATE geodesic::mesh_upload gRPC::grpc++_reflection PkgConfig::XXHASH
          prometheus-cpp::core prometheus-cpp::pull)

add_executable(geodesic-server main.cpp)
target_link_libraries(geodesic-server PRIVATE geodesic::server)
