// The durable mesh store (--store): meshes survive a restart with identical answers, damaged or
// foreign files are skipped with one log line each while the rest loads, deletes remove files,
// a mesh evicted from memory comes back from the store, and crash leftovers are cleaned up.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/file_bytes.h"
#include "core/prepared_mesh.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "server/mesh_store.h"
#include "server/mesh_upload.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using client::RemoteDistanceRequest;
using test_support::BitwiseEqual;
using test_support::ConnectTo;
using test_support::MakeHoledGrid;
using test_support::StartTestServer;
using test_support::TemporaryDirectory;
using ::testing::HasSubstr;

std::string FileOf(const std::string& id) { return id + MeshStore::kSuffix; }

// Lines of `log` that contain `needle`.
std::vector<std::string> LinesWith(const std::string& log, const std::string& needle) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find(needle) != std::string::npos) lines.push_back(line);
  }
  return lines;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  ASSERT_TRUE(WriteFileBytes(path, bytes).ok()) << path;
}

class ServiceStoreTest : public ::testing::Test {
 protected:
  std::unique_ptr<GeodesicServer> StartOnStore(std::size_t cache_bytes = std::size_t{1} << 30) {
    ServerOptions options;
    options.store_directory = store_.path();
    options.service.cache_bytes = cache_bytes;
    events_.str("");
    options.event_log = &events_;
    return StartTestServer(options);
  }

  static RemoteDistanceRequest Request(const std::string& id, DistanceMethod method) {
    RemoteDistanceRequest request;
    request.mesh_id = id;
    request.method = method;
    request.sources = {SurfacePoint::AtVertex(0), SurfacePoint::InFace(7, {0.2, 0.3, 0.5})};
    request.lambda = 0.4;
    return request;
  }

  // Starts a server whose cache holds one of two holed grids, uploads both, and returns their
  // ids: the first is then in the store only.
  struct TwoMeshes {
    std::unique_ptr<GeodesicServer> server;
    std::string evicted_id;
    std::string cached_id;
  };
  TwoMeshes StartWithTheFirstOfTwoEvicted() {
    const std::size_t first_bytes = PreparedMesh::Create(MakeHoledGrid(30))->memory_bytes();
    const std::size_t second_bytes = PreparedMesh::Create(MakeHoledGrid(31))->memory_bytes();
    // Room for either mesh, not for both (with slack: the server's accounting of a mesh built
    // from uploaded arrays differs from a local one by a few percent of vector capacity).
    const std::size_t larger = std::max(first_bytes, second_bytes);
    const std::size_t smaller = std::min(first_bytes, second_bytes);
    TwoMeshes two;
    two.server = StartOnStore(larger + smaller / 2);
    if (two.server == nullptr) return two;
    std::unique_ptr<client::GeodesicClient> client = ConnectTo(*two.server);
    absl::StatusOr<v1::MeshInfo> first = client->UploadMesh(MakeHoledGrid(30), "first");
    absl::StatusOr<v1::MeshInfo> second = client->UploadMesh(MakeHoledGrid(31), "second");
    EXPECT_TRUE(first.ok() && second.ok());
    if (!first.ok() || !second.ok()) return TwoMeshes{};
    EXPECT_EQ(two.server->stats().meshes, 1u) << "the first mesh should have been evicted";
    two.evicted_id = first->mesh_id();
    two.cached_id = second->mesh_id();
    return two;
  }

  TemporaryDirectory store_;
  std::ostringstream events_;
};

