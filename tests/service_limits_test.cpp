// The request limits (--max-vertices, --max-faces, --max-sources, --max-concurrent-uploads,
// --max-message-bytes, --max-list-response-bytes): a request over one fails with RESOURCE_EXHAUSTED
// naming the limit, and the server goes on serving (health SERVING, the next request within the
// limits succeeds).
#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/geodesic_client.h"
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
using test_support::StartTestServer;
using ::testing::HasSubstr;

class ServiceLimitsTest : public ::testing::Test {
 protected:
  void Start(const ServerOptions& options) {
    server_ = StartTestServer(options);
    ASSERT_NE(server_, nullptr);
    client_ = ConnectTo(*server_);
  }

  // The server still serves: health is SERVING and a small upload and query succeed.
  void ExpectStillServing() {
    EXPECT_EQ(client_->CheckHealth().value_or(client::ServingStatus::kUnknown),
              client::ServingStatus::kServing);
    absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(analytic::MakeGrid(3, 3, 1.0));
    ASSERT_TRUE(info.ok()) << info.status();
    RemoteDistanceRequest request;
    request.mesh_id = info->mesh_id();
    request.sources = {SurfacePoint::AtVertex(0)};
    EXPECT_TRUE(client_->ComputeDistance(request).ok());
  }

  static void ExpectExhausted(const absl::Status& status, const std::string& message) {
    EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr(message));
  }

  std::unique_ptr<GeodesicServer> server_;
  std::unique_ptr<GeodesicClient> client_;
};

TEST_F(ServiceLimitsTest, AMeshWithTooManyVerticesIsRefusedAsArraysAndAsAFile) {
  ServerOptions options;
  options.service.limits.max_mesh_vertices = 50;
  Start(options);
  const TriangleMesh big = analytic::MakeGrid(7, 7, 1.0);  // 64 vertices
  ExpectExhausted(client_->UploadMesh(big).status(), "64 vertices; the server accepts at most 50");
  std::string obj;
  for (const Vec3& p : big.positions()) absl::StrAppend(&obj, "v ", p.x, " ", p.y, " ", p.z, "\n");
  for (const Triangle& t : big.triangles()) {
    absl::StrAppend(&obj, "f ", t[0] + 1, " ", t[1] + 1, " ", t[2] + 1, "\n");
  }
  ExpectExhausted(client_->UploadMeshBytes(obj, "obj").status(),
                  "64 vertices; the server accepts at most 50 (--max-vertices)");
  EXPECT_EQ(server_->stats().meshes, 0u);
  ExpectStillServing();
}

TEST_F(ServiceLimitsTest, AMeshWithTooManyFacesIsRefused) {
  ServerOptions options;
  options.service.limits.max_mesh_faces = 40;
  Start(options);
  const TriangleMesh big = analytic::MakeGrid(5, 5, 1.0);  // 50 faces
  ExpectExhausted(client_->UploadMesh(big).status(),
                  "50 faces; the server accepts at most 40 (--max-faces)");
  ExpectStillServing();
}

