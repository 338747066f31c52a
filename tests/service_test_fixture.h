// Helpers for the service tests: a real geodesic server on 127.0.0.1 with an ephemeral port
// (in process), a client on it, test meshes with holes, and the local computation a remote
// result must equal bit for bit.
#pragma once

#include <stdlib.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/geodesic_client.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"

namespace geodesic::service::test_support {

inline std::unique_ptr<GeodesicServer> StartTestServer(ServerOptions options = {}) {
  options.listen_address = "127.0.0.1:0";
  if (options.workers == 0) options.workers = 2;
  absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
  EXPECT_TRUE(server.ok()) << server.status();
  if (!server.ok()) return nullptr;
  EXPECT_GT((*server)->port(), 0);
  return *std::move(server);
}

// A fresh directory under the system's temporary directory, removed with everything in it when
// the object goes out of scope.
class TemporaryDirectory {
 public:
  TemporaryDirectory() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "geodesic-test-XXXXXX").string();
    EXPECT_NE(::mkdtemp(pattern.data()), nullptr);
    path_ = pattern;
  }
  ~TemporaryDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;

  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline std::unique_ptr<client::GeodesicClient> ConnectTo(const GeodesicServer& server,
                                                         client::ClientOptions options = {}) {
  return client::GeodesicClient::Connect(server.address(), options);
}

// A test with a real server (StartTestServer, default options) and a client connected to it,
// both started before SetUpMeshes, which a fixture overrides to upload what its tests query.
class ServerAndClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = StartTestServer();
    ASSERT_NE(server_, nullptr);
    client_ = ConnectTo(*server_);
    SetUpMeshes();
  }
  virtual void SetUpMeshes() {}

  std::unique_ptr<GeodesicServer> server_;
  std::unique_ptr<client::GeodesicClient> client_;
};

// A flat nx x nx grid on [0, 1]^2 with two round holes: three boundary loops.
inline TriangleMesh MakeHoledGrid(int n) {
  const TriangleMesh grid = analytic::MakeGrid(n, n, 1.0);
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(grid, [](const Vec3& c) {
    const auto in_disk = [&](double x, double y, double r) {
      return (c.x - x) * (c.x - x) + (c.y - y) * (c.y - y) < r * r;
    };
    return in_disk(0.35, 0.5, 0.12) || in_disk(0.7, 0.3, 0.08);
  });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return std::move(holed->mesh);
}

// The local answer for a request, computed as the CLI does (PreparedMesh::Compute).
inline DistanceResult LocalCompute(const PreparedMesh& mesh,
                                   const client::RemoteDistanceRequest& request) {
  DistanceQuery query;
  query.sources = request.sources;
  query.method = request.method;
  query.lambda = request.lambda;
  query.max_distance = request.max_distance;
  absl::StatusOr<DistanceResult> result = mesh.Compute(query);
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? *std::move(result) : DistanceResult{};
}

// Bit-for-bit equality of two fields (+inf included), reporting the first difference.
inline ::testing::AssertionResult BitwiseEqual(std::span<const double> a,
                                               std::span<const double> b) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << "sizes differ: " << a.size() << " vs " << b.size();
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) {
      return ::testing::AssertionFailure()
             << "value " << i << " differs: " << a[i] << " vs " << b[i];
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace geodesic::service::test_support
