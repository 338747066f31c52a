// Several servers on one --store directory with --store-shared (docs/service.md, "A shared
// store"): each answers for the meshes the others stored, a delete through one is seen by all,
// concurrent uploads and deletes of the same meshes through two and three servers leave every
// server agreeing with the files, and the exclusive lock stays the default.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/file_bytes.h"
#include "core/prepared_mesh.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "server/mesh_store.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using client::GeodesicClient;
using client::RemoteDistanceRequest;
using test_support::BitwiseEqual;
using test_support::ConnectTo;
using test_support::LocalCompute;
using test_support::MakeHoledGrid;
using test_support::StartTestServer;
using test_support::TemporaryDirectory;
using ::testing::HasSubstr;

RemoteDistanceRequest Request(const std::string& id) {
  RemoteDistanceRequest request;
  request.mesh_id = id;
  request.method = DistanceMethod::kOpenBoundary;
  request.sources = {SurfacePoint::AtVertex(1)};
  return request;
}

// The mesh files and temporary files in a store directory.
std::set<std::string> StoredIds(const std::string& directory, std::size_t* temp_files) {
  std::set<std::string> ids;
  *temp_files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with(MeshStore::kTempPrefix)) ++*temp_files;
    if (name.ends_with(MeshStore::kSuffix)) ids.insert(name.substr(0, name.size() - 5));
  }
  return ids;
}

class ServiceSharedStoreTest : public ::testing::Test {
 protected:
  absl::StatusOr<std::unique_ptr<GeodesicServer>> Start(bool shared) {
    ServerOptions options;
    options.listen_address = "127.0.0.1:0";
    options.workers = 2;
    options.store_directory = store_.path();
    options.store_shared = shared;
    return GeodesicServer::Start(options);
  }

  // `count` servers sharing the store, each with a client.
  void StartShared(int count) {
    for (int i = 0; i < count; ++i) {
      absl::StatusOr<std::unique_ptr<GeodesicServer>> server = Start(true);
      ASSERT_TRUE(server.ok()) << server.status();
      clients_.push_back(ConnectTo(**server));
      servers_.push_back(*std::move(server));
    }
  }

  // Every server answers the mesh exactly as the local computation, or every one says
  // NOT_FOUND; returns whether they answered.
  bool AllAgree(const std::string& id, const PreparedMesh& local) {
    const DistanceResult expected = LocalCompute(local, Request(id));
    int answered = 0;
    for (std::unique_ptr<GeodesicClient>& client : clients_) {
      absl::StatusOr<client::RemoteDistanceResult> result = client->ComputeDistance(Request(id));
      if (result.ok()) {
        EXPECT_TRUE(BitwiseEqual(result->distance, expected.distance)) << id;
        ++answered;
      } else {
        EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound) << result.status();
      }
    }
    EXPECT_TRUE(answered == 0 || answered == static_cast<int>(clients_.size()))
        << id << ": " << answered << " of " << clients_.size() << " servers answered";
    return answered > 0;
  }

  void UploadAndDeleteConcurrently(int servers);

  TemporaryDirectory store_;
  std::vector<std::unique_ptr<GeodesicServer>> servers_;
  std::vector<std::unique_ptr<GeodesicClient>> clients_;
};

TEST_F(ServiceSharedStoreTest, TheExclusiveLockStaysTheDefaultAndTheModesDoNotMix) {
  {
    absl::StatusOr<std::unique_ptr<GeodesicServer>> exclusive = Start(false);
    ASSERT_TRUE(exclusive.ok()) << exclusive.status();
    for (bool shared : {false, true}) {
      absl::StatusOr<std::unique_ptr<GeodesicServer>> second = Start(shared);
      ASSERT_FALSE(second.ok());
      EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
      EXPECT_THAT(std::string(second.status().message()), HasSubstr("in use by another server"));
    }
  }
  absl::StatusOr<std::unique_ptr<GeodesicServer>> shared = Start(true);
  ASSERT_TRUE(shared.ok()) << shared.status();
  absl::StatusOr<std::unique_ptr<GeodesicServer>> exclusive = Start(false);
  ASSERT_FALSE(exclusive.ok());
  EXPECT_THAT(std::string(exclusive.status().message()), HasSubstr("--store-shared"));
}