// However many meshes the server holds, no ListMeshes response passes the response limit:
// pages stop short of it, an unpaged listing over it is refused with the way out, and
// ListAllMeshes (geodesic list) still lists every mesh.
TEST_F(ServiceLimitsTest, ListingsStayUnderTheResponseLimit) {
  ServerOptions options;
  options.service.limits.max_list_response_bytes = 8 << 10;
  Start(options);
  std::set<std::string> uploaded;
  for (int n = 3; n < 33; ++n) {
    // 1000-byte names: 30 infos take about 31 KB, four times the limit.
    absl::StatusOr<v1::MeshInfo> info =
        client_->UploadMesh(analytic::MakeGrid(n, n, 1.0), std::string(1000, 'a' + n % 26));
    ASSERT_TRUE(info.ok()) << info.status();
    uploaded.insert(info->mesh_id());
  }
  ExpectExhausted(client_->ListMeshes().status(), "(--max-list-response-bytes)");

  const auto meshes_bytes = [](const v1::ListMeshesResponse& response) {
    std::size_t bytes = 0;
    for (const v1::MeshInfo& info : response.meshes()) bytes += info.ByteSizeLong();
    return bytes;
  };
  absl::StatusOr<v1::ListMeshesResponse> first = client_->ListMeshesPage(1000, "");
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_GT(first->meshes_size(), 1);
  EXPECT_LT(first->meshes_size(), 30);
  EXPECT_LE(meshes_bytes(*first), options.service.limits.max_list_response_bytes);
  EXPECT_FALSE(first->next_page_token().empty());
  absl::StatusOr<v1::ListMeshesResponse> two = client_->ListMeshesPage(2, "");
  ASSERT_TRUE(two.ok()) << two.status();
  EXPECT_EQ(two->meshes_size(), 2);

  absl::StatusOr<v1::ListMeshesResponse> all = client_->ListAllMeshes();
  ASSERT_TRUE(all.ok()) << all.status();
  std::set<std::string> listed;
  for (const v1::MeshInfo& info : all->meshes()) listed.insert(info.mesh_id());
  EXPECT_EQ(all->meshes_size(), 30);
  EXPECT_EQ(listed, uploaded);
  EXPECT_EQ(all->cache_bytes_used(), server_->stats().mesh_cache_bytes);
  ExpectStillServing();
}

TEST_F(ServiceLimitsTest, ARequestWithTooManySourcesIsRefused) {
  ServerOptions options;
  options.service.limits.max_sources = 3;
  Start(options);
  absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(analytic::MakeGrid(4, 4, 1.0));
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  for (VertexId v = 0; v < 4; ++v) request.sources.push_back(SurfacePoint::AtVertex(v));
  ExpectExhausted(client_->ComputeDistance(request).status(),
                  "4 sources; the server accepts at most 3 (--max-sources)");
  request.sources.pop_back();
  EXPECT_TRUE(client_->ComputeDistance(request).ok());
  ExpectStillServing();
}

