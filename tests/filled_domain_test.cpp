// The filled domain: every hole of a mesh filled by a faired patch, as one marching domain, and
// the open-boundary march across it (PatchModel::kMarchedFill, the default).
#include "core/filled_domain.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <span>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "core/distance_query.h"
#include "core/error_metrics.h"
#include "core/marching_front.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using analytic::RemoveFacesWhere;
using analytic::SubMesh;

// The unit icosphere with round holes of angular radius `radius` around `centres`.
SubMesh SphereWithHoles(int subdivisions, const std::vector<Vec3>& centres, double radius) {
  const TriangleMesh sphere = analytic::MakeIcosphere(subdivisions);
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(sphere, [&](const Vec3& c) {
    for (const Vec3& h : centres) {
      if (std::acos(std::clamp(Dot(c, h) / Norm(c) / Norm(h), -1.0, 1.0)) < radius) return true;
    }
    return false;
  });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return *std::move(holed);
}

TEST(FilledDomainTest, KeepsTheMeshVerticesFirstAndFillsEveryHole) {
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  const TriangleMesh& mesh = holed.mesh;
  const MeshAnalysis analysis = AnalyzeMesh(mesh);
  ASSERT_EQ(analysis.boundary_loops.size(), 2u);
  const FastMarchingSolver solver(mesh);
  absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
      FilledDomain::Build(solver, analysis);
  ASSERT_TRUE(domain.ok()) << domain.status();
  const ExtendedMesh& filled = (*domain)->mesh();
  EXPECT_EQ((*domain)->original_vertices(), mesh.num_vertices());
  EXPECT_GT(filled.num_vertices(), mesh.num_vertices());
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    ASSERT_EQ(filled.position(v), mesh.position(v)) << v;
    EXPECT_EQ((*domain)->hole_of_vertex(v), -1);
  }
  for (FaceId f = 0; f < mesh.num_faces(); ++f) ASSERT_EQ(filled.triangle(f), mesh.triangle(f));
  EXPECT_FALSE(filled.has_boundary());  // both holes closed
  ASSERT_EQ((*domain)->holes().size(), 2u);
  for (const DomainHole& hole : (*domain)->holes()) {
    EXPECT_TRUE(hole.filled) << hole.open_reason;
    EXPECT_GT(hole.vertex_count, 0u);
    for (std::size_t k = 0; k < hole.vertex_count; ++k) {
      // A fill vertex lies close to the sphere it stands in for (the default fill, finer than
      // the surface, bulges out by up to 3.0 %; 2 % at the rim's own spacing).
      EXPECT_NEAR(Norm(filled.position(static_cast<VertexId>(hole.first_vertex + k))), 1.0, 0.035);
    }
  }
}

// A plain fast-marching sweep from `source` over any surface the front marches on.
template <typename Surface, typename Stencils>
std::vector<double> MarchFrom(const Surface& surface, const Stencils& stencils, VertexId source) {
  MarchingFront front(surface, stencils, UpdateRule::kVirtualSource);
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  front.SeedSources({&s, 1});
  for (VertexId v = front.PopNext(); v != kInvalidIndex; v = front.PopNext()) {
    front.Accept(v);
    front.RelaxNeighbours(v, [&](VertexId t, const Candidate& c) { front.Offer(t, c.value); });
  }
  return front.AcceptedDistances();
}

