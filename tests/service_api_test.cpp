// The service end to end on a real server (127.0.0.1, ephemeral port): uploads, mesh info,
// remote results equal to local ones bit for bit, the reference cache, batches, health and
// reflection.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "client/geodesic_client.h"
#include "common/mesh_info.h"
#include "core/filled_domain.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "grpcpp/generic/generic_stub.h"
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

class ServiceApiTest : public ServerAndClientTest {
 protected:
  void SetUpMeshes() override {
    local_ = PreparedMesh::Create(MakeHoledGrid(40));
    absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(local_->mesh(), "holed grid");
    ASSERT_TRUE(info.ok()) << info.status();
    mesh_id_ = info->mesh_id();
  }

  RemoteDistanceRequest Request(DistanceMethod method, std::vector<SurfacePoint> sources) const {
    RemoteDistanceRequest request;
    request.mesh_id = mesh_id_;
    request.method = method;
    request.sources = std::move(sources);
    return request;
  }

  std::shared_ptr<const PreparedMesh> local_;
  std::string mesh_id_;
};

TEST_F(ServiceApiTest, UploadReportsTheBoundaryAnalysisAndAContentId) {
  absl::StatusOr<v1::MeshInfo> info = client_->GetMeshInfo(mesh_id_);
  ASSERT_TRUE(info.ok()) << info.status();
  const MeshAnalysis& analysis = local_->analysis();
  EXPECT_EQ(info->mesh_id(), mesh_id_);
  EXPECT_EQ(info->mesh_id().size(), 32u);
  EXPECT_EQ(info->name(), "holed grid");
  EXPECT_EQ(info->num_vertices(), analysis.num_vertices);
  EXPECT_EQ(info->num_faces(), analysis.num_faces);
  EXPECT_EQ(info->num_edges(), analysis.num_edges);
  EXPECT_EQ(info->num_components(), 1u);
  EXPECT_FALSE(info->watertight());
  EXPECT_EQ(info->num_boundary_loops(), 3u);
  ASSERT_EQ(info->boundary_loops_size(), 3);                    // the square's rim and two holes
  EXPECT_NEAR(info->boundary_loops(0).perimeter(), 4.0, 1e-9);  // longest first: the rim
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(info->boundary_loops(i).perimeter(), analysis.boundary_loops[i].perimeter);
  }
  EXPECT_EQ(info->genus(), analysis.genus);
  EXPECT_EQ(info->euler_characteristic(), analysis.euler_characteristic);
  EXPECT_EQ(info->bounding_box_max().x(), 1.0);
  // At least the arrays themselves; the server's copy may differ from local_ in vector capacity.
  EXPECT_GT(info->memory_bytes(),
            analysis.num_vertices * sizeof(Vec3) + analysis.num_faces * sizeof(Triangle));
  EXPECT_FALSE(info->already_stored());
}

// A triangle soup has a loop per face: its info lists the longest kMaxListedLoops, longest
// first, and counts them all, so an info (held in the store's catalogue for as long as the mesh
// is stored, and in every listing) stays small whatever the mesh.
TEST_F(ServiceApiTest, AnInfoListsTheLongestLoopsAndCountsThemAll) {
  constexpr int kTriangles = 1500;
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  for (int i = 0; i < kTriangles; ++i) {
    const double size = 1.0 + 0.001 * ((i * 7919) % kTriangles);  // distinct perimeters, shuffled
    const double x = 3.0 * i;
    const VertexId first = static_cast<VertexId>(positions.size());
    positions.push_back({x, 0, 0});
    positions.push_back({x + size, 0, 0});
    positions.push_back({x, size, 0});
    triangles.push_back({first, first + 1, first + 2});
  }
  absl::StatusOr<TriangleMesh> soup = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(soup.ok()) << soup.status();
  absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(*soup);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->num_boundary_loops(), static_cast<std::uint64_t>(kTriangles));
  ASSERT_EQ(info->boundary_loops_size(), static_cast<int>(MeshInfo::kMaxListedLoops));
  const double longest = (2 + std::sqrt(2.0)) * (1.0 + 0.001 * (kTriangles - 1));
  EXPECT_NEAR(info->boundary_loops(0).perimeter(), longest, 1e-9);
  for (int i = 1; i < info->boundary_loops_size(); ++i) {
    EXPECT_GE(info->boundary_loops(i - 1).perimeter(), info->boundary_loops(i).perimeter());
  }
  // The shortest listed loop is the kMaxListedLoops-th longest: the others are shorter.
  const double shortest_listed =
      (2 + std::sqrt(2.0)) * (1.0 + 0.001 * (kTriangles - MeshInfo::kMaxListedLoops));
  EXPECT_NEAR(info->boundary_loops(info->boundary_loops_size() - 1).perimeter(), shortest_listed,
              1e-9);
  absl::StatusOr<v1::MeshInfo> again = client_->GetMeshInfo(info->mesh_id());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->num_boundary_loops(), static_cast<std::uint64_t>(kTriangles));
  EXPECT_EQ(again->boundary_loops_size(), info->boundary_loops_size());
}