TEST_F(ServiceStoreTest, MeshesSurviveARestartWithIdenticalInfoAndResults) {
  const TriangleMesh holed = MakeHoledGrid(24);
  const TriangleMesh sphere = analytic::MakeIcosphere(2);
  std::string holed_id, sphere_id;
  v1::MeshInfo holed_info;
  std::vector<std::vector<double>> before;
  {
    std::unique_ptr<GeodesicServer> server = StartOnStore();
    ASSERT_NE(server, nullptr);
    std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
    absl::StatusOr<v1::MeshInfo> a = client->UploadMesh(holed, "holed grid");
    absl::StatusOr<v1::MeshInfo> b = client->UploadMesh(sphere, "sphere");
    ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
    holed_id = a->mesh_id();
    sphere_id = b->mesh_id();
    holed_info = *a;
    // Acknowledged means on disk under its final name.
    EXPECT_TRUE(std::filesystem::exists(store_ / FileOf(holed_id)));
    EXPECT_TRUE(std::filesystem::exists(store_ / FileOf(sphere_id)));
    for (DistanceMethod method : {DistanceMethod::kOpenBoundary, DistanceMethod::kFastMarching}) {
      absl::StatusOr<client::RemoteDistanceResult> r =
          client->ComputeDistance(Request(holed_id, method));
      ASSERT_TRUE(r.ok()) << r.status();
      before.push_back(r->distance);
    }
    server->Shutdown();
  }

  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->store_report().loaded, 2u);
  EXPECT_EQ(server->store_report().skipped, 0u);
  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
  absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  std::vector<std::string> ids;
  for (const v1::MeshInfo& info : list->meshes()) ids.push_back(info.mesh_id());
  EXPECT_THAT(ids, ::testing::UnorderedElementsAre(holed_id, sphere_id));

  absl::StatusOr<v1::MeshInfo> info = client->GetMeshInfo(holed_id);
  ASSERT_TRUE(info.ok()) << info.status();
  holed_info.set_already_stored(false);
  EXPECT_EQ(info->SerializeAsString(), holed_info.SerializeAsString())
      << "reloaded: " << info->DebugString() << "\nuploaded: " << holed_info.DebugString();
  EXPECT_EQ(info->name(), "holed grid");
  EXPECT_EQ(info->boundary_loops_size(), 3);

  int i = 0;
  for (DistanceMethod method : {DistanceMethod::kOpenBoundary, DistanceMethod::kFastMarching}) {
    absl::StatusOr<client::RemoteDistanceResult> r =
        client->ComputeDistance(Request(holed_id, method));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(BitwiseEqual(r->distance, before[i++]));
  }
  // A re-upload after the restart is recognised as stored.
  absl::StatusOr<v1::MeshInfo> again = client->UploadMesh(sphere, "sphere");
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->already_stored());
}

TEST_F(ServiceStoreTest, DamagedAndForeignFilesAreSkippedWithOneLineEachAndTheRestLoads) {
  const TriangleMesh good = MakeHoledGrid(16);
  const TriangleMesh other = analytic::MakeGrid(6, 6, 1.0);
  const std::string good_id = MeshId::Of(good).str();
  const std::string other_id = MeshId::Of(other).str();
  const std::string good_bytes = EncodeStoredMesh("good", good);
  const std::string other_bytes = EncodeStoredMesh("other", other);
  WriteBytes(store_ / FileOf(good_id), good_bytes);

  // Truncated: the header's counts no longer match the size.
  const std::string truncated_id(32, 'a');
  WriteBytes(store_ / FileOf(truncated_id), other_bytes.substr(0, other_bytes.size() / 2));
  // One flipped bit in the positions: only the checksum can tell.
  const std::string flipped_id(32, 'b');
  std::string flipped = other_bytes;
  flipped[flipped.size() / 2] ^= 0x10;
  WriteBytes(store_ / FileOf(flipped_id), flipped);
  // Garbage with the right name.
  const std::string garbage_id(32, 'c');
  WriteBytes(store_ / FileOf(garbage_id), std::string(4096, '\x5a'));
  // A valid file under another mesh's id.
  const std::string misnamed_id(32, 'd');
  WriteBytes(store_ / FileOf(misnamed_id), other_bytes);
  // A file from a future format version.
  const std::string version_id(32, 'e');
  std::string future = other_bytes;
  future[8] = 9;
  WriteBytes(store_ / FileOf(version_id), future);
  // Foreign files: not named like a stored mesh, and an empty one with the right name.
  WriteBytes(store_ / "notes.txt", "not a mesh\n");
  const std::string empty_id(32, 'f');
  WriteBytes(store_ / FileOf(empty_id), "");

  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr) << "a damaged store must not stop the server";
  EXPECT_EQ(server->store_report().loaded, 1u);
  EXPECT_EQ(server->store_report().skipped, 7u);
  const std::string log = events_.str();
  const auto skip_line = [&](const std::string& file) {
    std::vector<std::string> lines = LinesWith(log, "file=" + file + " ");
    EXPECT_EQ(lines.size(), 1u) << file << " in:\n" << log;
    return lines.empty() ? std::string() : lines.front();
  };
  EXPECT_THAT(skip_line(FileOf(truncated_id)), HasSubstr("truncated"));
  EXPECT_THAT(skip_line(FileOf(flipped_id)), HasSubstr("checksum mismatch"));
  EXPECT_THAT(skip_line(FileOf(garbage_id)), HasSubstr("wrong magic"));
  EXPECT_THAT(skip_line(FileOf(misnamed_id)), HasSubstr("does not match the file name"));
  EXPECT_THAT(skip_line(FileOf(version_id)), HasSubstr("format version 9"));
  EXPECT_THAT(skip_line("notes.txt"), HasSubstr("not a stored mesh"));
  EXPECT_THAT(skip_line(FileOf(empty_id)), HasSubstr("truncated"));
  EXPECT_EQ(LinesWith(log, "event=store_skip").size(), 7u) << log;
  EXPECT_EQ(LinesWith(log, FileOf(good_id)).size(), 0u) << log;

  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
  absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->meshes_size(), 1);
  EXPECT_EQ(list->meshes(0).mesh_id(), good_id);
  EXPECT_EQ(list->meshes(0).name(), "good");
  EXPECT_TRUE(client->ComputeDistance(Request(good_id, DistanceMethod::kOpenBoundary)).ok());
  // Damaged files are left for inspection, not deleted.
  EXPECT_TRUE(std::filesystem::exists(store_ / FileOf(flipped_id)));
  EXPECT_EQ(client->CheckHealth().value_or(client::ServingStatus::kUnknown),
            client::ServingStatus::kServing);
}

