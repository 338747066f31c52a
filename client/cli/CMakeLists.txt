# The `geodesic` command-line tool.
find_package(Threads REQUIRED)

add_executable(geodesic
  arguments.cpp
  commands.cpp
  local_commands.cpp
  main.cpp
  progress.cpp
)
target_compile_options(geodesic PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(geodesic PRIVATE
  geodesic::core absl::status absl::statusor absl::strings absl::str_format Threads::Threads)

# The remote command table (geodesic --server ADDR ...): the service client's commands, or an
# empty table when the service is not built.
if(GEODESIC_BUILD_SERVICE)
  target_sources(geodesic PRIVATE remote_commands.cpp)
  target_link_libraries(geodesic PRIVATE geodesic::client)
else()
  target_sources(geodesic PRIVATE no_remote_commands.cpp)
endif()
