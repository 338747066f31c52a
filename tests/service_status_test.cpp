// Every status code the service promises, each produced by a real request, with the message
// naming the offender. Nothing partial is stored after a failed upload. Bad meshes, sources and
// parameters are in the bad-input table (service_bad_input_test.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/geodesic_client.h"
#include "core/prepared_mesh.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using client::GeodesicClient;
using client::RemoteDistanceRequest;
using test_support::ConnectTo;
using test_support::MakeHoledGrid;
using test_support::StartTestServer;
using ::testing::HasSubstr;

class ServiceStatusTest : public ::testing::Test {
 protected:
  void SetUp() override { Start(ServerOptions{}); }

  void Start(ServerOptions options) {
    client_.reset();
    server_.reset();
    server_ = StartTestServer(options);
    ASSERT_NE(server_, nullptr);
    client_ = ConnectTo(*server_);
    mesh_ = MakeHoledGrid(20);
    absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(mesh_);
    ASSERT_TRUE(info.ok()) << info.status();
    mesh_id_ = info->mesh_id();
  }

  RemoteDistanceRequest Request(std::vector<SurfacePoint> sources) const {
    RemoteDistanceRequest request;
    request.mesh_id = mesh_id_;
    request.sources = std::move(sources);
    return request;
  }

  absl::Status Compute(const RemoteDistanceRequest& request) {
    return client_->ComputeDistance(request).status();
  }

  std::size_t StoredMeshes() { return client_->ListMeshes()->meshes_size(); }

  std::unique_ptr<GeodesicServer> server_;
  std::unique_ptr<GeodesicClient> client_;
  TriangleMesh mesh_ = analytic::MakeGrid(1, 1, 1.0);
  std::string mesh_id_;
};

// ------------------------------------------------------------------------- INVALID_ARGUMENT --

// Bad lambdas, sources, max_distance and meshes are rows of the bad-input table
// (service_bad_input_test.cpp), which also checks the server's state after each.

TEST_F(ServiceStatusTest, MalformedMeshIdsAreInvalid) {
  EXPECT_EQ(client_->GetMeshInfo("").status().code(), absl::StatusCode::kInvalidArgument);
  const absl::Status status = client_->GetMeshInfo("not-an-id").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("not-an-id"));
}

TEST_F(ServiceStatusTest, UploadStreamsThatBreakTheProtocolAreInvalid) {
  grpc::ClientContext context;
  v1::MeshInfo info;
  std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
      grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  {
    // No header.
    std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer = stub->UploadMesh(&context, &info);
    v1::MeshChunk chunk;
    chunk.add_positions(1.0);
    writer->Write(chunk);
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(status.error_message(), HasSubstr("header"));
  }
  {
    // Fewer vertices than declared.
    grpc::ClientContext context2;
    std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer = stub->UploadMesh(&context2, &info);
    v1::MeshChunk chunk;
    chunk.mutable_header()->mutable_raw()->set_num_vertices(3);
    chunk.mutable_header()->mutable_raw()->set_num_faces(1);
    for (double c : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0}) chunk.add_positions(c);
    for (std::uint32_t i : {0u, 1u, 2u}) chunk.add_triangles(i);
    writer->Write(chunk);
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(status.error_message(), HasSubstr("declared 3 vertices"));
  }
  EXPECT_EQ(StoredMeshes(), 1u);
}

// -------------------------------------------------------------------------------- NOT_FOUND --

TEST_F(ServiceStatusTest, UnknownMeshIdsAreNotFound) {
  const std::string unknown(32, 'a');
  const absl::Status info = client_->GetMeshInfo(unknown).status();
  EXPECT_EQ(info.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(info.message()), HasSubstr(unknown));
  EXPECT_EQ(client_->DeleteMesh(unknown).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetMeshGeometry(unknown).status().code(), absl::StatusCode::kNotFound);
  RemoteDistanceRequest request = Request({SurfacePoint::AtVertex(0)});
  request.mesh_id = unknown;
  EXPECT_EQ(Compute(request).code(), absl::StatusCode::kNotFound);

  ASSERT_TRUE(client_->DeleteMesh(mesh_id_).ok());
  EXPECT_EQ(Compute(Request({SurfacePoint::AtVertex(0)})).code(), absl::StatusCode::kNotFound);
}

// ----------------------------------------------------------------------- RESOURCE_EXHAUSTED --