TEST_F(ServiceApiTest, UploadingTheSameMeshTwiceStoresItOnce) {
  const std::size_t bytes_before = server_->stats().mesh_cache_bytes;
  absl::StatusOr<v1::MeshInfo> again = client_->UploadMesh(local_->mesh(), "another name");
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->mesh_id(), mesh_id_);
  EXPECT_TRUE(again->already_stored());
  EXPECT_EQ(again->name(), "holed grid");  // the first upload's name is kept
  EXPECT_EQ(server_->stats().mesh_cache_bytes, bytes_before);

  absl::StatusOr<v1::ListMeshesResponse> list = client_->ListMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->meshes_size(), 1);
  EXPECT_EQ(list->meshes(0).mesh_id(), mesh_id_);
  EXPECT_EQ(list->cache_bytes_used(), bytes_before);

  // A different mesh gets a different id.
  absl::StatusOr<v1::MeshInfo> other = client_->UploadMesh(MakeHoledGrid(41));
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_NE(other->mesh_id(), mesh_id_);
  EXPECT_FALSE(other->already_stored());
  EXPECT_EQ(client_->ListMeshes()->meshes_size(), 2);
}

TEST_F(ServiceApiTest, FileUploadGetsTheIdOfTheSameArrays) {
  const std::string path = std::string(GEODESIC_DATA_DIR) + "/bunny.obj";
  absl::StatusOr<TriangleMesh> loaded = LoadMesh(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  absl::StatusOr<v1::MeshInfo> from_file = client_->UploadMeshFile(path, "bunny");
  ASSERT_TRUE(from_file.ok()) << from_file.status();
  EXPECT_EQ(from_file->num_vertices(), loaded->num_vertices());
  absl::StatusOr<v1::MeshInfo> from_arrays = client_->UploadMesh(*loaded);
  ASSERT_TRUE(from_arrays.ok()) << from_arrays.status();
  EXPECT_EQ(from_arrays->mesh_id(), from_file->mesh_id());
  EXPECT_TRUE(from_arrays->already_stored());
}

TEST_F(ServiceApiTest, GeometryComesBackExactly) {
  absl::StatusOr<TriangleMesh> mesh = client_->GetMeshGeometry(mesh_id_);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->num_vertices(), local_->mesh().num_vertices());
  ASSERT_EQ(mesh->num_faces(), local_->mesh().num_faces());
  for (std::size_t v = 0; v < mesh->num_vertices(); ++v) {
    ASSERT_EQ(mesh->positions()[v], local_->mesh().positions()[v]) << "vertex " << v;
  }
  for (std::size_t f = 0; f < mesh->num_faces(); ++f) {
    ASSERT_EQ(mesh->triangles()[f], local_->mesh().triangles()[f]) << "face " << f;
  }
}

// The filled mesh the service returns is the local FilledDomain of the same mesh, array for
// array: the mesh's vertices and faces first, then the fills', its holes closed (the grid's
// outer border stays open).
TEST_F(ServiceApiTest, TheFilledMeshIsTheLocalFillExactly) {
  absl::StatusOr<TriangleMesh> filled =
      client_->GetMeshGeometry(mesh_id_, {}, MeshGeometry::kFilled);
  ASSERT_TRUE(filled.ok()) << filled.status();
  absl::StatusOr<std::unique_ptr<const FilledDomain>> local =
      FilledDomain::Build(local_->fast_marching(), local_->analysis(), FilledDomainOptions{});
  ASSERT_TRUE(local.ok()) << local.status();
  absl::StatusOr<TriangleMesh> assembled = (*local)->FilledMesh();
  ASSERT_TRUE(assembled.ok()) << assembled.status();
  const TriangleMesh& expected = *assembled;
  ASSERT_GT(expected.num_vertices(), local_->mesh().num_vertices());
  ASSERT_EQ(filled->num_vertices(), expected.num_vertices());
  ASSERT_EQ(filled->num_faces(), expected.num_faces());
  EXPECT_EQ(AnalyzeMesh(*filled).boundary_loops.size(), 1u);
  EXPECT_GT(local_->analysis().boundary_loops.size(), 1u);
  for (std::size_t v = 0; v < filled->num_vertices(); ++v) {
    ASSERT_EQ(filled->positions()[v], expected.positions()[v]) << "vertex " << v;
  }
  for (std::size_t f = 0; f < filled->num_faces(); ++f) {
    ASSERT_EQ(filled->triangles()[f], expected.triangles()[f]) << "face " << f;
  }
  // The fills are the ones open-boundary queries march across: built once, by this call.
  absl::StatusOr<TriangleMesh> again =
      client_->GetMeshGeometry(mesh_id_, {}, MeshGeometry::kFilled);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->num_vertices(), filled->num_vertices());
  // Without the flag, the mesh as uploaded.
  absl::StatusOr<TriangleMesh> plain = client_->GetMeshGeometry(mesh_id_);
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_EQ(plain->num_vertices(), local_->mesh().num_vertices());
}

