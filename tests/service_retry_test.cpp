// The client library's opt-in retry policy (client/geodesic_client.h, RetryPolicy) against a
// real server: a mesh the server lost is uploaded again and the call repeated, from the
// client's kept copy or a mesh provider; UNAVAILABLE is retried up to max_attempts; without the
// policy every failure is returned as it came.
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using namespace client;        // NOLINT(google-build-using-namespace)
using namespace test_support;  // NOLINT(google-build-using-namespace)

ClientOptions RetryingOptions() {
  ClientOptions options;
  options.retry.max_attempts = 3;
  options.retry.initial_backoff = absl::Milliseconds(10);
  return options;
}

class ServiceRetryTest : public ServerAndClientTest {
 protected:
  void SetUpMeshes() override {
    local_ = PreparedMesh::Create(MakeHoledGrid(30));
    mesh_id_ = MeshId::OfArrays(local_->mesh().positions(), local_->mesh().triangles()).str();
  }

  RemoteDistanceRequest Request() const {
    RemoteDistanceRequest request;
    request.mesh_id = mesh_id_;
    request.method = DistanceMethod::kOpenBoundary;
    request.sources = {SurfacePoint::AtVertex(3)};
    return request;
  }

  // Deletes the mesh on the server behind the retrying client's back, as a lost replica does.
  void LoseTheMesh() { ASSERT_TRUE(client_->DeleteMesh(mesh_id_).ok()); }

  std::shared_ptr<const PreparedMesh> local_;
  std::string mesh_id_;
};

TEST_F(ServiceRetryTest, AMeshTheServerLostIsUploadedAgainAndTheCallRepeated) {
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, RetryingOptions());
  ASSERT_TRUE(retrying->UploadMesh(local_->mesh(), "kept").ok());
  const DistanceResult expected = LocalCompute(*local_, Request());

  LoseTheMesh();
  absl::StatusOr<RemoteDistanceResult> result = retrying->ComputeDistance(Request());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(BitwiseEqual(result->distance, expected.distance));
  EXPECT_EQ(retrying->retry_stats().reuploads, 1u);
  absl::StatusOr<v1::MeshInfo> info = client_->GetMeshInfo(mesh_id_);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), "kept");  // the kept copy carries the upload's name

  // Every call that names a mesh does the same.
  LoseTheMesh();
  RemoteDistanceRequest with_targets = Request();
  with_targets.targets = {SurfacePoint::AtVertex(0), SurfacePoint::AtVertex(7)};
  absl::StatusOr<RemoteDistanceMatrix> matrix = retrying->ComputeDistanceMatrix(with_targets);
  ASSERT_TRUE(matrix.ok()) << matrix.status();
  EXPECT_EQ(matrix->values[1], expected.distance[7]);
  LoseTheMesh();
  const std::vector<RemoteDistanceRequest> batch = {Request(), Request()};
  absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> results =
      retrying->BatchCompute(batch);
  ASSERT_TRUE(results.ok()) << results.status();
  for (const auto& item : *results) {
    ASSERT_TRUE(item.ok()) << item.status();
    EXPECT_TRUE(BitwiseEqual(item->distance, expected.distance));
  }
  LoseTheMesh();
  absl::StatusOr<RemotePaths> paths = retrying->ComputePaths(with_targets);
  ASSERT_TRUE(paths.ok()) << paths.status();
  ASSERT_EQ(paths->paths.size(), 2u);
  EXPECT_EQ(paths->paths[1].field_value, expected.distance[7]);
  LoseTheMesh();
  EXPECT_TRUE(retrying->GetMeshInfo(mesh_id_).ok());
  LoseTheMesh();
  EXPECT_TRUE(retrying->GetMeshGeometry(mesh_id_).ok());
  EXPECT_EQ(retrying->retry_stats().reuploads, 6u);
  EXPECT_EQ(retrying->retry_stats().retries, 0u);
}

TEST_F(ServiceRetryTest, WithoutThePolicyNotFoundIsReturnedAsItCame) {
  ASSERT_TRUE(client_->UploadMesh(local_->mesh()).ok());
  LoseTheMesh();
  absl::StatusOr<RemoteDistanceResult> result = client_->ComputeDistance(Request());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound) << result.status();
  EXPECT_EQ(client_->retry_stats().reuploads, 0u);
}