// The domain reads the mesh and its stencils in place and stores only the fills and what they
// change: everything a march reads from it must be what the filled mesh as one TriangleMesh, with
// its own MarchingStencils, gives, in the same order, so the march is the same bit for bit. On a
// jittered, bumpy grid many obtuse corners beside the holes unfold across a rim once it is
// filled, which is the case the domain's own stencils are for.
TEST(FilledDomainTest, TheDomainMarchesAsTheFilledMeshWouldBitForBit) {
  std::vector<Vec3> jittered;
  const TriangleMesh grid = analytic::MakeGrid(70, 70, 1.0);
  for (VertexId v = 0; v < grid.num_vertices(); ++v) {
    const Vec3& p = grid.position(v);
    const double dx = 0.3 / 70 * std::sin(12.9898 * v), dy = 0.3 / 70 * std::cos(78.233 * v);
    jittered.push_back({p.x + dx, p.y + dy, 0.05 * std::sin(9 * p.x) * std::cos(7 * p.y)});
  }
  const TriangleMesh bumpy = *TriangleMesh::Create(
      std::move(jittered), std::vector<Triangle>(grid.triangles().begin(), grid.triangles().end()));
  absl::StatusOr<SubMesh> grid_holes = RemoveFacesWhere(bumpy, [](const Vec3& c) {
    return std::hypot(c.x - 0.3, c.y - 0.3) < 0.12 || std::hypot(c.x - 0.7, c.y - 0.6) < 0.08;
  });
  ASSERT_TRUE(grid_holes.ok()) << grid_holes.status();
  const SubMesh sphere_holes = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  const TriangleMesh& grid_mesh = grid_holes->mesh;
  for (const TriangleMesh* mesh : {&grid_mesh, &sphere_holes.mesh}) {
    const FastMarchingSolver solver(*mesh);
    absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
        FilledDomain::Build(solver, AnalyzeMesh(*mesh));
    ASSERT_TRUE(domain.ok()) << domain.status();
    const ExtendedMesh& extended = (*domain)->mesh();
    absl::StatusOr<TriangleMesh> whole = (*domain)->FilledMesh();
    ASSERT_TRUE(whole.ok()) << whole.status();
    const MarchingStencils whole_stencils(*whole);
    ASSERT_EQ(extended.num_vertices(), whole->num_vertices());
    ASSERT_EQ(extended.num_faces(), whole->num_faces());
    EXPECT_EQ(extended.has_boundary(), whole->has_boundary());
    for (FaceId f = 0; f < whole->num_faces(); ++f) {
      ASSERT_EQ(extended.triangle(f), whole->triangle(f)) << f;
      for (int k = 0; k < 3; ++k) {
        const HalfedgeId h = TriangleMesh::halfedge(f, k);
        ASSERT_EQ(extended.edge_length(h), whole->edge_length(h)) << h;
        ASSERT_EQ(extended.opposite(h), whole->opposite(h)) << h;
      }
    }
    std::size_t changed_mesh_vertices = 0;
    for (VertexId v = 0; v < whole->num_vertices(); ++v) {
      ASSERT_EQ(extended.position(v), whole->position(v)) << v;
      const std::span<const HalfedgeId> corners = extended.vertex_corners(v);
      ASSERT_TRUE(std::equal(corners.begin(), corners.end(), whole->vertex_corners(v).begin(),
                             whole->vertex_corners(v).end()))
          << v;
      const std::span<const std::uint32_t> own = (*domain)->stencils().virtual_stencils_of(v);
      const std::span<const std::uint32_t> expected = whole_stencils.virtual_stencils_of(v);
      ASSERT_EQ(own.size(), expected.size()) << v;
      for (std::size_t i = 0; i < own.size(); ++i) {
        const VirtualStencil& a = (*domain)->stencils().virtual_stencil(own[i]);
        const VirtualStencil& b = whole_stencils.virtual_stencil(expected[i]);
        ASSERT_EQ(std::tie(a.target, a.p, a.q), std::tie(b.target, b.p, b.q)) << v;
        ASSERT_EQ(
            std::tie(a.geometry.pq, a.geometry.pc, a.geometry.qc, a.geometry.cx, a.geometry.cy),
            std::tie(b.geometry.pq, b.geometry.pc, b.geometry.qc, b.geometry.cx, b.geometry.cy))
            << v;
      }
      if (v < mesh->num_vertices() &&
          expected.size() != solver.stencils().virtual_stencils_of(v).size()) {
        ++changed_mesh_vertices;
      }
    }
    if (mesh == &grid_mesh) EXPECT_GT(changed_mesh_vertices, 0u);
    for (VertexId source : {VertexId{0}, static_cast<VertexId>(mesh->num_vertices() / 2)}) {
      EXPECT_EQ(MarchFrom(extended, (*domain)->stencils(), source),
                MarchFrom(*whole, whole_stencils, source));
    }
  }
}