TEST_F(ServiceSharedStoreTest, ASharedStoreNeedsAStoreDirectory) {
  ServerOptions options;
  options.listen_address = "127.0.0.1:0";
  options.store_shared = true;
  absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(std::string(server.status().message()), HasSubstr("--store"));
}

TEST_F(ServiceSharedStoreTest, TwoServersAnswerForEachOthersMeshesAndSeeEachOthersDeletes) {
  ASSERT_NO_FATAL_FAILURE(StartShared(2));
  const std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(MakeHoledGrid(24));
  absl::StatusOr<v1::MeshInfo> uploaded = clients_[0]->UploadMesh(local->mesh(), "first");
  ASSERT_TRUE(uploaded.ok()) << uploaded.status();
  const std::string id = uploaded->mesh_id();

  // The second server never saw the upload: it reads the mesh from the store.
  absl::StatusOr<v1::MeshInfo> info = clients_[1]->GetMeshInfo(id);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), "first");
  EXPECT_EQ(info->num_vertices(), uploaded->num_vertices());
  EXPECT_TRUE(AllAgree(id, *local));
  EXPECT_EQ(servers_[1]->stats().store_reloads, 1u);
  absl::StatusOr<v1::MeshInfo> again = clients_[1]->UploadMesh(local->mesh());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->already_stored());

  // Deleted through the second: gone from the first too, though it had the mesh in memory.
  ASSERT_TRUE(clients_[1]->DeleteMesh(id).ok());
  EXPECT_FALSE(std::filesystem::exists(store_ / (id + MeshStore::kSuffix)));
  EXPECT_FALSE(AllAgree(id, *local));
  EXPECT_EQ(clients_[0]->GetMeshInfo(id).status().code(), absl::StatusCode::kNotFound);
  for (std::unique_ptr<GeodesicClient>& client : clients_) {
    absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
    ASSERT_TRUE(list.ok()) << list.status();
    EXPECT_EQ(list->meshes_size(), 0);
  }
  // And stored again through the first: every server has it again.
  ASSERT_TRUE(clients_[0]->UploadMesh(local->mesh()).ok());
  EXPECT_TRUE(AllAgree(id, *local));
}

// `servers` servers, every one uploading the same meshes at once (concurrent writes of one
// id); then deleting a third of them, shared out, while the other meshes are uploaded again and
// queried through every server; then deletes and uploads of the same meshes at once. Afterwards
// every server agrees with the files: a mesh without a file is NOT_FOUND everywhere, one with a
// file answers everywhere, bit for bit, every file is valid and no temporary file is left.
void ServiceSharedStoreTest::UploadAndDeleteConcurrently(int servers) {
  constexpr int kMeshes = 9;
  ASSERT_NO_FATAL_FAILURE(StartShared(servers));
  std::vector<std::shared_ptr<const PreparedMesh>> local;
  std::vector<std::string> ids;
  for (int m = 0; m < kMeshes; ++m) {
    local.push_back(PreparedMesh::Create(MakeHoledGrid(16 + m)));
    ids.push_back(MeshId::Of(local.back()->mesh()).str());
  }
  const auto run_all = [](std::vector<std::thread>& threads) {
    for (std::thread& thread : threads) thread.join();
    threads.clear();
  };

  std::vector<std::thread> threads;
  for (int s = 0; s < servers; ++s) {
    threads.emplace_back([&, s] {
      for (int m = 0; m < kMeshes; ++m) {
        absl::StatusOr<v1::MeshInfo> info =
            clients_[s]->UploadMesh(local[(m + s) % kMeshes]->mesh());
        EXPECT_TRUE(info.ok()) << info.status();
      }
    });
  }
  run_all(threads);
  for (int m = 0; m < kMeshes; ++m) EXPECT_TRUE(AllAgree(ids[m], *local[m])) << m;

  // The meshes m % 3 == 0 are deleted, shared out over the servers, while every server
  // uploads again and queries the others, which nobody deletes.
  for (int s = 0; s < servers; ++s) {
    threads.emplace_back([&, s] {
      for (int m = 3 * s; m < kMeshes; m += 3 * servers) {
        EXPECT_TRUE(clients_[s]->DeleteMesh(ids[m]).ok()) << m;
      }
    });
    threads.emplace_back([&, s] {
      for (int m = 0; m < kMeshes; ++m) {
        if (m % 3 == 0) continue;
        const absl::StatusOr<v1::MeshInfo> uploaded = clients_[s]->UploadMesh(local[m]->mesh());
        EXPECT_TRUE(uploaded.ok()) << m << ": " << uploaded.status();
        const absl::StatusOr<client::RemoteDistanceResult> distance =
            clients_[s]->ComputeDistance(Request(ids[m]));
        EXPECT_TRUE(distance.ok()) << m << ": " << distance.status();
      }
    });
  }
  run_all(threads);
  for (int m = 0; m < kMeshes; ++m) EXPECT_EQ(AllAgree(ids[m], *local[m]), m % 3 != 0) << m;

  // Deletes and uploads of the same meshes at once: whichever wins, every server agrees.
  for (int s = 0; s < servers; ++s) {
    threads.emplace_back([&, s] {
      for (int m = 0; m < kMeshes; ++m) {
        (void)clients_[s]->DeleteMesh(ids[(m * 2 + s) % kMeshes]);
      }
    });
    threads.emplace_back([&, s] {
      for (int m = 0; m < kMeshes; ++m) {
        const absl::StatusOr<v1::MeshInfo> uploaded =
            clients_[(s + 1) % servers]->UploadMesh(local[(m + s) % kMeshes]->mesh());
        EXPECT_TRUE(uploaded.ok()) << (m + s) % kMeshes << ": " << uploaded.status();
      }
    });
  }
  run_all(threads);

  std::size_t temp_files = 0;
  const std::set<std::string> stored = StoredIds(store_.path(), &temp_files);
  EXPECT_EQ(temp_files, 0u);
  for (int m = 0; m < kMeshes; ++m) {
    EXPECT_EQ(AllAgree(ids[m], *local[m]), stored.contains(ids[m])) << m;
    if (stored.contains(ids[m])) {
      absl::StatusOr<std::string> bytes = ReadFileBytes(store_ / (ids[m] + MeshStore::kSuffix));
      ASSERT_TRUE(bytes.ok());
      EXPECT_TRUE(DecodeStoredMesh(*bytes, ids[m]).ok()) << m;
    }
  }
}

