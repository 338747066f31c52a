# The `geodesic` command-line tool.
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)

# The picture side of `geodesic render`: a software rasterizer, a label font and PNG files
# through libpng. Independent of the core, so tests can drive it with plain arrays.
add_library(geodesic_mesh_renderer STATIC bitmap_font.cpp mesh_renderer.cpp png_image.cpp)
target_include_directories(geodesic_mesh_renderer PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(geodesic_mesh_renderer PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(geodesic_mesh_renderer
  PUBLIC absl::status absl::statusor absl::strings absl::str_format PNG::PNG)

add_executable(geodesic
  arguments.cpp
  command_helpers.cpp
  commands.cpp
  fill_command.cpp
  local_commands.cpp
  main.cpp
  matrix_command.cpp
  path_command.cpp
  progress.cpp
  render_command.cpp
)
target_compile_options(geodesic PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(geodesic PRIVATE
  geodesic::core geodesic_mesh_renderer absl::status absl::statusor absl::strings
  absl::str_format Threads::Threads)

# The remote command table (geodesic --server ADDR ...): the service client's commands, or an
# empty table when the service is not built.
if(GEODESIC_BUILD_SERVICE)
  target_sources(geodesic PRIVATE remote_commands.cpp)
  target_link_libraries(geodesic PRIVATE geodesic::client)
else()
  target_sources(geodesic PRIVATE no_remote_commands.cpp)
endif()
