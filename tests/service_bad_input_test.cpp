// The bad-input table of docs/reliability.md, one test per row: each row sends its input over
// the wire to an in-process server and checks the status code and the stable part of the
// message. After every row the server must still be SERVING, must hold exactly the meshes and
// bytes it held before (unless the row is a legal upload), and must still answer a good query
// with the local computation's values. Rows that are not errors check the field they return.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client/geodesic_client.h"
#include "core/file_bytes.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

// The client library and the test fixture (tests/service_test_fixture.h), throughout.
using namespace client;        // NOLINT(google-build-using-namespace)
using namespace test_support;  // NOLINT(google-build-using-namespace)
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The limits of the table's server: small enough that the "over the limit" rows are cheap, large
// enough for the 10K-source row.
constexpr std::uint64_t kMaxMeshVertices = 20'000;
constexpr int kMaxReceiveMessageBytes = 1 << 20;

// What a row left behind, beyond its status.
struct RowOutcome {
  absl::Status status;
  // Set by a legal upload: the id it stored (deleted again after the row's checks).
  std::string stored_mesh_id;
};

// The server, its client and the base mesh every query row uses, shared by the whole table.
struct TableServer {
  std::unique_ptr<GeodesicServer> server;
  std::unique_ptr<GeodesicClient> client;
  std::shared_ptr<const PreparedMesh> base;  // the local copy of the uploaded base mesh
  std::string base_id;

  RemoteDistanceRequest Request(std::vector<SurfacePoint> sources) const {
    RemoteDistanceRequest request;
    request.mesh_id = base_id;
    request.sources = std::move(sources);
    return request;
  }
};

TableServer* table = nullptr;

struct BadInputRow {
  std::string name;  // the gtest name of the row
  absl::StatusCode code;
  std::string message;  // a stable substring of the status message ("" for OK rows)
  std::function<RowOutcome()> send;
};

// gtest prints the row by its name, not its bytes.
void PrintTo(const BadInputRow& row, std::ostream* os) { *os << row.name; }

// --- helpers for the rows ---------------------------------------------------------------------

RowOutcome Upload(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles) {
  absl::StatusOr<v1::MeshInfo> info = table->client->UploadMesh(positions, triangles);
  if (!info.ok()) return {info.status(), ""};
  return {absl::OkStatus(), info->mesh_id()};
}

RowOutcome UploadBytes(const std::string& bytes, const std::string& format) {
  absl::StatusOr<v1::MeshInfo> info = table->client->UploadMeshBytes(bytes, format);
  if (!info.ok()) return {info.status(), ""};
  return {absl::OkStatus(), info->mesh_id()};
}

RowOutcome Query(const RemoteDistanceRequest& request) {
  return {table->client->ComputeDistance(request).status(), ""};
}

// Both methods on `mesh_id` give the local field of `local` for `sources`; returns the results.
std::vector<RemoteDistanceResult> ExpectBothMethodsMatchLocal(const std::string& mesh_id,
                                                              const PreparedMesh& local,
                                                              std::vector<SurfacePoint> sources) {
  std::vector<RemoteDistanceResult> results;
  for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
    RemoteDistanceRequest request;
    request.mesh_id = mesh_id;
    request.sources = sources;
    request.method = method;
    absl::StatusOr<RemoteDistanceResult> result = table->client->ComputeDistance(request);
    EXPECT_TRUE(result.ok()) << result.status();
    if (!result.ok()) continue;
    const DistanceResult expected = LocalCompute(local, request);
    EXPECT_TRUE(BitwiseEqual(result->distance, expected.distance));
    EXPECT_EQ(result->unreached_count, expected.unreached_count);
    for (const SurfacePoint& s : sources) {
      if (const VertexId* v = std::get_if<VertexId>(&s.location)) {
        EXPECT_EQ(result->distance[*v], 0.0) << "source vertex " << *v;
      }
    }
    results.push_back(*std::move(result));
  }
  return results;
}