TEST_F(ServiceSharedStoreTest, TwoServersWithConcurrentUploadsAndDeletesAgreeWithTheFiles) {
  UploadAndDeleteConcurrently(2);
}

TEST_F(ServiceSharedStoreTest, ThreeServersWithConcurrentUploadsAndDeletesAgreeWithTheFiles) {
  UploadAndDeleteConcurrently(3);
}

TEST_F(ServiceSharedStoreTest, OnlyTemporaryFilesNoWriterHoldsAreRemovedAtTheStartOfASharedServer) {
  const TriangleMesh mesh = MakeHoledGrid(8);
  const std::string bytes = EncodeStoredMesh("", mesh);
  const std::string prefix = store_ / MeshStore::kTempPrefix;
  const std::string stale = prefix + "stale", held = prefix + "held", fresh = prefix + "fresh";
  for (const std::string& path : {stale, held, fresh}) {
    ASSERT_TRUE(WriteFileBytes(path, bytes.substr(0, 100)).ok());
  }
  // Older than the grace period: the stale one (no writer) and the held one (a writer's lock).
  const struct timespec old_times[2] = {{.tv_sec = 1, .tv_nsec = 0}, {.tv_sec = 1, .tv_nsec = 0}};
  ASSERT_EQ(::utimensat(AT_FDCWD, stale.c_str(), old_times, 0), 0);
  ASSERT_EQ(::utimensat(AT_FDCWD, held.c_str(), old_times, 0), 0);
  const int writer = ::open(held.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(writer, 0);
  ASSERT_EQ(::flock(writer, LOCK_EX | LOCK_NB), 0);

  absl::StatusOr<std::unique_ptr<GeodesicServer>> server = Start(true);
  ASSERT_TRUE(server.ok()) << server.status();
  EXPECT_FALSE(std::filesystem::exists(stale));
  EXPECT_TRUE(std::filesystem::exists(held));   // a write in flight
  EXPECT_TRUE(std::filesystem::exists(fresh));  // maybe a write about to take its lock
  EXPECT_EQ((*server)->store_report().temp_files_removed, 1u);
  ::close(writer);
}

}  // namespace
}  // namespace geodesic::service