TEST_F(ServiceLimitsTest, AnUploadBeyondTheConcurrentLimitIsRefusedAtOnce) {
  ServerOptions options;
  options.service.limits.max_concurrent_uploads = 2;
  Start(options);
  // Two uploads that sent their header and wait, holding their slots.
  std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
      grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  struct HeldUpload {
    grpc::ClientContext context;
    v1::MeshInfo info;
    std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer;
  };
  std::vector<std::unique_ptr<HeldUpload>> held;
  for (int i = 0; i < 2; ++i) {
    auto upload = std::make_unique<HeldUpload>();
    upload->writer = stub->UploadMesh(&upload->context, &upload->info);
    v1::MeshChunk header;
    header.mutable_header()->mutable_raw()->set_num_vertices(3);
    header.mutable_header()->mutable_raw()->set_num_faces(1);
    ASSERT_TRUE(upload->writer->Write(header));
    held.push_back(std::move(upload));
  }
  const auto wait_for_active = [&](std::size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (server_->stats().active_uploads != n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return server_->stats().active_uploads;
  };
  ASSERT_EQ(wait_for_active(2), 2u);

  const auto start = std::chrono::steady_clock::now();
  const absl::Status refused = client_->UploadMesh(analytic::MakeGrid(3, 3, 1.0)).status();
  const double refused_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ExpectExhausted(refused, "limit of 2 concurrent uploads (--max-concurrent-uploads)");
  EXPECT_LT(refused_seconds, 5.0) << "refused at once, not queued";
  EXPECT_EQ(client_->CheckHealth().value_or(client::ServingStatus::kUnknown),
            client::ServingStatus::kServing);

  // Finishing the held uploads frees their slots.
  for (const std::unique_ptr<HeldUpload>& upload : held) {
    v1::MeshChunk data;
    for (double c : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) data.add_positions(c);
    for (std::uint32_t i : {0u, 1u, 2u}) data.add_triangles(i);
    ASSERT_TRUE(upload->writer->Write(data));
    upload->writer->WritesDone();
    const grpc::Status status = upload->writer->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
  }
  ASSERT_EQ(wait_for_active(0), 0u);
  ExpectStillServing();
}

// A client that uploads one mesh after another never has two uploads in flight, so it is never
// refused, even at a limit of one: an upload's slot is free once its status is sent, not when
// gRPC gets round to the call's end (which a loaded server runs later; the next upload can arrive
// first, and before, a client uploading in turn was refused its own finished uploads' slots).
TEST_F(ServiceLimitsTest, UploadsOneAfterAnotherAreNeverRefusedAtALimitOfOne) {
  ServerOptions options;
  options.service.limits.max_concurrent_uploads = 1;
  Start(options);
  for (int i = 0; i < 40; ++i) {
    // Raw arrays of one mesh, stored by the first: the later ones are answered at once (the
    // shortest upload there is, so the least time for the previous call to end).
    const absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(analytic::MakeGrid(3, 3, 1.0));
    ASSERT_TRUE(info.ok()) << "upload " << i << ": " << info.status();
  }
  ExpectStillServing();
}

// Uploads that send nothing do not hold their slots forever: after --idle-timeout without a
// message each is ended with DEADLINE_EXCEEDED (whether it sent its header or nothing at all),
// and the slots are free for the next upload. Before, four such streams blocked every other
// upload for as long as their clients kept them open.
TEST_F(ServiceLimitsTest, IdleUploadsAreEndedAtTheIdleTimeoutAndFreeTheirSlots) {
  ServerOptions options;
  options.service.limits.max_concurrent_uploads = 4;
  options.service.idle_timeout = std::chrono::milliseconds(500);
  Start(options);
  std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
      grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  struct IdleUpload {
    grpc::ClientContext context;
    v1::MeshInfo info;
    std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer;
  };
  std::vector<std::unique_ptr<IdleUpload>> idle;
  for (int i = 0; i < 4; ++i) {
    auto upload = std::make_unique<IdleUpload>();
    // Far beyond the idle timeout: an upload still open then fails on this message instead.
    upload->context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    upload->writer = stub->UploadMesh(&upload->context, &upload->info);
    if (i % 2 == 0) {  // a header, then nothing; the others send nothing at all
      v1::MeshChunk header;
      header.mutable_header()->mutable_raw()->set_num_vertices(3);
      header.mutable_header()->mutable_raw()->set_num_faces(1);
      ASSERT_TRUE(upload->writer->Write(header));
    }
    idle.push_back(std::move(upload));
  }
  for (const std::unique_ptr<IdleUpload>& upload : idle) {
    const grpc::Status status = upload->writer->Finish();  // the server ends the call
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
    EXPECT_EQ(status.error_message(), "the upload sent nothing for 500ms (--idle-timeout)");
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server_->stats().active_uploads != 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(server_->stats().active_uploads, 0u);
  ExpectStillServing();  // a fifth upload, and a query
}

TEST_F(ServiceLimitsTest, AMessageOverTheLimitIsRefused) {
  ServerOptions options;
  options.max_receive_message_bytes = 2 << 20;
  options.service.limits.max_sources = 1'000'000;  // so that the message limit is what trips
  Start(options);
  absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(analytic::MakeGrid(4, 4, 1.0));
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  // About 30 bytes per face point: some 3 MB of request.
  request.sources.assign(100'000, SurfacePoint::InFace(0, {0.2, 0.3, 0.5}));
  const absl::Status status = client_->ComputeDistance(request).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr("larger than max")) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr(std::to_string(2 << 20)));
  ExpectStillServing();
}

}  // namespace
}  // namespace geodesic::service
