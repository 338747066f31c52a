# The C++ client library for the geodesic service (geodesic::client), the Python package
# (python/), then the CLI.
if(GEODESIC_BUILD_SERVICE)
  find_package(gRPC CONFIG REQUIRED)
  add_library(geodesic_client STATIC geodesic_client.cpp)
  add_library(geodesic::client ALIAS geodesic_client)
  target_compile_options(geodesic_client PRIVATE -Wall -Wextra)
  target_link_libraries(geodesic_client
    PUBLIC geodesic::core geodesic::proto gRPC::grpc++ absl::time
    PUBLIC geodesic::common
    PRIVATE geodesic::proto_conversions)
  add_subdirectory(python)
endif()

add_subdirectory(cli)