TEST_F(ServiceStoreTest, EveryBitFlipOfAStoredFileIsDetected) {
  const TriangleMesh mesh = analytic::MakeGrid(3, 3, 1.0);
  const std::string id = MeshId::Of(mesh).str();
  const std::string bytes = EncodeStoredMesh("grid", mesh);
  ASSERT_TRUE(DecodeStoredMesh(bytes, id).ok());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string damaged = bytes;
      damaged[i] ^= static_cast<char>(1 << bit);
      const absl::StatusOr<StoredMesh> decoded = DecodeStoredMesh(damaged, id);
      ASSERT_FALSE(decoded.ok()) << "byte " << i << " bit " << bit;
      EXPECT_EQ(decoded.status().code(), absl::StatusCode::kDataLoss);
    }
  }
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    EXPECT_FALSE(DecodeStoredMesh(bytes.substr(0, size), id).ok()) << size;
  }
}

TEST_F(ServiceStoreTest, DeleteRemovesTheFileAndTheMeshStaysGoneAfterARestart) {
  std::string id;
  {
    std::unique_ptr<GeodesicServer> server = StartOnStore();
    ASSERT_NE(server, nullptr);
    std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(MakeHoledGrid(12));
    ASSERT_TRUE(info.ok()) << info.status();
    id = info->mesh_id();
    ASSERT_TRUE(std::filesystem::exists(store_ / FileOf(id)));
    ASSERT_TRUE(client->DeleteMesh(id).ok());
    EXPECT_FALSE(std::filesystem::exists(store_ / FileOf(id)));
    EXPECT_EQ(client->DeleteMesh(id).status().code(), absl::StatusCode::kNotFound);
  }
  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->store_report().loaded, 0u);
  EXPECT_EQ(ConnectTo(*server)->GetMeshInfo(id).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ServiceStoreTest, AMeshEvictedFromMemoryIsReadBackFromTheStoreOnItsNextUse) {
  // The answer the first mesh gets while it is in memory, on a server of its own.
  absl::StatusOr<client::RemoteDistanceResult> before;
  {
    std::unique_ptr<GeodesicServer> server = StartTestServer(ServerOptions{});
    ASSERT_NE(server, nullptr);
    std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(MakeHoledGrid(30), "first");
    ASSERT_TRUE(info.ok()) << info.status();
    before = client->ComputeDistance(Request(info->mesh_id(), DistanceMethod::kOpenBoundary));
    ASSERT_TRUE(before.ok()) << before.status();
  }
  TwoMeshes two = StartWithTheFirstOfTwoEvicted();
  ASSERT_NE(two.server, nullptr);
  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*two.server);

  // Both are still listed: one in memory, one in the store only.
  absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->meshes_size(), 2);
  // Its info comes from the store's record: nothing is read back for it.
  absl::StatusOr<v1::MeshInfo> info = client->GetMeshInfo(two.evicted_id);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), "first");
  EXPECT_EQ(info->num_vertices(), MakeHoledGrid(30).num_vertices());
  EXPECT_EQ(two.server->stats().store_reloads, 0u);

  absl::StatusOr<client::RemoteDistanceResult> after =
      client->ComputeDistance(Request(two.evicted_id, DistanceMethod::kOpenBoundary));
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_TRUE(BitwiseEqual(after->distance, before->distance));
  EXPECT_EQ(two.server->stats().store_reloads, 1u);

  // Re-uploading the mesh that is now on disk only reads it back: it was stored already.
  ASSERT_EQ(two.server->stats().meshes, 1u);
  absl::StatusOr<v1::MeshInfo> again = client->UploadMesh(MakeHoledGrid(31), "second");
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->already_stored());
  EXPECT_EQ(two.server->stats().store_reloads, 2u);

  // The geometry of an evicted mesh is read back too, and is the uploaded one.
  ASSERT_EQ(two.server->stats().meshes, 1u);
  absl::StatusOr<TriangleMesh> geometry = client->GetMeshGeometry(two.evicted_id);
  ASSERT_TRUE(geometry.ok()) << geometry.status();
  EXPECT_EQ(MeshId::Of(*geometry).str(), two.evicted_id);
  EXPECT_EQ(two.server->stats().store_reloads, 3u);
}