TEST_F(ServiceApiTest, RemoteFastMarchingEqualsLocal) {
  RemoteDistanceRequest request =
      Request(DistanceMethod::kFastMarching, {SurfacePoint::AtVertex(0)});
  request.return_shadow = true;
  request.values_per_chunk = 100;  // many chunks
  absl::StatusOr<RemoteDistanceResult> remote = client_->ComputeDistance(request);
  ASSERT_TRUE(remote.ok()) << remote.status();
  const DistanceResult local = LocalCompute(*local_, request);
  EXPECT_TRUE(BitwiseEqual(remote->distance, local.distance));
  EXPECT_EQ(remote->method, DistanceMethod::kFastMarching);
  EXPECT_EQ(remote->unreached_count, local.unreached_count);
  // FMM's mask is the reference field's boundary shadow, as the local CLI reports it.
  absl::StatusOr<DistanceField> reference =
      local_->fast_marching().Compute(request.sources, FastMarchingOptions{});
  ASSERT_TRUE(reference.ok());
  EXPECT_EQ(remote->shadow, reference->boundary_shadow);
  EXPECT_GT(remote->shadow_count, 0u);  // the holes cast a shadow
  EXPECT_FALSE(remote->reference_cache_hit);
  EXPECT_GE(remote->compute_ms, 0.0);
}

TEST_F(ServiceApiTest, RemoteOpenBoundaryEqualsLocal) {
  RemoteDistanceRequest request =
      Request(DistanceMethod::kOpenBoundary,
              {SurfacePoint::AtVertex(5), SurfacePoint::InFace(700, {0.2, 0.3, 0.5})});
  request.lambda = 0.25;
  request.return_shadow = true;
  absl::StatusOr<RemoteDistanceResult> remote = client_->ComputeDistance(request);
  ASSERT_TRUE(remote.ok()) << remote.status();
  const DistanceResult local = LocalCompute(*local_, request);
  EXPECT_TRUE(BitwiseEqual(remote->distance, local.distance));
  EXPECT_EQ(remote->shadow, local.shadow);
  EXPECT_EQ(remote->shadow_count, local.shadow_count);
  EXPECT_EQ(remote->corrected_count, local.corrected_count);
  EXPECT_GT(remote->corrected_count, 0u);  // the holes make open-boundary differ from FMM
  EXPECT_TRUE(remote->shadow.size() == local_->mesh().num_vertices());

  // Without return_shadow the mask is not sent, but its size is still reported.
  request.return_shadow = false;
  absl::StatusOr<RemoteDistanceResult> no_mask = client_->ComputeDistance(request);
  ASSERT_TRUE(no_mask.ok()) << no_mask.status();
  EXPECT_TRUE(no_mask->shadow.empty());
  EXPECT_EQ(no_mask->shadow_count, local.shadow_count);
  EXPECT_TRUE(BitwiseEqual(no_mask->distance, local.distance));
}

TEST_F(ServiceApiTest, MaxDistanceLeavesFarVerticesUnreached) {
  RemoteDistanceRequest request =
      Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(0)});
  request.max_distance = 0.3;
  absl::StatusOr<RemoteDistanceResult> remote = client_->ComputeDistance(request);
  ASSERT_TRUE(remote.ok()) << remote.status();
  const DistanceResult local = LocalCompute(*local_, request);
  EXPECT_TRUE(BitwiseEqual(remote->distance, local.distance));
  EXPECT_GT(remote->unreached_count, 0u);
  EXPECT_EQ(remote->unreached_count, local.unreached_count);
  EXPECT_TRUE(std::isinf(remote->distance.back()));
}

