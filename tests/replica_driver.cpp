// The client side of scripts/test-replicas.sh: uploads meshes through a balancer and queries
// each of them over and over from several threads, under the client library's retry policy,
// checking every answer bit for bit against the same query computed here, in process. It runs
// until the file STOP appears in the work directory (and at least --min-rounds rounds are done),
// while the script kills and restarts replicas behind the balancer.
//
//   replica_driver --balancer HOST:PORT --work-dir DIR [--meshes N] [--threads T]
//                  [--min-rounds R]
//
// In DIR it writes `ids` (one "index mesh_id" line per mesh, once all are uploaded) and, after
// every round, `progress` ("rounds=R queries=Q failed=F mismatched=M retries=X reuploads=U",
// replaced atomically). Every failed or mismatched query is one line on stderr. Exit status 0
// when every query returned the local answer, 1 otherwise, 2 for a usage error.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/prepared_mesh.h"
#include "tests/analytic_meshes.h"

namespace {

using geodesic::DistanceMethod;
using geodesic::PreparedMesh;
using geodesic::SurfacePoint;
using geodesic::TriangleMesh;
using geodesic::Vec3;
using geodesic::client::GeodesicClient;
using geodesic::client::RemoteDistanceRequest;

// The sources every mesh is queried from, in turn: a few, so reference fields are computed on
// some calls and taken from a replica's cache on others.
constexpr geodesic::VertexId kSources[] = {0, 17, 205};

struct Flags {
  std::string balancer;
  std::string work_dir;
  int meshes = 20;
  int threads = 4;
  int min_rounds = 1;
};

bool ParseFlags(int argc, char** argv, Flags* flags) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string name = argv[i];
    const std::string value = argv[i + 1];
    if (name == "--balancer") {
      flags->balancer = value;
    } else if (name == "--work-dir") {
      flags->work_dir = value;
    } else if (name == "--meshes" && absl::SimpleAtoi(value, &flags->meshes) && flags->meshes > 0) {
    } else if (name == "--threads" && absl::SimpleAtoi(value, &flags->threads) &&
               flags->threads > 0) {
    } else if (name == "--min-rounds" && absl::SimpleAtoi(value, &flags->min_rounds)) {
    } else {
      return false;
    }
  }
  return argc % 2 == 1 && !flags->balancer.empty() && !flags->work_dir.empty();
}

// Mesh `index`: a grid with two holes whose size, place and resolution depend on the index, so
// every mesh has its own id.
TriangleMesh MakeMesh(int index) {
  const int n = 40 + index % 7 * 3;
  const TriangleMesh grid = geodesic::analytic::MakeGrid(n, n + index % 3, 1.0);
  const double shift = 0.02 * index;
  absl::StatusOr<geodesic::analytic::SubMesh> holed =
      geodesic::analytic::RemoveFacesWhere(grid, [&](const Vec3& c) {
        const auto in_disk = [&](double x, double y, double r) {
          return (c.x - x) * (c.x - x) + (c.y - y) * (c.y - y) < r * r;
        };
        return in_disk(0.3 + shift / 2, 0.5, 0.1) || in_disk(0.7, 0.25 + shift / 3, 0.07);
      });
  if (!holed.ok()) {
    std::cerr << "replica_driver: mesh " << index << ": " << holed.status() << "\n";
    std::exit(1);
  }
  return std::move(holed->mesh);
}

struct Mesh {
  std::shared_ptr<const PreparedMesh> local;
  std::string id;
  std::vector<std::vector<double>> expected;  // per source of kSources
};

RemoteDistanceRequest Request(const Mesh& mesh, std::size_t source) {
  RemoteDistanceRequest request;
  request.mesh_id = mesh.id;
  request.method = DistanceMethod::kOpenBoundary;
  request.sources = {SurfacePoint::AtVertex(kSources[source])};
  return request;
}