TEST_F(ServiceStoreTest, CallsThatNeedTheSameEvictedMeshShareOneReadBack) {
  TwoMeshes two = StartWithTheFirstOfTwoEvicted();
  ASSERT_NE(two.server, nullptr);
  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*two.server);
  // Submitted together, the items run on both workers at once; the second to need the mesh
  // waits for the first one's read (or finds the mesh back in memory).
  std::vector<RemoteDistanceRequest> requests(
      6, Request(two.evicted_id, DistanceMethod::kFastMarching));
  for (std::size_t i = 0; i < requests.size(); ++i) {
    requests[i].sources = {SurfacePoint::AtVertex(static_cast<VertexId>(3 * i))};
  }
  absl::StatusOr<std::vector<absl::StatusOr<client::RemoteDistanceResult>>> results =
      client->BatchCompute(requests);
  ASSERT_TRUE(results.ok()) << results.status();
  ASSERT_EQ(results->size(), requests.size());
  for (const absl::StatusOr<client::RemoteDistanceResult>& result : *results) {
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_EQ(result->distance.size(), MakeHoledGrid(30).num_vertices());
  }
  EXPECT_EQ(two.server->stats().store_reloads, 1u);
}

TEST_F(ServiceStoreTest, AnEvictedMeshWhoseFileWasDamagedIsDataLossAndTheRestIsServed) {
  TwoMeshes two = StartWithTheFirstOfTwoEvicted();
  ASSERT_NE(two.server, nullptr);
  const std::string file = store_ / FileOf(two.evicted_id);
  absl::StatusOr<std::string> bytes = ReadFileBytes(file);
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  WriteBytes(file, bytes->substr(0, bytes->size() / 2));  // damaged after the server started

  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*two.server);
  absl::StatusOr<client::RemoteDistanceResult> lost =
      client->ComputeDistance(Request(two.evicted_id, DistanceMethod::kFastMarching));
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(lost.status().message()), HasSubstr(two.evicted_id));
  absl::StatusOr<TriangleMesh> geometry = client->GetMeshGeometry(two.evicted_id);
  ASSERT_FALSE(geometry.ok());
  EXPECT_EQ(geometry.status().code(), absl::StatusCode::kDataLoss);

  absl::StatusOr<client::RemoteDistanceResult> served =
      client->ComputeDistance(Request(two.cached_id, DistanceMethod::kOpenBoundary));
  EXPECT_TRUE(served.ok()) << served.status();
  EXPECT_EQ(two.server->stats().store_reloads, 0u);
}