TEST_F(ServiceStatusTest, RequestsOverTheLimitsAreResourceExhausted) {
  ServerOptions options;
  options.service.limits.max_mesh_vertices = 1000;
  options.service.limits.max_sources = 4;
  options.service.limits.max_batch_requests = 2;
  Start(options);  // the 21 x 21 grid fits

  const absl::Status too_big = client_->UploadMesh(MakeHoledGrid(40)).status();
  EXPECT_EQ(too_big.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(too_big.message()), HasSubstr("at most 1000"));

  std::vector<SurfacePoint> sources;
  for (VertexId v = 0; v < 5; ++v) sources.push_back(SurfacePoint::AtVertex(v));
  EXPECT_EQ(Compute(Request(sources)).code(), absl::StatusCode::kResourceExhausted);

  const std::vector<RemoteDistanceRequest> batch(3, Request({SurfacePoint::AtVertex(0)}));
  EXPECT_EQ(client_->BatchCompute(batch).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(client_->BatchCompute({}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(StoredMeshes(), 1u);
}

TEST_F(ServiceStatusTest, AMeshLargerThanTheCacheIsResourceExhaustedAndOthersAreEvicted) {
  // Sizes as a server accounts them: the fixture's mesh and the two grids used below.
  const TriangleMesh grid_a = analytic::MakeGrid(20, 20, 1.0);
  const TriangleMesh grid_b = analytic::MakeGrid(20, 20, 2.0);
  const std::size_t fixture_bytes = client_->GetMeshInfo(mesh_id_)->memory_bytes();
  const std::size_t a_bytes = client_->UploadMesh(grid_a)->memory_bytes();
  const std::size_t b_bytes = client_->UploadMesh(grid_b)->memory_bytes();
  ServerOptions options;
  // The fixture's mesh and either grid fit; all three do not.
  options.service.cache_bytes =
      fixture_bytes + std::max(a_bytes, b_bytes) + std::min(a_bytes, b_bytes) / 2;
  Start(options);

  const absl::Status status = client_->UploadMesh(MakeHoledGrid(60)).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(status.message()), HasSubstr("--cache-bytes"));
  EXPECT_EQ(StoredMeshes(), 1u);

  // Room for one grid next to the fixture's mesh: the second grid evicts the least recently
  // used mesh, which is the first grid once the fixture's mesh has been used again.
  absl::StatusOr<v1::MeshInfo> first = client_->UploadMesh(grid_a);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_TRUE(client_->GetMeshInfo(mesh_id_).ok());
  absl::StatusOr<v1::MeshInfo> second = client_->UploadMesh(grid_b);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(client_->GetMeshInfo(first->mesh_id()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(client_->GetMeshInfo(mesh_id_).ok());
  EXPECT_TRUE(client_->GetMeshInfo(second->mesh_id()).ok());
  EXPECT_LE(server_->stats().mesh_cache_bytes, options.service.cache_bytes);
}

// ---------------------------------------------------------------------- FAILED_PRECONDITION --

TEST_F(ServiceStatusTest, SourcesOnlyOnIsolatedVerticesAreAFailedPrecondition) {
  // A triangle plus a vertex no face uses.
  const std::vector<Vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  absl::StatusOr<v1::MeshInfo> info =
      client_->UploadMesh(positions, std::vector<Triangle>{{0, 1, 2}});
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->num_isolated_vertices(), 1u);
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  request.sources = {SurfacePoint::AtVertex(3)};
  for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
    request.method = method;
    const absl::Status status = Compute(request);
    EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr("vertex 3"));
  }
  // With one source on a face the query is fine, and the isolated vertex stays unreached.
  request.sources.push_back(SurfacePoint::AtVertex(0));
  absl::StatusOr<client::RemoteDistanceResult> result = client_->ComputeDistance(request);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->distance[0], 0.0);
}

// ------------------------------------------------------------ CANCELLED / DEADLINE_EXCEEDED --
// (the promptness of the stop is measured on a large mesh in service_scale_test.cpp)

TEST_F(ServiceStatusTest, CancelledAndDeadlineExceededCallsReportTheirCode) {
  ServerOptions options;
  options.workers = 1;
  Start(options);
  absl::StatusOr<v1::MeshInfo> big = client_->UploadMesh(analytic::MakeGrid(400, 400, 1.0));
  ASSERT_TRUE(big.ok()) << big.status();
  RemoteDistanceRequest request;
  request.mesh_id = big->mesh_id();
  request.sources = {SurfacePoint::AtVertex(0)};

  client::CallOptions short_deadline;
  short_deadline.timeout = absl::Milliseconds(5);
  EXPECT_EQ(client_->ComputeDistance(request, short_deadline).status().code(),
            absl::StatusCode::kDeadlineExceeded);

  // Let the stopped computation above leave the worker first.
  while (server_->tasks_in_flight() != 0) std::this_thread::yield();
  client::CallCanceller canceller;
  client::CallOptions cancellable;
  cancellable.canceller = &canceller;
  std::thread cancel_soon([&] {
    // Cancel once the computation is running on the worker.
    while (server_->tasks_in_flight() == 0) std::this_thread::yield();
    canceller.Cancel();
  });
  request.sources = {SurfacePoint::AtVertex(1)};  // not in the reference cache
  const absl::Status cancelled = client_->ComputeDistance(request, cancellable).status();
  cancel_soon.join();
  EXPECT_EQ(cancelled.code(), absl::StatusCode::kCancelled) << cancelled;
}

}  // namespace
}  // namespace geodesic::service
