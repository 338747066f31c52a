// The service's pipeline calls: values at targets, packed values, the sources x targets matrix
// and ListMeshes pages, each against the full-field answer (bit for bit) on a real server.
#include <cmath>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "client/geodesic_client.h"
#include "core/distance_query.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using namespace client;        // NOLINT(google-build-using-namespace)
using namespace test_support;  // NOLINT(google-build-using-namespace)

class ServicePipelineTest : public ServerAndClientTest {
 protected:
  void SetUpMeshes() override {
    holed_ = PreparedMesh::Create(MakeHoledGrid(40));
    closed_ = PreparedMesh::Create(analytic::MakeIcosphere(4));
    for (const PreparedMesh* mesh : {holed_.get(), closed_.get()}) {
      absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(mesh->mesh());
      ASSERT_TRUE(info.ok()) << info.status();
      ids_.push_back(info->mesh_id());
    }
  }

  static std::vector<SurfacePoint> Targets(const TriangleMesh& mesh) {
    return {SurfacePoint::AtVertex(mesh.num_vertices() - 1), SurfacePoint::AtVertex(2),
            SurfacePoint::InFace(10, {0.25, 0.25, 0.5}), SurfacePoint::AtVertex(2),
            SurfacePoint::AtVertex(mesh.num_vertices() / 3)};
  }

  std::shared_ptr<const PreparedMesh> holed_;
  std::shared_ptr<const PreparedMesh> closed_;
  std::vector<std::string> ids_;
};

TEST_F(ServicePipelineTest, TargetValuesEqualTheFullFieldBitForBit) {
  const PreparedMesh* meshes[] = {holed_.get(), closed_.get()};
  for (int m = 0; m < 2; ++m) {
    for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
      SCOPED_TRACE(::testing::Message() << "mesh " << m << " method " << static_cast<int>(method));
      RemoteDistanceRequest request;
      request.mesh_id = ids_[m];
      request.method = method;
      request.sources = {SurfacePoint::AtVertex(7)};
      request.return_shadow = true;
      absl::StatusOr<RemoteDistanceResult> full = client_->ComputeDistance(request);
      ASSERT_TRUE(full.ok()) << full.status();
      request.targets = Targets(meshes[m]->mesh());
      request.values_per_chunk = 2;  // several chunks
      absl::StatusOr<RemoteDistanceResult> at_targets = client_->ComputeDistance(request);
      ASSERT_TRUE(at_targets.ok()) << at_targets.status();
      ASSERT_EQ(at_targets->distance.size(), request.targets.size());
      ASSERT_EQ(at_targets->shadow.size(), request.targets.size());
      EXPECT_EQ(at_targets->num_vertices, meshes[m]->mesh().num_vertices());
      for (std::size_t i = 0; i < request.targets.size(); ++i) {
        const double expected = ValueAt(meshes[m]->mesh(), full->distance, request.targets[i]);
        EXPECT_TRUE(BitwiseEqual(std::vector<double>{at_targets->distance[i]},
                                 std::vector<double>{expected}))
            << "target " << i;
      }
      EXPECT_EQ(at_targets->shadow[0], full->shadow[meshes[m]->mesh().num_vertices() - 1]);
    }
  }
}

TEST_F(ServicePipelineTest, AStoppedMarchIsNotCachedAsAFullReference) {
  RemoteDistanceRequest request;
  request.mesh_id = ids_[1];
  request.method = DistanceMethod::kFastMarching;
  request.sources = {SurfacePoint::AtVertex(0)};
  request.targets = {SurfacePoint::AtVertex(1)};
  ASSERT_TRUE(client_->ComputeDistance(request).ok());
  request.targets.clear();
  absl::StatusOr<RemoteDistanceResult> full = client_->ComputeDistance(request);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_FALSE(full->reference_cache_hit);
  EXPECT_EQ(full->unreached_count, 0u);
  EXPECT_TRUE(BitwiseEqual(full->distance, LocalCompute(*closed_, request).distance));
}