TEST_F(ServiceStoreTest, TemporaryFilesOfAnInterruptedWriteAreRemovedOnStart) {
  const TriangleMesh mesh = MakeHoledGrid(10);
  const std::string id = MeshId::Of(mesh).str();
  const std::string bytes = EncodeStoredMesh("kept", mesh);
  WriteBytes(store_ / FileOf(id), bytes);
  const std::string temp = store_ / (std::string(MeshStore::kTempPrefix) + id + "-123-0");
  WriteBytes(temp, bytes.substr(0, bytes.size() / 3));  // a write cut short by a crash

  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr);
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_EQ(server->store_report().temp_files_removed, 1u);
  EXPECT_EQ(server->store_report().loaded, 1u);
  EXPECT_EQ(server->store_report().skipped, 0u);
  EXPECT_THAT(events_.str(), HasSubstr("temp_files_removed=1"));
}

TEST_F(ServiceStoreTest, AStorePathThatIsAFileIsAClearStartError) {
  const std::string file = store_ / "plain-file";
  WriteBytes(file, "x");
  ServerOptions options;
  options.listen_address = "127.0.0.1:0";
  options.store_directory = file;
  absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(server.status().message()), HasSubstr(file));
}

// Whatever an upload is acknowledged with, the store can read back: a name of the largest
// accepted length survives a restart, and one byte more is refused before anything is stored.
TEST_F(ServiceStoreTest, TheLongestAcceptedNameSurvivesARestartAndALongerOneIsRefused) {
  const TriangleMesh mesh = MakeHoledGrid(10);
  const std::string longest(kMaxMeshNameBytes, 'n');
  {
    std::unique_ptr<GeodesicServer> server = StartOnStore();
    ASSERT_NE(server, nullptr);
    std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);
    absl::StatusOr<v1::MeshInfo> too_long =
        client->UploadMesh(analytic::MakeGrid(5, 5, 1.0), longest + "n");
    ASSERT_FALSE(too_long.ok()) << "a name of " << longest.size() + 1 << " bytes was acknowledged";
    EXPECT_EQ(too_long.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(too_long.status().message()),
                HasSubstr(absl::StrCat(kMaxMeshNameBytes + 1, " bytes")));
    EXPECT_FALSE(
        std::filesystem::exists(store_ / FileOf(MeshId::Of(analytic::MakeGrid(5, 5, 1.0)).str())));
    absl::StatusOr<v1::MeshInfo> stored = client->UploadMesh(mesh, longest);
    ASSERT_TRUE(stored.ok()) << stored.status();
  }
  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->store_report().loaded, 1u) << events_.str().substr(0, 2000);
  EXPECT_EQ(server->store_report().skipped, 0u);
  absl::StatusOr<v1::MeshInfo> info = ConnectTo(*server)->GetMeshInfo(MeshId::Of(mesh).str());
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), longest);
}

// Uploads could carry names of up to 1 MiB before names were limited to kMaxMeshNameBytes; a
// store written then still loads, with its names (kMaxStoredNameBytes), and the name counts in
// the cache's bytes.
TEST_F(ServiceStoreTest, AStoredNameLongerThanUploadsMayCarryNowStillLoads) {
  const TriangleMesh mesh = MakeHoledGrid(10);
  const std::string earlier(kMaxStoredNameBytes, 'e');
  WriteBytes(store_ / FileOf(MeshId::Of(mesh).str()), EncodeStoredMesh(earlier, mesh));
  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->store_report().loaded, 1u) << events_.str().substr(0, 2000);
  absl::StatusOr<v1::MeshInfo> info = ConnectTo(*server)->GetMeshInfo(MeshId::Of(mesh).str());
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), earlier);
  EXPECT_GE(server->stats().mesh_cache_bytes, 2 * earlier.size());
}