TEST(FilledDomainTest, AnExtensionThatWouldNotBeAValidMeshIsRefused) {
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(
      analytic::MakeGrid(8, 8, 1.0),
      [](const Vec3& c) { return std::abs(c.x - 0.5) < 0.25 && std::abs(c.y - 0.5) < 0.25; });
  ASSERT_TRUE(holed.ok()) << holed.status();
  const TriangleMesh& mesh = holed->mesh;
  const std::vector<VertexId> rim = AnalyzeMesh(mesh).boundary_loops.back().vertices;
  const VertexId centre = static_cast<VertexId>(mesh.num_vertices());  // the one extra vertex
  VertexId interior = 0;
  while (mesh.is_boundary_vertex(interior)) ++interior;
  std::vector<Triangle> fan;
  for (std::size_t i = 0; i < rim.size(); ++i)
    fan.push_back({rim[i], rim[(i + 1) % rim.size()], centre});
  auto extend = [&](std::vector<Triangle> triangles) {
    const std::vector<double> scale(triangles.size(), 1.0);
    return ExtendedMesh::Create(mesh, {{0.5, 0.5, 0}}, std::move(triangles), scale);
  };
  absl::StatusOr<ExtendedMesh> closed = extend(fan);
  ASSERT_TRUE(closed.ok()) << closed.status();
  EXPECT_TRUE(closed->has_boundary());  // the grid's outer border is left
  EXPECT_EQ(closed->vertex_corners(rim[0]).size(), mesh.vertex_corners(rim[0]).size() + 2);

  auto expect_refused = [&](std::vector<Triangle> triangles, std::string_view words) {
    const absl::StatusOr<ExtendedMesh> bad = extend(std::move(triangles));
    ASSERT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument) << words;
    EXPECT_NE(std::string(bad.status().message()).find(words), std::string::npos) << bad.status();
  };
  expect_refused({{rim[0], rim[1], centre + 1}}, "references vertex");
  expect_refused({{rim[0], rim[1], interior}}, "not on the mesh's boundary");
  std::vector<Triangle> doubled = fan;
  doubled.push_back({rim[0], rim[1], rim[3]});  // a second extra face along the rim edge
  expect_refused(doubled, "non-manifold");
  expect_refused({{rim[0], rim[1], centre}, {rim[4], rim[5], centre}}, "more than one fan");
  EXPECT_EQ(ExtendedMesh::Create(mesh, {{0.5, 0.5, 0}}, fan, {1.0}).status().code(),
            absl::StatusCode::kInvalidArgument);  // one scale per extra face
}

TEST(FilledDomainTest, AThinPlateFillStaysOnTheSphereAndACurvatureContinuousOneBulges) {
  // The default (continuity 1) against the curvature-continuous option, on a cap of angular
  // radius 0.5: the second is kept selectable because it measured a lower median on scanned
  // meshes, and this records what it does on a sphere.
  const SubMesh holed = SphereWithHoles(5, {{0.0, 0.6, 0.8}}, 0.5);
  const MeshAnalysis analysis = AnalyzeMesh(holed.mesh);
  const FastMarchingSolver solver(holed.mesh);
  auto worst_deviation = [&](int continuity) {
    FilledDomainOptions options;
    options.continuity = continuity;
    absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
        FilledDomain::Build(solver, analysis, options);
    EXPECT_TRUE(domain.ok()) << domain.status();
    double worst = 0;
    for (VertexId v = static_cast<VertexId>(holed.mesh.num_vertices());
         v < (*domain)->mesh().num_vertices(); ++v) {
      worst = std::max(worst, std::abs(Norm((*domain)->mesh().position(v)) - 1));
    }
    return worst;
  };
  EXPECT_LT(worst_deviation(1), 0.04);  // measured 3.4 % (2.3 % at the rim's own spacing)
  EXPECT_GT(worst_deviation(2), 0.05);  // measured 9 %
}

TEST(FilledDomainTest, TheFillShapeReachesEveryFill) {
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  const MeshAnalysis analysis = AnalyzeMesh(holed.mesh);
  const FastMarchingSolver solver(holed.mesh);
  auto build = [&](const FillShapeOptions& shape) {
    FilledDomainOptions options;
    options.fill_shape = shape;
    absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
        FilledDomain::Build(solver, analysis, options);
    EXPECT_TRUE(domain.ok()) << domain.status();
    return *std::move(domain);
  };
  const std::unique_ptr<const FilledDomain> standard = build({});
  FillShapeOptions finer;
  finer.spacing_scale = 0.5;
  const std::unique_ptr<const FilledDomain> fine = build(finer);
  FillShapeOptions cotangent;
  cotangent.weights = FairingWeights::kCotangent;
  const std::unique_ptr<const FilledDomain> faired = build(cotangent);
  ASSERT_EQ(standard->holes().size(), 2u);
  for (std::size_t h = 0; h < 2; ++h) {
    ASSERT_TRUE(standard->holes()[h].filled && fine->holes()[h].filled &&
                faired->holes()[h].filled);
    EXPECT_GT(fine->holes()[h].vertex_count, 2 * standard->holes()[h].vertex_count);
    const DomainHole& hole = faired->holes()[h];
    for (std::size_t k = 0; k < hole.vertex_count; ++k) {
      EXPECT_NEAR(Norm(faired->mesh().position(static_cast<VertexId>(hole.first_vertex + k))), 1.0,
                  0.02);
    }
  }
}

