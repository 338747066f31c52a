# What the client and the server share: content-derived mesh ids, the mesh summary, bearer
# tokens and TLS files. Depends on the core (and Abseil, libxxhash, OpenSSL) only; no transport.
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(OpenSSL REQUIRED)

add_library(geodesic_common STATIC auth_token.cpp mesh_id.cpp mesh_info.cpp tls_files.cpp
  utf8.cpp)
add_library(geodesic::common ALIAS geodesic_common)
target_compile_options(geodesic_common PRIVATE -Wall -Wextra)
target_link_libraries(geodesic_common PUBLIC geodesic::core
  PRIVATE PkgConfig::XXHASH OpenSSL::SSL OpenSSL::Crypto)
