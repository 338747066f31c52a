# The geodesic engine: meshes, boundary analysis and solvers. No transport dependency.
add_library(geodesic_core
  boundary_analysis.cpp
  distance_query.cpp
  error_metrics.cpp
  execution_context.cpp
  extended_mesh.cpp
  fast_marching.cpp
  file_bytes.cpp
  huge_pages.cpp
  field_io.cpp
  fill_calibration.cpp
  funnel_straightening.cpp
  geodesic_path.cpp
  path_io.cpp
  gradient_trace.cpp
  filled_domain.cpp
  hole_fill.cpp
  hole_model.cpp
  hole_punching.cpp
  marching_stencils.cpp
  mesh_io.cpp
  open_boundary_fmm.cpp
  parallel_for.cpp
  polygon_triangulation.cpp
  prepared_mesh.cpp
  surface_point.cpp
  triangle_mesh.cpp
)
add_library(geodesic::core ALIAS geodesic_core)
target_include_directories(geodesic_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(geodesic_core PRIVATE -Wall -Wextra -Wpedantic)
find_package(Threads REQUIRED)
# Eigen: the sparse Cholesky solve of the hole fills' fairing (header-only).
find_package(Eigen3 CONFIG REQUIRED)
target_link_libraries(geodesic_core
  PUBLIC absl::status absl::statusor absl::strings absl::str_format
  PRIVATE OpenMeshCore Threads::Threads Eigen3::Eigen)