TEST_F(ServiceApiTest, ReferenceCacheIsHitOnALambdaChangeAndAMethodSwitch) {
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(12),
                                             SurfacePoint::AtVertex(900)};
  RemoteDistanceRequest request = Request(DistanceMethod::kOpenBoundary, sources);
  request.lambda = 0.5;
  absl::StatusOr<RemoteDistanceResult> first = client_->ComputeDistance(request);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->reference_cache_hit);

  request.lambda = 0.9;
  absl::StatusOr<RemoteDistanceResult> second = client_->ComputeDistance(request);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_TRUE(second->reference_cache_hit);
  EXPECT_TRUE(BitwiseEqual(second->distance, LocalCompute(*local_, request).distance));

  // The same sources in another order, repeated: the same set.
  request.sources = {sources[1], sources[0], sources[1]};
  absl::StatusOr<RemoteDistanceResult> reordered = client_->ComputeDistance(request);
  ASSERT_TRUE(reordered.ok()) << reordered.status();
  EXPECT_TRUE(reordered->reference_cache_hit);
  EXPECT_TRUE(BitwiseEqual(reordered->distance, second->distance));
  // Sharing the field across orders is sound because the solver's answer does not depend on
  // the order of the sources: the local computation in this order gives the same values.
  EXPECT_TRUE(BitwiseEqual(reordered->distance, LocalCompute(*local_, request).distance));

  request.method = DistanceMethod::kFastMarching;
  absl::StatusOr<RemoteDistanceResult> fmm = client_->ComputeDistance(request);
  ASSERT_TRUE(fmm.ok()) << fmm.status();
  EXPECT_TRUE(fmm->reference_cache_hit);
  EXPECT_TRUE(BitwiseEqual(fmm->distance, LocalCompute(*local_, request).distance));

  // Another distance limit is another reference field.
  request.max_distance = 0.5;
  absl::StatusOr<RemoteDistanceResult> limited = client_->ComputeDistance(request);
  ASSERT_TRUE(limited.ok()) << limited.status();
  EXPECT_FALSE(limited->reference_cache_hit);

  const ReferenceCacheStats stats = server_->stats().reference_cache;
  EXPECT_EQ(stats.hits, 3u);
  EXPECT_EQ(stats.misses, 2u);
  EXPECT_EQ(stats.entries, 2u);
}

TEST_F(ServiceApiTest, DeletingAMeshDropsItAndItsReferenceFields) {
  ASSERT_TRUE(
      client_->ComputeDistance(Request(DistanceMethod::kFastMarching, {SurfacePoint::AtVertex(1)}))
          .ok());
  EXPECT_EQ(server_->stats().reference_cache.entries, 1u);
  const std::uint64_t stored_bytes = client_->GetMeshInfo(mesh_id_)->memory_bytes();
  absl::StatusOr<std::uint64_t> freed = client_->DeleteMesh(mesh_id_);
  ASSERT_TRUE(freed.ok()) << freed.status();
  EXPECT_EQ(*freed, stored_bytes);
  EXPECT_EQ(server_->stats().reference_cache.entries, 0u);
  EXPECT_EQ(server_->stats().mesh_cache_bytes, 0u);
  EXPECT_EQ(client_->GetMeshInfo(mesh_id_).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->ListMeshes()->meshes_size(), 0);
}