// A huge file under a mesh's name (here a sparse 64 GiB one) is skipped on its size, before any
// of it is read, with the usual skip line.
TEST_F(ServiceStoreTest, AFileLargerThanAnyAcceptedMeshIsSkippedWithoutReadingIt) {
  const TriangleMesh good = MakeHoledGrid(12);
  WriteBytes(store_ / FileOf(MeshId::Of(good).str()), EncodeStoredMesh("good", good));
  const std::string huge_id(32, 'a');
  {
    const int fd = ::open((store_ / FileOf(huge_id)).c_str(), O_WRONLY | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{64} << 30), 0);
    ::close(fd);
  }
  std::unique_ptr<GeodesicServer> server = StartOnStore();
  ASSERT_NE(server, nullptr) << "an oversized file must not stop the server";
  EXPECT_EQ(server->store_report().loaded, 1u);
  EXPECT_EQ(server->store_report().skipped, 1u);
  const std::vector<std::string> lines = LinesWith(events_.str(), "file=" + FileOf(huge_id) + " ");
  ASSERT_EQ(lines.size(), 1u) << events_.str();
  EXPECT_THAT(lines.front(), HasSubstr("event=store_skip"));
  EXPECT_THAT(lines.front(), HasSubstr(absl::StrCat(std::uint64_t{64} << 30, " bytes")));
}

// Neither a FIFO nor a directory under a mesh's name blocks or fails the start: both are skipped.
TEST_F(ServiceStoreTest, AFifoOrADirectoryInTheStoreIsSkippedWithoutBlockingTheStart) {
  const TriangleMesh good = MakeHoledGrid(12);
  WriteBytes(store_ / FileOf(MeshId::Of(good).str()), EncodeStoredMesh("good", good));
  const std::string fifo_id(32, 'b');
  const std::string directory_id(32, 'c');
  ASSERT_EQ(::mkfifo((store_ / FileOf(fifo_id)).c_str(), 0644), 0);
  std::filesystem::create_directory(store_ / FileOf(directory_id));
  std::future<std::unique_ptr<GeodesicServer>> started =
      std::async(std::launch::async, [this] { return StartOnStore(); });
  if (started.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
    ADD_FAILURE() << "the start blocks on the FIFO";
    // Unblock the reader (a writer that closes at once gives it end of file).
    const int writer = ::open((store_ / FileOf(fifo_id)).c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) ::close(writer);
  }
  std::unique_ptr<GeodesicServer> server = started.get();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->store_report().loaded, 1u);
  EXPECT_EQ(server->store_report().skipped, 2u);
  for (const std::string& id : {fifo_id, directory_id}) {
    const std::vector<std::string> lines = LinesWith(events_.str(), "file=" + FileOf(id) + " ");
    ASSERT_EQ(lines.size(), 1u) << events_.str();
    EXPECT_THAT(lines.front(), HasSubstr("not a regular file"));
  }
}

// One server per store directory: a second one on the same directory is a clear start error
// (it would otherwise remove the first one's files in flight) and leaves the directory alone.
TEST_F(ServiceStoreTest, ASecondServerOnTheSameStoreDirectoryFailsToStart) {
  std::unique_ptr<GeodesicServer> first = StartOnStore();
  ASSERT_NE(first, nullptr);
  // A write of the first server in flight (its temporary file).
  const std::string temp =
      store_ / (std::string(MeshStore::kTempPrefix) + std::string(32, 'a') + "-1-0");
  WriteBytes(temp, "partial");
  ServerOptions options;
  options.listen_address = "127.0.0.1:0";
  options.store_directory = store_.path();
  absl::StatusOr<std::unique_ptr<GeodesicServer>> second = GeodesicServer::Start(options);
  ASSERT_FALSE(second.ok()) << "two servers share " << store_.path();
  EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(
      std::string(second.status().message()),
      HasSubstr(absl::StrCat("store directory ", store_.path(), " is in use by another server")));
  EXPECT_TRUE(std::filesystem::exists(temp)) << "the second server removed the first's file";
  // Once the first server is gone, the directory can be used again.
  first.reset();
  EXPECT_NE(StartOnStore(), nullptr);
}

}  // namespace
}  // namespace geodesic::service