TEST_F(ServicePipelineTest, PackedValuesEqualRepeatedOnes) {
  RemoteDistanceRequest request;
  request.mesh_id = ids_[0];
  request.method = DistanceMethod::kOpenBoundary;
  request.sources = {SurfacePoint::AtVertex(3)};
  request.max_distance = 0.6;  // some +inf
  request.values_per_chunk = 333;
  absl::StatusOr<RemoteDistanceResult> repeated = client_->ComputeDistance(request);
  ASSERT_TRUE(repeated.ok()) << repeated.status();
  ASSERT_GT(repeated->unreached_count, 0u);
  request.value_encoding = v1::VALUE_ENCODING_FLOAT64_LE;
  absl::StatusOr<RemoteDistanceResult> packed64 = client_->ComputeDistance(request);
  ASSERT_TRUE(packed64.ok()) << packed64.status();
  EXPECT_TRUE(BitwiseEqual(packed64->distance, repeated->distance));
  request.value_encoding = v1::VALUE_ENCODING_FLOAT32_LE;
  absl::StatusOr<RemoteDistanceResult> packed32 = client_->ComputeDistance(request);
  ASSERT_TRUE(packed32.ok()) << packed32.status();
  ASSERT_EQ(packed32->distance.size(), repeated->distance.size());
  for (std::size_t v = 0; v < repeated->distance.size(); ++v) {
    ASSERT_EQ(packed32->distance[v], static_cast<double>(static_cast<float>(repeated->distance[v])))
        << v;
  }
  request.value_encoding = static_cast<v1::ValueEncoding>(7);
  EXPECT_EQ(client_->ComputeDistance(request).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(ServicePipelineTest, MatrixRowsEqualSingleTargetQueries) {
  for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
    RemoteDistanceRequest request;
    request.mesh_id = ids_[0];
    request.method = method;
    for (VertexId v = 0; v < 9; ++v) request.sources.push_back(SurfacePoint::AtVertex(40 * v));
    request.sources.push_back(SurfacePoint::InFace(20, {0.5, 0.5, 0.0}));
    request.targets = Targets(holed_->mesh());
    request.value_encoding = v1::VALUE_ENCODING_FLOAT64_LE;
    // Rows of several chunks each, interleaved with other rows on the stream.
    if (method == DistanceMethod::kFastMarching) request.values_per_chunk = 2;
    absl::StatusOr<RemoteDistanceMatrix> matrix = client_->ComputeDistanceMatrix(request);
    ASSERT_TRUE(matrix.ok()) << matrix.status();
    ASSERT_EQ(matrix->rows, request.sources.size());
    ASSERT_EQ(matrix->columns, request.targets.size());
    for (std::size_t row = 0; row < matrix->rows; ++row) {
      RemoteDistanceRequest single = request;
      single.sources = {request.sources[row]};
      single.value_encoding = v1::VALUE_ENCODING_REPEATED_DOUBLE;
      absl::StatusOr<RemoteDistanceResult> expected = client_->ComputeDistance(single);
      ASSERT_TRUE(expected.ok()) << expected.status();
      const std::vector<double> got(matrix->values.begin() + row * matrix->columns,
                                    matrix->values.begin() + (row + 1) * matrix->columns);
      EXPECT_TRUE(BitwiseEqual(got, expected->distance)) << "row " << row;
    }
  }
}

TEST_F(ServicePipelineTest, MatrixErrorsFailTheCall) {
  RemoteDistanceRequest request;
  request.mesh_id = ids_[1];
  request.sources = {SurfacePoint::AtVertex(0), SurfacePoint::AtVertex(1u << 30)};
  request.targets = {SurfacePoint::AtVertex(3)};
  absl::StatusOr<RemoteDistanceMatrix> bad_source = client_->ComputeDistanceMatrix(request);
  EXPECT_EQ(bad_source.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_source.status().message().find("out of range"), std::string::npos)
      << bad_source.status();

  request.sources = {SurfacePoint::AtVertex(0)};
  request.targets = {SurfacePoint::AtVertex(3), SurfacePoint::AtVertex(1u << 30)};
  absl::StatusOr<RemoteDistanceMatrix> bad_target = client_->ComputeDistanceMatrix(request);
  EXPECT_EQ(bad_target.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_target.status().message().find("target 1"), std::string::npos)
      << bad_target.status();

  request.targets.clear();
  EXPECT_EQ(client_->ComputeDistanceMatrix(request).status().code(),
            absl::StatusCode::kInvalidArgument);
  // One more target than the server accepts (ServiceLimits::max_targets).
  request.targets.assign(ServiceLimits{}.max_targets + 1, SurfacePoint::AtVertex(0));
  absl::StatusOr<RemoteDistanceMatrix> too_many = client_->ComputeDistanceMatrix(request);
  EXPECT_EQ(too_many.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(too_many.status().message().find("targets"), std::string::npos) << too_many.status();
  request.targets = {SurfacePoint::AtVertex(3)};
  request.mesh_id = std::string(32, '0');
  EXPECT_EQ(client_->ComputeDistanceMatrix(request).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ServicePipelineTest, AMatrixPastItsDeadlineStopsAndTheServerGoesOn) {
  // 200 rows of whole-mesh marches on 41K vertices: far more than the deadline allows.
  const TriangleMesh big = analytic::MakeIcosphere(6);
  absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(big);
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  request.method = DistanceMethod::kFastMarching;
  for (VertexId v = 0; v < 200; ++v) request.sources.push_back(SurfacePoint::AtVertex(v * 97));
  request.targets = {SurfacePoint::AtVertex(big.num_vertices() - 1)};  // the far side
  CallOptions call;
  call.timeout = absl::Milliseconds(200);
  EXPECT_EQ(client_->ComputeDistanceMatrix(request, call).status().code(),
            absl::StatusCode::kDeadlineExceeded);
  request.sources.resize(2);
  absl::StatusOr<RemoteDistanceMatrix> small = client_->ComputeDistanceMatrix(request);
  ASSERT_TRUE(small.ok()) << small.status();
  EXPECT_EQ(small->values.size(), 2u);
}

TEST_F(ServicePipelineTest, ListMeshesPagesCoverEveryMeshOnce) {
  // Three more meshes: five in all, listed two per page.
  for (int n : {5, 6, 7}) {
    ASSERT_TRUE(client_->UploadMesh(analytic::MakeGrid(n, n, 1.0)).ok());
  }
  absl::StatusOr<v1::ListMeshesResponse> all = client_->ListMeshes();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->meshes_size(), 5);
  EXPECT_TRUE(all->next_page_token().empty());

  std::vector<std::string> paged;
  std::string token;
  int pages = 0;
  do {
    absl::StatusOr<v1::ListMeshesResponse> page = client_->ListMeshesPage(2, token);
    ASSERT_TRUE(page.ok()) << page.status();
    EXPECT_LE(page->meshes_size(), 2);
    for (const v1::MeshInfo& info : page->meshes()) paged.push_back(info.mesh_id());
    token = page->next_page_token();
    ASSERT_LT(++pages, 10);
  } while (!token.empty());
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(paged.size(), 5u);
  EXPECT_TRUE(std::is_sorted(paged.begin(), paged.end()));
  std::set<std::string> listed;
  for (const v1::MeshInfo& info : all->meshes()) listed.insert(info.mesh_id());
  EXPECT_EQ(std::set<std::string>(paged.begin(), paged.end()), listed);

  EXPECT_EQ(client_->ListMeshesPage(2, "not a token").status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace geodesic::service