// The measurement seam (bench/accuracy_harness --oracle-fill): what it does to a fill is what the
// domain holds, for every filled loop, and the rim stays where the mesh has it.
TEST(FilledDomainTest, AReshapedFillIsWhatTheDomainHolds) {
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  const MeshAnalysis analysis = AnalyzeMesh(holed.mesh);
  ASSERT_EQ(analysis.boundary_loops.size(), 2u);
  const FastMarchingSolver solver(holed.mesh);
  FilledDomainOptions options;
  std::atomic<int> calls = 0;
  std::atomic<std::size_t> rim_vertices = 0;
  // Onto the sphere the fill stands in for (the default fill bulges out of it, by up to 3 %).
  options.reshape_fill = [&](const BoundaryLoop& rim, HoleFill& fill) {
    ++calls;
    rim_vertices += rim.vertices.size();
    for (std::size_t v = rim.vertices.size(); v < fill.positions.size(); ++v) {
      fill.positions[v] = (1 / Norm(fill.positions[v])) * fill.positions[v];
    }
  };
  absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
      FilledDomain::Build(solver, analysis, options);
  ASSERT_TRUE(domain.ok()) << domain.status();
  EXPECT_EQ(calls.load(), 2);
  EXPECT_EQ(rim_vertices.load(), analysis.boundary_loops[0].vertices.size() +
                                     analysis.boundary_loops[1].vertices.size());
  for (VertexId v = 0; v < holed.mesh.num_vertices(); ++v) {
    ASSERT_EQ((*domain)->mesh().position(v), holed.mesh.position(v)) << v;
  }
  for (const DomainHole& hole : (*domain)->holes()) {
    ASSERT_TRUE(hole.filled) << hole.open_reason;
    for (std::size_t k = 0; k < hole.vertex_count; ++k) {
      EXPECT_NEAR(Norm((*domain)->mesh().position(static_cast<VertexId>(hole.first_vertex + k))),
                  1.0, 1e-12);
    }
  }
}

TEST(FilledDomainTest, TheMemoryCountedBeforeTheBuildGrowsWithAFinerFill) {
  // What a mesh is charged before its first open-boundary query builds the domain grows with the
  // fills' spacing at least as much as the built domain does.
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  std::vector<double> counted, built;
  for (double scale : {1.0, 0.5}) {
    FilledDomainOptions options;
    options.fill_shape.spacing_scale = scale;
    auto prepared = PreparedMesh::Create(holed.mesh, options);
    counted.push_back(static_cast<double>(prepared->open_boundary().memory_bytes()));
    ASSERT_TRUE(prepared->open_boundary().BuildHoleTables(OpenBoundaryOptions{}).ok());
    ASSERT_NE(prepared->open_boundary().filled_domain(), nullptr);
    built.push_back(static_cast<double>(prepared->open_boundary().memory_bytes()));
  }
  EXPECT_GT(built[1], built[0]);
  EXPECT_GE(counted[1] / counted[0], built[1] / built[0]);  // measured 1.25 against 1.10
}

TEST(FilledDomainTest, BothContinuitiesFillAPlanarHoleInItsPlane) {
  const TriangleMesh grid = analytic::MakeGrid(60, 60, 1.0);
  absl::StatusOr<SubMesh> holed =
      RemoveFacesWhere(grid, [](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < 0.2; });
  ASSERT_TRUE(holed.ok());
  const MeshAnalysis analysis = AnalyzeMesh(holed->mesh);
  const FastMarchingSolver solver(holed->mesh);
  for (int continuity : {1, 2}) {
    FilledDomainOptions options;
    options.continuity = continuity;
    absl::StatusOr<std::unique_ptr<const FilledDomain>> domain =
        FilledDomain::Build(solver, analysis, options);
    ASSERT_TRUE(domain.ok()) << domain.status();
    std::size_t filled = 0;
    for (const DomainHole& hole : (*domain)->holes()) {
      if (!hole.filled) {
        // The grid's outer border would be filled over the whole grid: it is left open.
        EXPECT_NE(hole.open_reason.find("border of an open surface"), std::string::npos)
            << hole.open_reason;
        continue;
      }
      ++filled;
      for (std::size_t k = 0; k < hole.vertex_count; ++k) {
        const Vec3& p = (*domain)->mesh().position(static_cast<VertexId>(hole.first_vertex + k));
        EXPECT_NEAR(p.z, 0.0, 1e-12);
        EXPECT_LT(std::hypot(p.x - 0.5, p.y - 0.5), 0.21);
      }
    }
    EXPECT_EQ(filled, 1u);
  }
}