// A binary little-endian PLY of a small grid, as WriteMesh writes it.
std::string BinaryPlyBytes() {
  const std::string path = ::testing::TempDir() + "/bad_input_grid.ply";
  EXPECT_TRUE(WriteMesh(analytic::MakeGrid(4, 4, 1.0), path).ok());
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Two unit grids side by side with a gap: two components of (n+1)^2 vertices each.
TriangleMesh TwoComponents(int n) {
  const TriangleMesh a = analytic::MakeGrid(n, n, 1.0);
  std::vector<Vec3> positions(a.positions().begin(), a.positions().end());
  std::vector<Triangle> triangles(a.triangles().begin(), a.triangles().end());
  const VertexId offset = static_cast<VertexId>(positions.size());
  for (const Vec3& p : a.positions()) positions.push_back({p.x + 2.0, p.y, p.z});
  for (const Triangle& t : a.triangles()) {
    triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

// A legal upload whose local copy answers like the server: returns its id in the outcome and
// runs `check` on the uploaded mesh.
RowOutcome UploadAndCheck(const TriangleMesh& mesh,
                          const std::function<void(const std::string&, const PreparedMesh&,
                                                   const v1::MeshInfo&)>& check) {
  absl::StatusOr<v1::MeshInfo> info = table->client->UploadMesh(mesh);
  if (!info.ok()) return {info.status(), ""};
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(mesh);
  check(info->mesh_id(), *local, *info);
  return {absl::OkStatus(), info->mesh_id()};
}

const std::vector<Vec3> kTriangle = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

// --- the table --------------------------------------------------------------------------------

std::vector<BadInputRow> Rows() {
  using absl::StatusCode;
  std::vector<BadInputRow> rows;

  // ---- uploads ----
  rows.push_back(
      {"EmptyFile", StatusCode::kInvalidArgument, "empty", [] { return UploadBytes("", "obj"); }});
  // Caught by the client before anything is sent: protobuf would not serialize the header.
  rows.push_back(
      {"NameNotUtf8", StatusCode::kInvalidArgument, "the mesh name is not valid UTF-8", [] {
         const TriangleMesh grid = analytic::MakeGrid(3, 3, 1.0);
         return RowOutcome{table->client->UploadMesh(grid, "bad\xff name").status(), ""};
       }});
  rows.push_back({"UnsupportedFormat", StatusCode::kInvalidArgument,
                  "unsupported mesh format \"3ds\"", [] { return UploadBytes("solid x", "3ds"); }});
  rows.push_back({"EmptyArrays", StatusCode::kInvalidArgument, "mesh has no vertices",
                  [] { return Upload({}, {}); }});
  rows.push_back({"GarbageFile", StatusCode::kInvalidArgument, "line 1",
                  [] { return UploadBytes("this is not an off file\n\x01\x02\x03", "off"); }});
  rows.push_back({"TruncatedBinaryPly", StatusCode::kInvalidArgument,
                  "the data ends inside element 'vertex'", [] {
                    const std::string ply = BinaryPlyBytes();
                    // Keep the header and half of the vertex data.
                    const std::size_t header_end = ply.find("end_header\n") + 11;
                    return UploadBytes(ply.substr(0, header_end + (ply.size() - header_end) / 3),
                                       "ply");
                  }});
  rows.push_back(
      {"NanCoordinate", StatusCode::kInvalidArgument, "vertex 1 has a non-finite coordinate", [] {
         return Upload({{0, 0, 0}, {1, kNaN, 0}, {0, 1, 0}}, {{0, 1, 2}});
       }});
  rows.push_back(
      {"InfCoordinate", StatusCode::kInvalidArgument, "vertex 2 has a non-finite coordinate", [] {
         return Upload({{0, 0, 0}, {1, 0, 0}, {0, 1, -kInf}}, {{0, 1, 2}});
       }});
  rows.push_back({"IndexOutOfRange", StatusCode::kInvalidArgument,
                  "face 0 references vertex 7, but the mesh has 3 vertices", [] {
                    return Upload(kTriangle, {{0, 1, 7}});
                  }});
  // Indices are uint32 on the wire: a client's -1 arrives as 4294967295.
  rows.push_back(
      {"NegativeIndexRaw", StatusCode::kInvalidArgument, "face 0 references vertex 4294967295", [] {
         return Upload(kTriangle, {{0, 1, static_cast<VertexId>(-1)}});
       }});
  rows.push_back(
      {"NegativeIndexOffFile", StatusCode::kInvalidArgument, "line 6: face 0 references vertex -1",
       [] { return UploadBytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "off"); }});
  rows.push_back({"NegativeIndexObjBeforeFirstVertex", StatusCode::kInvalidArgument,
                  "reaches before the first vertex",
                  [] { return UploadBytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "obj"); }});
  rows.push_back(
      {"ZeroAreaFace", StatusCode::kInvalidArgument, "has zero area", [] {
         return Upload({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 1, 3}, {0, 1, 2}});
       }});
  rows.push_back({"FaceRepeatingAVertex", StatusCode::kInvalidArgument, "repeats a vertex", [] {
                    return Upload(kTriangle, {{0, 1, 1}});
                  }});
  rows.push_back(
      {"DuplicateFace", StatusCode::kInvalidArgument, "face 1 (2, 1, 0) duplicates face 0", [] {
         return Upload(kTriangle, {{0, 1, 2}, {2, 1, 0}});
       }});
  rows.push_back({"NonManifoldEdge", StatusCode::kInvalidArgument,
                  "edge (0, 1) is non-manifold: it is shared by 3 faces", [] {
                    return Upload({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}},
                                  {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}});
                  }});
  rows.push_back({"NonManifoldVertex", StatusCode::kInvalidArgument,
                  "vertex 0 is non-manifold: its 2 faces form more than one fan", [] {
                    // Two triangles touching only at vertex 0 (a bow tie).
                    return Upload({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}},
                                  {{0, 1, 2}, {0, 3, 4}});
                  }});
  // Not an error: the isolated vertex is counted, stays +inf, and cannot be a lone source.
  rows.push_back(
      {"IsolatedVertexIsAcceptedAndUnreached", StatusCode::kOk, "", [] {
         std::vector<Vec3> positions = kTriangle;
         positions.push_back({5, 5, 5});
         absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, {{0, 1, 2}});
         return UploadAndCheck(
             *mesh, [](const std::string& id, const PreparedMesh& local, const v1::MeshInfo& info) {
               EXPECT_EQ(info.num_isolated_vertices(), 1u);
               for (const RemoteDistanceResult& r :
                    ExpectBothMethodsMatchLocal(id, local, {SurfacePoint::AtVertex(0)})) {
                 EXPECT_EQ(r.distance[3], kInf);
                 EXPECT_EQ(r.unreached_count, 1u);
               }
               RemoteDistanceRequest alone;
               alone.mesh_id = id;
               alone.sources = {SurfacePoint::AtVertex(3)};
               const absl::Status status = table->client->ComputeDistance(alone).status();
               EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
               EXPECT_THAT(std::string(status.message()), HasSubstr("isolated vertex"));
             });
       }});
  // Not an error: the other component is unreachable, +inf, and counted.
  rows.push_back({"DisconnectedComponentsAreUnreachedNotWrong", StatusCode::kOk, "", [] {
                    const TriangleMesh mesh = TwoComponents(6);
                    return UploadAndCheck(mesh, [](const std::string& id, const PreparedMesh& local,
                                                   const v1::MeshInfo& info) {
                      EXPECT_EQ(info.num_components(), 2u);
                      const std::size_t half = local.mesh().num_vertices() / 2;
                      for (const RemoteDistanceResult& r :
                           ExpectBothMethodsMatchLocal(id, local, {SurfacePoint::AtVertex(3)})) {
                        EXPECT_EQ(r.unreached_count, half);
                        for (std::size_t v = 0; v < half; ++v)
                          EXPECT_TRUE(std::isfinite(r.distance[v]));
                        for (std::size_t v = half; v < 2 * half; ++v)
                          EXPECT_EQ(r.distance[v], kInf);
                      }
                      // One source on each: everything is reached.
                      for (const RemoteDistanceResult& r : ExpectBothMethodsMatchLocal(
                               id, local,
                               {SurfacePoint::AtVertex(3),
                                SurfacePoint::AtVertex(static_cast<VertexId>(half + 3))})) {
                        EXPECT_EQ(r.unreached_count, 0u);
                      }
                    });
                  }});
  // Not an error: a single triangle, every vertex on the boundary; distances are edge lengths.
  rows.push_back(
      {"SingleTriangleAllBoundary", StatusCode::kOk, "", [] {
         absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(kTriangle, {{0, 1, 2}});
         return UploadAndCheck(
             *mesh, [](const std::string& id, const PreparedMesh& local, const v1::MeshInfo& info) {
               EXPECT_EQ(info.boundary_loops_size(), 1);
               for (const RemoteDistanceResult& r :
                    ExpectBothMethodsMatchLocal(id, local, {SurfacePoint::AtVertex(1)})) {
                 EXPECT_EQ(r.distance[0], 1.0);
                 EXPECT_DOUBLE_EQ(r.distance[2], std::sqrt(2.0));
               }
             });
       }});
  // Not an error: a 20 x 1 strip, every vertex on the boundary; the strip is flat and convex,
  // so the distance is close to the straight line.
  rows.push_back(
      {"StripAllBoundary", StatusCode::kOk, "", [] {
         const TriangleMesh strip = analytic::MakeGrid(20, 1, 1.0);
         return UploadAndCheck(strip, [](const std::string& id, const PreparedMesh& local,
                                         const v1::MeshInfo& info) {
           EXPECT_EQ(info.boundary_loops_size(), 1);
           EXPECT_EQ(info.boundary_loops(0).num_vertices(), info.num_vertices());
           for (const RemoteDistanceResult& r :
                ExpectBothMethodsMatchLocal(id, local, {SurfacePoint::AtVertex(0)})) {
             EXPECT_EQ(r.unreached_count, 0u);
             for (VertexId v = 0; v < local.mesh().num_vertices(); ++v) {
               const double straight = Distance(local.mesh().position(0), local.mesh().position(v));
               EXPECT_GE(r.distance[v], straight - 1e-12) << v;
               EXPECT_LE(r.distance[v], 1.1 * straight + 1e-12) << v;
             }
           }
         });
       }});
  rows.push_back(
      {"AbortedUploadStoresNothing", StatusCode::kCancelled, "", [] {
         // The client cancels after sending the header and part of the arrays.
         std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
             grpc::CreateChannel(table->server->address(), grpc::InsecureChannelCredentials()));
         grpc::ClientContext context;
         v1::MeshInfo info;
         std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer =
             stub->UploadMesh(&context, &info);
         v1::MeshChunk chunk;
         chunk.mutable_header()->mutable_raw()->set_num_vertices(10'000);
         chunk.mutable_header()->mutable_raw()->set_num_faces(19'000);
         for (int i = 0; i < 3000; ++i) chunk.add_positions(0.001 * i);
         EXPECT_TRUE(writer->Write(chunk));
         chunk.Clear();
         for (int i = 0; i < 3000; ++i) chunk.add_positions(0.002 * i);
         EXPECT_TRUE(writer->Write(chunk));
         context.TryCancel();
         const grpc::Status status = writer->Finish();
         return RowOutcome{absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                                        status.error_message()),
                           ""};
       }});
  rows.push_back({"MeshOverTheVertexLimit", StatusCode::kResourceExhausted,
                  "the server accepts at most 20000", [] {
                    return RowOutcome{
                        table->client->UploadMesh(analytic::MakeGrid(150, 150, 1.0)).status(), ""};
                  }});

  // ---- queries on the base mesh ----
  rows.push_back({"SourceVertexOutOfRange", StatusCode::kInvalidArgument,
                  "vertex 100000 is out of range: the mesh has",
                  [] { return Query(table->Request({SurfacePoint::AtVertex(100000)})); }});
  rows.push_back(
      {"SourceFaceOutOfRange", StatusCode::kInvalidArgument, "face 4000000 is out of range", [] {
         return Query(table->Request({SurfacePoint::InFace(4'000'000, {1, 0, 0})}));
       }});
  rows.push_back({"BarycentricNotSummingToOne", StatusCode::kInvalidArgument, "not 1", [] {
                    return Query(table->Request({SurfacePoint::InFace(3, {0.5, 0.6, 0.1})}));
                  }});
  rows.push_back(
      {"BarycentricNegative", StatusCode::kInvalidArgument, "each must be in [0, 1]", [] {
         return Query(table->Request({SurfacePoint::InFace(3, {1.5, -0.5, 0})}));
       }});
  rows.push_back({"BarycentricNan", StatusCode::kInvalidArgument, "each must be in [0, 1]", [] {
                    return Query(table->Request({SurfacePoint::InFace(3, {kNaN, 0.5, 0.5})}));
                  }});
  rows.push_back({"ZeroSources", StatusCode::kInvalidArgument, "no sources given",
                  [] { return Query(table->Request({})); }});
  for (DistanceMethod method : {DistanceMethod::kOpenBoundary, DistanceMethod::kFastMarching}) {
    const std::string suffix = method == DistanceMethod::kFastMarching ? "Fmm" : "";
    for (const auto& [name, lambda] : std::vector<std::pair<std::string, double>>{
             {"LambdaNegative", -0.1}, {"LambdaAboveOne", 1.5}, {"LambdaNan", kNaN}}) {
      rows.push_back({name + suffix, StatusCode::kInvalidArgument, "lambda must lie in [0, 1]",
                      [lambda, method] {
                        RemoteDistanceRequest request = table->Request({SurfacePoint::AtVertex(0)});
                        request.lambda = lambda;
                        request.method = method;
                        return Query(request);
                      }});
    }
  }
  rows.push_back({"MaxDistanceNotPositive", StatusCode::kInvalidArgument,
                  "max_distance must be positive, got -1", [] {
                    RemoteDistanceRequest request = table->Request({SurfacePoint::AtVertex(0)});
                    request.max_distance = -1;
                    return Query(request);
                  }});
  rows.push_back({"UnknownMeshId", StatusCode::kNotFound, "no mesh with id", [] {
                    RemoteDistanceRequest request = table->Request({SurfacePoint::AtVertex(0)});
                    request.mesh_id = std::string(32, 'a');
                    return Query(request);
                  }});
  rows.push_back(
      {"RequestOverTheMessageLimit", StatusCode::kResourceExhausted,
       "Received message larger than max", [] {
         // 300K face-point sources: about 9 MB, over the server's 1 MiB limit.
         std::vector<SurfacePoint> sources(300'000, SurfacePoint::InFace(0, {0.25, 0.25, 0.5}));
         return Query(table->Request(std::move(sources)));
       }});
  // Not an error: a source on the boundary starts the wave like any other.
  rows.push_back({"SourceOnTheBoundary", StatusCode::kOk, "", [] {
                    const TriangleMesh& mesh = table->base->mesh();
                    VertexId on_boundary = 0;
                    while (!mesh.is_boundary_vertex(on_boundary)) ++on_boundary;
                    ExpectBothMethodsMatchLocal(table->base_id, *table->base,
                                                {SurfacePoint::AtVertex(on_boundary)});
                    // A vertex on a hole's rim (far from the outer square's edges).
                    VertexId on_hole = 0;
                    for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
                      const Vec3& p = mesh.position(v);
                      if (mesh.is_boundary_vertex(v) && p.x > 0.1 && p.x < 0.9 && p.y > 0.1 &&
                          p.y < 0.9) {
                        on_hole = v;
                        break;
                      }
                    }
                    EXPECT_NE(on_hole, 0u);
                    ExpectBothMethodsMatchLocal(table->base_id, *table->base,
                                                {SurfacePoint::AtVertex(on_hole)});
                    return RowOutcome{};
                  }});
  // Not an error: a repeated source changes nothing.
  rows.push_back(
      {"DuplicateSources", StatusCode::kOk, "", [] {
         const std::vector<RemoteDistanceResult> once = ExpectBothMethodsMatchLocal(
             table->base_id, *table->base, {SurfacePoint::AtVertex(77)});
         const std::vector<RemoteDistanceResult> thrice = ExpectBothMethodsMatchLocal(
             table->base_id, *table->base,
             {SurfacePoint::AtVertex(77), SurfacePoint::AtVertex(77), SurfacePoint::AtVertex(77)});
         EXPECT_EQ(once.size(), thrice.size());
         for (std::size_t i = 0; i < std::min(once.size(), thrice.size()); ++i) {
           EXPECT_TRUE(BitwiseEqual(once[i].distance, thrice[i].distance));
         }
         return RowOutcome{};
       }});
  // Not an error: ten thousand sources work and are all at distance 0.
  rows.push_back({"TenThousandSources", StatusCode::kOk, "", [] {
                    const std::size_t n = table->base->mesh().num_vertices();
                    std::vector<SurfacePoint> sources;
                    for (std::size_t i = 0; i < 10'000; ++i) {
                      sources.push_back(
                          SurfacePoint::AtVertex(static_cast<VertexId>(i * n / 10'000)));
                    }
                    EXPECT_EQ(std::set<std::size_t>({0, n / 10'000}).size(), 2u);  // distinct
                    ExpectBothMethodsMatchLocal(table->base_id, *table->base, sources);
                    return RowOutcome{};
                  }});
  return rows;
}

// --- the test ---------------------------------------------------------------------------------

class ServiceBadInputTest : public ::testing::TestWithParam<BadInputRow> {
 protected:
  static void SetUpTestSuite() {
    table = new TableServer;
    ServerOptions options;
    options.service.limits.max_mesh_vertices = kMaxMeshVertices;
    options.max_receive_message_bytes = kMaxReceiveMessageBytes;
    table->server = StartTestServer(options);
    ASSERT_NE(table->server, nullptr);
    table->client = ConnectTo(*table->server);
    table->base = PreparedMesh::Create(MakeHoledGrid(120));  // ~14K vertices, two holes
    absl::StatusOr<v1::MeshInfo> info = table->client->UploadMesh(table->base->mesh());
    ASSERT_TRUE(info.ok()) << info.status();
    table->base_id = info->mesh_id();
  }
  static void TearDownTestSuite() {
    delete table;
    table = nullptr;
  }

  struct Snapshot {
    std::set<std::string> mesh_ids;
    std::uint64_t cache_bytes_used = 0;
    std::size_t reference_entries = 0;
  };
  static Snapshot Take() {
    Snapshot snapshot;
    absl::StatusOr<v1::ListMeshesResponse> list = table->client->ListMeshes();
    EXPECT_TRUE(list.ok()) << list.status();
    if (list.ok()) {
      for (const v1::MeshInfo& info : list->meshes()) snapshot.mesh_ids.insert(info.mesh_id());
      snapshot.cache_bytes_used = list->cache_bytes_used();
    }
    snapshot.reference_entries = table->server->stats().reference_cache.entries;
    return snapshot;
  }
  static void WaitForIdleWorkers() {
    for (int i = 0; i < 5000 && table->server->tasks_in_flight() != 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_EQ(table->server->tasks_in_flight(), 0u);
  }
};

TEST_P(ServiceBadInputTest, StatusMessageAndAHealthyServerAfterwards) {
  ASSERT_NE(table, nullptr);
  ASSERT_NE(table->server, nullptr);
  const BadInputRow& row = GetParam();
  const Snapshot before = Take();

  const RowOutcome outcome = row.send();
  std::printf("%s: %s\n", row.name.c_str(), outcome.status.ToString().c_str());
  EXPECT_EQ(outcome.status.code(), row.code) << outcome.status;
  EXPECT_THAT(std::string(outcome.status.message()), HasSubstr(row.message));

  // The server is healthy and holds exactly what it held, plus the legal upload if any.
  WaitForIdleWorkers();
  absl::StatusOr<client::ServingStatus> health = table->client->CheckHealth();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, client::ServingStatus::kServing);
  Snapshot after = Take();
  if (!outcome.stored_mesh_id.empty()) {
    EXPECT_EQ(after.mesh_ids.size(), before.mesh_ids.size() + 1);
    EXPECT_TRUE(after.mesh_ids.contains(outcome.stored_mesh_id));
    ASSERT_TRUE(table->client->DeleteMesh(outcome.stored_mesh_id).ok());
    after = Take();
  }
  EXPECT_EQ(after.mesh_ids, before.mesh_ids);
  EXPECT_EQ(after.cache_bytes_used, before.cache_bytes_used);
  if (row.code != absl::StatusCode::kOk) {
    EXPECT_EQ(after.reference_entries, before.reference_entries) << "a failed row cached a field";
  }

  // A good query still gives the local answer.
  RemoteDistanceRequest good =
      table->Request({SurfacePoint::AtVertex(5), SurfacePoint::InFace(100, {0.2, 0.3, 0.5})});
  good.method = DistanceMethod::kOpenBoundary;
  good.lambda = 0.3;
  absl::StatusOr<RemoteDistanceResult> result = table->client->ComputeDistance(good);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(BitwiseEqual(result->distance, LocalCompute(*table->base, good).distance));
}

INSTANTIATE_TEST_SUITE_P(Table, ServiceBadInputTest, ::testing::ValuesIn(Rows()),
                         [](const ::testing::TestParamInfo<BadInputRow>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace geodesic::service