TEST_F(ServiceRetryTest, AMeshProviderSuppliesMeshesThisClientNeverUploaded) {
  ClientOptions options = RetryingOptions();
  int asked = 0;
  options.retry.mesh_provider = [&](const std::string& id) -> std::optional<TriangleMesh> {
    ++asked;
    if (id != mesh_id_) return std::nullopt;
    return local_->mesh();
  };
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, options);
  absl::StatusOr<RemoteDistanceResult> result = retrying->ComputeDistance(Request());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(BitwiseEqual(result->distance, LocalCompute(*local_, Request()).distance));
  EXPECT_EQ(asked, 1);
  EXPECT_EQ(retrying->retry_stats().reuploads, 1u);
}

TEST_F(ServiceRetryTest, AProviderThatAnswersWithAnotherMeshDoesNotMakeTheCallSucceed) {
  ClientOptions options = RetryingOptions();
  options.retry.mesh_provider = [](const std::string&) -> std::optional<TriangleMesh> {
    return analytic::MakeGrid(4, 4, 1.0);
  };
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, options);
  absl::StatusOr<RemoteDistanceResult> result = retrying->ComputeDistance(Request());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound) << result.status();
  EXPECT_EQ(retrying->retry_stats().reuploads, 0u);
}

TEST_F(ServiceRetryTest, ADeleteThroughTheClientForgetsItsCopy) {
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, RetryingOptions());
  ASSERT_TRUE(retrying->UploadMesh(local_->mesh()).ok());
  ASSERT_TRUE(retrying->DeleteMesh(mesh_id_).ok());
  absl::StatusOr<RemoteDistanceResult> result = retrying->ComputeDistance(Request());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound) << result.status();
  EXPECT_EQ(retrying->retry_stats().reuploads, 0u);
}

TEST_F(ServiceRetryTest, AMeshOverTheKeepBudgetIsNotKept) {
  ClientOptions options = RetryingOptions();
  options.retry.keep_uploaded_bytes = local_->mesh().positions().size_bytes();  // too small
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, options);
  ASSERT_TRUE(retrying->UploadMesh(local_->mesh()).ok());
  LoseTheMesh();
  EXPECT_EQ(retrying->ComputeDistance(Request()).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ServiceRetryTest, ACallTheCallerCancelledIsNotRepeated) {
  std::unique_ptr<GeodesicClient> retrying = ConnectTo(*server_, RetryingOptions());
  const TriangleMesh large = MakeHoledGrid(200);  // a first open-boundary query of ~0.1 s or more
  absl::StatusOr<v1::MeshInfo> info = retrying->UploadMesh(large);
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  request.sources = {SurfacePoint::AtVertex(0)};
  CallCanceller canceller;
  std::atomic<bool> done{false};
  std::thread cancelling([&] {
    while (!done.load()) {  // cancels the call as soon as it is attached
      canceller.Cancel();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  absl::StatusOr<RemoteDistanceResult> result =
      retrying->ComputeDistance(request, {.canceller = &canceller});
  done.store(true);
  cancelling.join();
  EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled) << result.status();
  EXPECT_EQ(retrying->retry_stats().retries, 0u);
}

TEST(ServiceRetryUnavailableTest, UnavailableIsTriedAgainUpToMaxAttempts) {
  // A port nothing listens on any more.
  std::unique_ptr<GeodesicServer> server = StartTestServer();
  ASSERT_NE(server, nullptr);
  const std::string address = server->address();
  server.reset();
  ClientOptions options = RetryingOptions();
  options.retry.max_attempts = 4;
  std::unique_ptr<GeodesicClient> retrying = GeodesicClient::Connect(address, options);
  RemoteDistanceRequest request;
  request.mesh_id = std::string(32, 'a');
  request.sources = {SurfacePoint::AtVertex(0)};
  EXPECT_EQ(retrying->ComputeDistance(request).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(retrying->retry_stats().retries, 3u);
  request.targets = {SurfacePoint::AtVertex(1)};
  EXPECT_EQ(retrying->ComputePaths(request).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(retrying->retry_stats().retries, 6u);
  // Without the policy: one attempt.
  std::unique_ptr<GeodesicClient> plain = GeodesicClient::Connect(address);
  EXPECT_EQ(plain->ComputeDistance(request).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(plain->retry_stats().retries, 0u);
}

}  // namespace
}  // namespace geodesic::service