// A flat annulus around a round hole of radius 1 with `around` vertices per ring, its rings
// spaced geometrically out to radius 3 (so the hole is a small part of the surface).
TriangleMesh MakeAnnulus(int around, int rings) {
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  for (int r = 0; r <= rings; ++r) {
    const double radius = std::pow(3.0, static_cast<double>(r) / rings);
    for (int k = 0; k < around; ++k) {
      const double angle = 2 * std::numbers::pi * k / around;
      positions.push_back({radius * std::cos(angle), radius * std::sin(angle), 0});
    }
  }
  auto vertex = [&](int r, int k) { return static_cast<VertexId>(r * around + k % around); };
  for (int r = 0; r < rings; ++r) {
    for (int k = 0; k < around; ++k) {
      triangles.push_back({vertex(r, k), vertex(r, k + 1), vertex(r + 1, k)});
      triangles.push_back({vertex(r, k + 1), vertex(r + 1, k + 1), vertex(r + 1, k)});
    }
  }
  absl::StatusOr<TriangleMesh> mesh =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

// Plain FMM and open-boundary from one vertex, and the filled domain the second built.
struct BothFields {
  DistanceField fmm;
  OpenBoundaryField open;
  const FilledDomain* domain = nullptr;
  bool ok() const { return domain != nullptr; }
};

BothFields MarchBoth(const PreparedMesh& prepared, VertexId source) {
  BothFields both;
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  absl::StatusOr<DistanceField> fmm = prepared.fast_marching().Compute({&s, 1});
  EXPECT_TRUE(fmm.ok()) << fmm.status();
  if (!fmm.ok()) return both;
  absl::StatusOr<OpenBoundaryField> open = prepared.open_boundary().Compute({&s, 1}, *fmm);
  EXPECT_TRUE(open.ok()) << open.status();
  if (!open.ok()) return both;
  both.fmm = *std::move(fmm);
  both.open = *std::move(open);
  both.domain = prepared.open_boundary().filled_domain();
  return both;
}

TEST(FilledDomainTest, ALoopOfFiveThousandRimVerticesIsFilledWithinTheBudgetAndCrossed) {
  // A round hole of 5000 rim vertices in a plane: it is filled within the vertex budget, and
  // distance crosses it in a straight line instead of going half way round the rim.
  auto prepared = PreparedMesh::Create(MakeAnnulus(5000, 12));
  // From a vertex on the hole's rim, at angle 0.
  const BothFields f = MarchBoth(*prepared, 0);
  ASSERT_TRUE(f.ok());
  const DistanceField* fmm = &f.fmm;
  const OpenBoundaryField* open = &f.open;
  const FilledDomain* domain = f.domain;
  ASSERT_EQ(domain->holes().size(), 2u);
  std::size_t filled = 0;
  for (const DomainHole& hole : domain->holes()) {
    if (!hole.filled) continue;  // the outer border
    ++filled;
    // Past the budget each ring inward is spaced up to twice as wide as the one outside it, so
    // the fill stays within a small multiple of its rim (measured 11504 vertices; 9849 at the
    // rim's own spacing).
    EXPECT_LE(hole.vertex_count, 5 * 5000u / 2);
  }
  EXPECT_EQ(filled, 1u);
  const VertexId opposite = 2500;                                // the rim vertex across the hole
  EXPECT_NEAR(fmm->distance[opposite], std::numbers::pi, 0.01);  // half way round
  EXPECT_NEAR(open->distance[opposite], 2.0, 0.02);              // straight across
  EXPECT_GE(open->distance[opposite], 2.0 * (1 - 1e-9));         // never below the chord
  EXPECT_EQ(open->holes_crossed, 1u);
}

// Distance from point (x, y) to the segment from a to b.
double DistanceToSegment(double x, double y, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a, ap = Vec3{x, y, 0} - a;
  const double t = std::clamp(Dot(ap, ab) / Dot(ab, ab), 0.0, 1.0);
  return Norm(ap - t * ab);
}

TEST(FilledDomainTest, AWindingSlotIsTriangulatedInItsPlaneAndCrossed) {
  // A snake-shaped slot 0.03 wide along five rows of a wavy unit grid: its rim (1920 vertices)
  // is far too long for a round hole, so rings cannot span it; its plane can. The fill follows
  // the waves, and distance crosses the slot straight instead of going round the snake's end.
  const std::vector<Vec3> path = {{0.1, 0.1, 0}, {0.9, 0.1, 0}, {0.9, 0.3, 0}, {0.1, 0.3, 0},
                                  {0.1, 0.5, 0}, {0.9, 0.5, 0}, {0.9, 0.7, 0}, {0.1, 0.7, 0},
                                  {0.1, 0.9, 0}, {0.9, 0.9, 0}};
  auto height = [](double x, double y) { return 0.05 * std::sin(6 * x) * std::cos(5 * y); };
  const TriangleMesh flat = analytic::MakeGrid(200, 200, 1.0);
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  for (VertexId v = 0; v < flat.num_vertices(); ++v) {
    const Vec3& p = flat.position(v);
    positions.push_back({p.x, p.y, height(p.x, p.y)});
  }
  for (FaceId f = 0; f < flat.num_faces(); ++f) triangles.push_back(flat.triangle(f));
  absl::StatusOr<TriangleMesh> wavy = TriangleMesh::Create(std::move(positions), triangles);
  ASSERT_TRUE(wavy.ok()) << wavy.status();
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(*wavy, [&](const Vec3& c) {
    for (std::size_t k = 0; k + 1 < path.size(); ++k) {
      if (DistanceToSegment(c.x, c.y, path[k], path[k + 1]) < 0.015) return true;
    }
    return false;
  });
  ASSERT_TRUE(holed.ok()) << holed.status();
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  const TriangleMesh& mesh = prepared->mesh();
  auto nearest = [&](double x, double y) {
    VertexId best = 0;
    auto apart = [&](VertexId v) {
      return std::hypot(mesh.position(v).x - x, mesh.position(v).y - y);
    };
    for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
      if (apart(v) < apart(best)) best = v;
    }
    return best;
  };
  const VertexId below = nearest(0.5, 0.27), above = nearest(0.5, 0.33);
  const double straight = Distance(mesh.position(below), mesh.position(above));
  const BothFields f = MarchBoth(*prepared, below);
  ASSERT_TRUE(f.ok());
  const DistanceField* fmm = &f.fmm;
  const OpenBoundaryField* open = &f.open;
  const FilledDomain* domain = f.domain;
  std::size_t planar = 0;
  for (const DomainHole& hole : domain->holes()) {
    if (!hole.filled) continue;  // the grid's border
    EXPECT_EQ(hole.layout, FillLayout::kPlanar);
    EXPECT_GT(prepared->analysis().boundary_loops[hole.loop].vertices.size(), 1500u);
    EXPECT_GT(hole.vertex_count, 1000u);
    double worst = 0;  // measured 4e-5 on waves of amplitude 0.05
    for (std::size_t k = 0; k < hole.vertex_count; ++k) {
      const Vec3& p = domain->mesh().position(static_cast<VertexId>(hole.first_vertex + k));
      worst = std::max(worst, std::abs(p.z - height(p.x, p.y)));
    }
    EXPECT_LT(worst, 1e-3);
    ++planar;
  }
  EXPECT_EQ(planar, 1u);
  EXPECT_EQ(open->holes_crossed, 1u);
  EXPECT_GT(fmm->distance[above], 5 * straight);  // round the snake's end
  EXPECT_GE(open->distance[above], straight * (1 - 1e-9));
  EXPECT_LT(open->distance[above], 1.05 * straight);  // straight across
}