TEST_F(ServiceApiTest, BatchResultsMatchSingleRequestsAndCarryTheirOwnErrors) {
  std::vector<RemoteDistanceRequest> batch;
  batch.push_back(Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(3)}));
  batch.push_back(Request(DistanceMethod::kFastMarching, {SurfacePoint::AtVertex(400)}));
  batch.push_back(Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(1u << 30)}));
  batch.push_back(Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(3)}));
  batch[3].lambda = 0.1;
  batch[3].values_per_chunk = 77;
  batch.push_back(Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(3)}));
  batch[4].mesh_id = std::string(32, '0');  // unknown mesh

  absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> results =
      client_->BatchCompute(batch);
  ASSERT_TRUE(results.ok()) << results.status();
  ASSERT_EQ(results->size(), batch.size());
  for (std::size_t i : {0u, 1u, 3u}) {
    ASSERT_TRUE((*results)[i].ok()) << i << ": " << (*results)[i].status();
    EXPECT_TRUE(BitwiseEqual((*results)[i]->distance, LocalCompute(*local_, batch[i]).distance))
        << "request " << i;
  }
  EXPECT_EQ((*results)[2].status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE((*results)[2].status().message().find("out of range"), std::string::npos)
      << (*results)[2].status();
  EXPECT_EQ((*results)[4].status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ServiceApiTest, HealthReportsServing) {
  absl::StatusOr<client::ServingStatus> overall = client_->CheckHealth();
  ASSERT_TRUE(overall.ok()) << overall.status();
  EXPECT_EQ(*overall, client::ServingStatus::kServing);
  absl::StatusOr<client::ServingStatus> service =
      client_->CheckHealth("geodesic.v1.GeodesicService");
  ASSERT_TRUE(service.ok()) << service.status();
  EXPECT_EQ(*service, client::ServingStatus::kServing);
  EXPECT_EQ(client_->CheckHealth("no.such.Service").status().code(), absl::StatusCode::kNotFound);
}

// Server reflection, asked through a generic stub with a hand-encoded request so the test does
// not link a second copy of the reflection protos: ServerReflectionRequest{list_services: ""}.
TEST_F(ServiceApiTest, ReflectionListsTheService) {
  std::shared_ptr<grpc::Channel> channel =
      grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue queue;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  const auto wait = [&](void* expected_tag) {
    void* tag = nullptr;
    bool ok = false;
    EXPECT_TRUE(queue.Next(&tag, &ok));
    EXPECT_EQ(tag, expected_tag);
    return ok;
  };
  int tags[5];
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &queue);
  call->StartCall(&tags[0]);
  ASSERT_TRUE(wait(&tags[0]));
  const std::string request("\x3a\x00", 2);  // field 7 (list_services), empty string
  grpc::Slice slice(request);
  grpc::ByteBuffer send(&slice, 1);
  call->Write(send, &tags[1]);
  ASSERT_TRUE(wait(&tags[1]));
  grpc::ByteBuffer received;
  call->Read(&received, &tags[2]);
  ASSERT_TRUE(wait(&tags[2]));
  call->WritesDone(&tags[3]);
  wait(&tags[3]);
  grpc::Status status;
  call->Finish(&status, &tags[4]);
  wait(&tags[4]);
  EXPECT_TRUE(status.ok()) << status.error_message();

  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(received.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  EXPECT_NE(bytes.find("geodesic.v1.GeodesicService"), std::string::npos);
  EXPECT_NE(bytes.find("grpc.health.v1.Health"), std::string::npos);
  queue.Shutdown();
  void* tag;
  bool ok;
  while (queue.Next(&tag, &ok)) {
  }
}

TEST_F(ServiceApiTest, LogsOneStructuredLinePerRequest) {
  std::ostringstream log;
  ServerOptions options;
  options.log = &log;
  std::unique_ptr<GeodesicServer> server = StartTestServer(options);
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = ConnectTo(*server);
  ASSERT_TRUE(client->UploadMesh(local_->mesh()).ok());
  RemoteDistanceRequest request =
      Request(DistanceMethod::kOpenBoundary, {SurfacePoint::AtVertex(7)});
  ASSERT_TRUE(client->ComputeDistance(request).ok());
  request.lambda = 2;
  ASSERT_FALSE(client->ComputeDistance(request).ok());
  server->Shutdown();  // every OnDone (which writes the line) has run

  // A server writes the line when the call is done on its side, which may be after the client
  // has its answer: find the lines by content, not position.
  std::vector<std::string> lines;
  std::istringstream in(log.str());
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u) << log.str();
  const auto find_line = [&](const std::string& a, const std::string& b) -> std::string {
    for (const std::string& line : lines) {
      if (line.find(a) != std::string::npos && line.find(b) != std::string::npos) return line;
    }
    return "";
  };
  const std::string upload = find_line("rpc=UploadMesh", "status=OK");
  EXPECT_NE(upload.find("mesh=" + mesh_id_), std::string::npos) << log.str();
  const std::string ok = find_line("rpc=ComputeDistance", "status=OK");
  for (const std::string& field :
       std::vector<std::string>{"ts=20", "mesh=" + mesh_id_, "peer=", "sources=1",
                                "method=open_boundary", "cache_hit=false", "compute_ms=", " ms="}) {
    EXPECT_NE(ok.find(field), std::string::npos) << field << " in " << log.str();
  }
  const std::string failed = find_line("rpc=ComputeDistance", "status=INVALID_ARGUMENT");
  EXPECT_NE(failed.find("msg=\"lambda must lie in [0, 1], got 2\""), std::string::npos)
      << log.str();
}

}  // namespace
}  // namespace geodesic::service