void WriteAtomically(const std::string& path, const std::string& text) {
  const std::string temp = path + ".tmp";
  std::ofstream(temp) << text;
  std::filesystem::rename(temp, path);
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  if (!ParseFlags(argc, argv, &flags)) {
    std::cerr << "usage: replica_driver --balancer HOST:PORT --work-dir DIR [--meshes N]\n"
                 "                      [--threads T] [--min-rounds R]\n";
    return 2;
  }

  std::vector<Mesh> meshes(flags.meshes);
  for (int i = 0; i < flags.meshes; ++i) {
    Mesh& mesh = meshes[i];
    mesh.local = PreparedMesh::Create(MakeMesh(i));
    mesh.id =
        geodesic::MeshId::OfArrays(mesh.local->mesh().positions(), mesh.local->mesh().triangles())
            .str();
    for (std::size_t s = 0; s < std::size(kSources); ++s) {
      geodesic::DistanceQuery query;
      const RemoteDistanceRequest request = Request(mesh, s);
      query.sources = request.sources;
      query.method = request.method;
      absl::StatusOr<geodesic::DistanceResult> result = mesh.local->Compute(query);
      if (!result.ok()) {
        std::cerr << "replica_driver: local query on mesh " << i << ": " << result.status() << "\n";
        return 1;
      }
      mesh.expected.push_back(std::move(result->distance));
    }
  }

  // Generous: a replica being killed or restarted is a few seconds of UNAVAILABLE at most.
  geodesic::client::ClientOptions options;
  options.retry.max_attempts = 8;
  options.retry.initial_backoff = absl::Milliseconds(100);
  options.retry.max_backoff = absl::Seconds(2);
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(flags.balancer, options);

  std::string ids;
  for (int i = 0; i < flags.meshes; ++i) {
    absl::StatusOr<geodesic::v1::MeshInfo> info =
        client->UploadMesh(meshes[i].local->mesh(), absl::StrCat("mesh-", i));
    if (!info.ok() || info->mesh_id() != meshes[i].id) {
      std::cerr << "replica_driver: upload of mesh " << i << ": "
                << (info.ok() ? "unexpected id " + info->mesh_id() : info.status().ToString())
                << "\n";
      return 1;
    }
    absl::StrAppend(&ids, i, " ", meshes[i].id, "\n");
  }
  WriteAtomically(flags.work_dir + "/ids", ids);

  std::atomic<std::uint64_t> queries{0}, failed{0}, mismatched{0};
  std::mutex log_mutex;
  const std::string stop_file = flags.work_dir + "/STOP";
  for (int round = 0;; ++round) {
    std::vector<std::thread> threads;
    for (int t = 0; t < flags.threads; ++t) {
      threads.emplace_back([&, t] {
        for (int i = t; i < flags.meshes; i += flags.threads) {
          const std::size_t source = (round + i) % std::size(kSources);
          absl::StatusOr<geodesic::client::RemoteDistanceResult> result =
              client->ComputeDistance(Request(meshes[i], source));
          queries.fetch_add(1);
          const std::vector<double>& expected = meshes[i].expected[source];
          std::string problem;
          if (!result.ok()) {
            failed.fetch_add(1);
            problem = absl::StrCat("failed: ", result.status().ToString());
          } else if (result->distance.size() != expected.size() ||
                     std::memcmp(result->distance.data(), expected.data(),
                                 expected.size() * sizeof(double)) != 0) {
            mismatched.fetch_add(1);
            problem = "differs from the local result";
          }
          if (!problem.empty()) {
            std::lock_guard<std::mutex> lock(log_mutex);
            std::cerr << "replica_driver: round " << round << " mesh " << i << " (" << meshes[i].id
                      << ") source " << kSources[source] << ": " << problem << "\n";
          }
        }
      });
    }
    for (std::thread& thread : threads) thread.join();
    const geodesic::client::RetryStats stats = client->retry_stats();
    const std::string progress =
        absl::StrCat("rounds=", round + 1, " queries=", queries.load(), " failed=", failed.load(),
                     " mismatched=", mismatched.load(), " retries=", stats.retries,
                     " reuploads=", stats.reuploads, "\n");
    WriteAtomically(flags.work_dir + "/progress", progress);
    if (round + 1 >= flags.min_rounds && std::filesystem::exists(stop_file)) {
      std::cout << progress;
      break;
    }
  }
  return failed.load() == 0 && mismatched.load() == 0 ? 0 : 1;
}