TEST(FilledDomainTest, TheReferenceBesideTheMarchGivesTheSameFieldBitForBit) {
  // With two threads the reference and the filled domain's march run side by side; with one, one
  // after the other; with the reference at hand, the march alone. The same field every time.
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  auto prepared = PreparedMesh::Create(holed.mesh);
  const SurfacePoint s = SurfacePoint::AtVertex(3);
  DistanceOptions options;
  options.method = DistanceMethod::kOpenBoundary;
  std::vector<std::vector<double>> fields;
  for (int threads : {2, 1, 2}) {
    std::shared_ptr<const DistanceField> reference;
    absl::StatusOr<DistanceAnswer> answer =
        AnswerWithNewReference(*prepared, {&s, 1}, options, {{}, threads}, {}, &reference);
    ASSERT_TRUE(answer.ok()) << answer.status();
    ASSERT_NE(reference, nullptr);
    fields.emplace_back(answer->distance().begin(), answer->distance().end());
    absl::StatusOr<DistanceAnswer> reused =
        AnswerFromReference(*prepared, {&s, 1}, options, reference);
    ASSERT_TRUE(reused.ok());
    fields.emplace_back(reused->distance().begin(), reused->distance().end());
  }
  absl::StatusOr<OpenBoundaryField> direct = prepared->open_boundary().Compute({&s, 1});
  ASSERT_TRUE(direct.ok());
  fields.push_back(direct->distance);
  for (const std::vector<double>& field : fields) {
    ASSERT_EQ(field.size(), fields[0].size());
    for (std::size_t v = 0; v < field.size(); ++v) {
      ASSERT_EQ(std::memcmp(&field[v], &fields[0][v], sizeof(double)), 0) << v;
    }
  }
  EXPECT_GT(prepared->open_boundary().filled_domain()->holes().size(), 0u);
}

TEST(FilledDomainTest, MarchedFillOnASphereWithHolesRemovesMostOfTheHoleError) {
  const TriangleMesh sphere = analytic::MakeIcosphere(5);
  const SubMesh holed = SphereWithHoles(5, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.35);
  auto prepared = PreparedMesh::Create(holed.mesh);
  VertexId source = 0;
  double best = -2;
  for (VertexId v = 0; v < prepared->mesh().num_vertices(); ++v) {
    const double along = Dot(prepared->mesh().position(v), Vec3{0.8, 0.0, -0.6});
    if (along > best) best = along, source = v;
  }
  const SurfacePoint closed_source = SurfacePoint::AtVertex(holed.original_vertex[source]);
  absl::StatusOr<DistanceField> closed = ComputeFastMarching(sphere, {&closed_source, 1});
  ASSERT_TRUE(closed.ok());
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  for (double lambda : {0.0, 0.5, 1.0}) {
    OpenBoundaryOptions options;
    options.lambda = lambda;
    absl::StatusOr<OpenBoundaryField> open =
        prepared->open_boundary().Compute({&s, 1}, *fmm, options);
    ASSERT_TRUE(open.ok()) << open.status();
    const double e_fmm =
        MeanRelativeError(fmm->distance, closed->distance, holed.original_vertex).mean;
    const double e_open =
        MeanRelativeError(open->distance, closed->distance, holed.original_vertex).mean;
    EXPECT_GT(e_fmm, 3e-3);
    // Measured 0.057 (0.011 with the calibrated fill at the rim's own spacing, whose sphere is
    // rounder; faired-fill tables: 0.033).
    EXPECT_LT(e_open, 0.065 * e_fmm) << lambda;
    for (VertexId v = 0; v < prepared->mesh().num_vertices(); ++v) {
      ASSERT_FALSE(std::isnan(open->distance[v]));
      ASSERT_LE(open->distance[v], fmm->distance[v]) << v;
      ASSERT_GE(
          open->distance[v],
          Distance(prepared->mesh().position(v), prepared->mesh().position(source)) * (1 - 1e-12))
          << v;
    }
    EXPECT_EQ(open->holes_crossed, 2u);
    EXPECT_TRUE(open->holes_left_open.empty());
  }
}

TEST(FilledDomainTest, AHoleBeyondTheGateIsLeftOpenAndSaysSo) {
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}}, 0.5);
  auto prepared = PreparedMesh::Create(holed.mesh);
  const SurfacePoint s = SurfacePoint::AtVertex(0);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  OpenBoundaryOptions gated;
  gated.max_filled_curvature = 0.1;  // the cap's curvature is about 2 pi (1 - cos 0.5) = 0.77
  absl::StatusOr<OpenBoundaryField> open = prepared->open_boundary().Compute({&s, 1}, *fmm, gated);
  ASSERT_TRUE(open.ok()) << open.status();
  EXPECT_EQ(open->holes_crossed, 0u);
  ASSERT_EQ(open->holes_left_open.size(), 1u);
  EXPECT_NE(open->holes_left_open[0].find("beyond the curvature gate"), std::string::npos)
      << open->holes_left_open[0];
  OpenBoundaryOptions bad = gated;
  bad.max_filled_curvature = std::nan("");
  EXPECT_EQ(prepared->open_boundary().Compute({&s, 1}, *fmm, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// The rim crease (the part of the patch's curvature a fill leaves on its rim) is near zero for a
// fill that continues the surface, and a fill whose crease is beyond the gate is not crossed.
TEST(FilledDomainTest, AFillThatFoldsAtItsRimIsNotCrossedAndSaysSo) {
  const TriangleMesh grid = analytic::MakeGrid(40, 40, 1.0);
  absl::StatusOr<SubMesh> planar =
      RemoveFacesWhere(grid, [](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < 0.2; });
  ASSERT_TRUE(planar.ok());
  const FastMarchingSolver planar_solver(planar->mesh);
  absl::StatusOr<std::unique_ptr<const FilledDomain>> flat =
      FilledDomain::Build(planar_solver, AnalyzeMesh(planar->mesh));
  ASSERT_TRUE(flat.ok()) << flat.status();
  for (const DomainHole& hole : (*flat)->holes()) {
    if (hole.filled) EXPECT_NEAR(hole.rim_crease, 0.0, 1e-9);
  }

  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}}, 0.5);
  auto prepared = PreparedMesh::Create(holed.mesh);
  const SurfacePoint s = SurfacePoint::AtVertex(0);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  absl::StatusOr<OpenBoundaryField> crossed = prepared->open_boundary().Compute({&s, 1}, *fmm);
  ASSERT_TRUE(crossed.ok()) << crossed.status();
  EXPECT_EQ(crossed->holes_crossed, 1u);
  const FilledDomain* domain = prepared->open_boundary().filled_domain();
  ASSERT_NE(domain, nullptr);
  ASSERT_EQ(domain->holes().size(), 1u);
  const DomainHole& cap = domain->holes()[0];
  ASSERT_TRUE(cap.filled);
  // The cap's curvature is about 2 pi (1 - cos 0.5) = 0.77 sr; the thin plate carries most of
  // it inside.
  EXPECT_LT(std::abs(cap.rim_crease), 0.25 * cap.total_curvature) << cap.rim_crease;

  OpenBoundaryOptions gated;
  gated.max_fill_crease = cap.rim_crease - 0.01;
  absl::StatusOr<OpenBoundaryField> open = prepared->open_boundary().Compute({&s, 1}, *fmm, gated);
  ASSERT_TRUE(open.ok()) << open.status();
  EXPECT_EQ(open->holes_crossed, 0u);
  ASSERT_EQ(open->holes_left_open.size(), 1u);
  EXPECT_NE(open->holes_left_open[0].find("curvature on its rim"), std::string::npos)
      << open->holes_left_open[0];
  // Left open, the field bends around the hole again: behind it the values are higher than
  // where the fill was crossed.
  double lowered = 0;
  for (std::size_t v = 0; v < open->distance.size(); ++v) {
    lowered = std::max(lowered, open->distance[v] - crossed->distance[v]);
  }
  EXPECT_GT(lowered, 0.0);
  OpenBoundaryOptions bad = gated;
  bad.max_fill_crease = std::nan("");
  EXPECT_EQ(prepared->open_boundary().Compute({&s, 1}, *fmm, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(FilledDomainTest, RejectsACalibrationQuantileOutsideZeroToOne) {
  const SubMesh holed = SphereWithHoles(3, {{1, 0.2, 0}}, 0.4);
  const MeshAnalysis analysis = AnalyzeMesh(holed.mesh);
  const FastMarchingSolver solver(holed.mesh);
  for (double quantile : {-0.1, 1.5, std::nan("")}) {
    FilledDomainOptions options;
    options.calibration_quantile = quantile;
    EXPECT_EQ(FilledDomain::Build(solver, analysis, options).status().code(),
              absl::StatusCode::kInvalidArgument)
        << quantile;
  }
}

TEST(FilledDomainTest, DistancesScaleWithTheMesh) {
  const SubMesh holed = SphereWithHoles(3, {{1, 0.2, 0}, {-0.3, 1, 0.4}}, 0.4);
  auto field_at_scale = [&](double scale) {
    std::vector<Vec3> positions(holed.mesh.positions().begin(), holed.mesh.positions().end());
    for (Vec3& p : positions) p = scale * p;
    absl::StatusOr<TriangleMesh> scaled = TriangleMesh::Create(
        std::move(positions), {holed.mesh.triangles().begin(), holed.mesh.triangles().end()});
    EXPECT_TRUE(scaled.ok()) << scaled.status();
    auto prepared = PreparedMesh::Create(*std::move(scaled));
    const SurfacePoint sources[] = {SurfacePoint::AtVertex(3),
                                    SurfacePoint::InFace(7, {0.2, 0.3, 0.5})};
    DistanceQuery query;
    query.sources = sources;
    absl::StatusOr<DistanceResult> result = prepared->Compute(query);
    EXPECT_TRUE(result.ok()) << result.status();
    return result->distance;
  };
  const std::vector<double> unit = field_at_scale(1.0);
  for (double scale : {1e-6, 1e-3, 1e3, 1e6}) {
    const std::vector<double> scaled = field_at_scale(scale);
    for (std::size_t v = 0; v < unit.size(); ++v) {
      ASSERT_NEAR(scaled[v] / scale, unit[v], 1e-9 * std::max(1.0, unit[v])) << scale << " " << v;
    }
  }
}

TEST(FilledDomainTest, ACancelledBuildIsRedoneByTheNextQuery) {
  const SubMesh holed = SphereWithHoles(4, {{1, 0.2, 0}}, 0.4);
  auto prepared = PreparedMesh::Create(holed.mesh);
  const SurfacePoint s = SurfacePoint::AtVertex(0);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  OpenBoundaryOptions cancelled;
  cancelled.execution.cancel = [] { return true; };
  EXPECT_EQ(prepared->open_boundary().Compute({&s, 1}, *fmm, cancelled).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(prepared->open_boundary().filled_domain(), nullptr);
  absl::StatusOr<OpenBoundaryField> open = prepared->open_boundary().Compute({&s, 1}, *fmm);
  ASSERT_TRUE(open.ok()) << open.status();
  EXPECT_NE(prepared->open_boundary().filled_domain(), nullptr);
}

}  // namespace
}  // namespace geodesic
