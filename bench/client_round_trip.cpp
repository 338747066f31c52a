// The C++ client's round trip against a running server, for comparisons with other clients
// (bench/python_client_bench.py) in the same run:
//
//   client_round_trip --server ADDR --mesh-id ID --sources V,V,... [--method fmm|open-boundary]
//
// Connects, sends one warm-up query (the first call opens the channel), then one query per
// source in order, each for the whole field, and prints one line per query: "round_trip_ms X".
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "client/geodesic_client.h"

namespace {

int Usage(const std::string& message) {
  std::cerr << "client_round_trip: " << message
            << "\nusage: client_round_trip --server ADDR --mesh-id ID --sources V,V,... "
               "[--method fmm|open-boundary]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server, mesh_id, method = "open-boundary";
  std::vector<geodesic::VertexId> sources;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--server") {
      server = value;
    } else if (flag == "--mesh-id") {
      mesh_id = value;
    } else if (flag == "--method") {
      method = value;
    } else if (flag == "--sources") {
      for (const absl::string_view text : absl::StrSplit(value, ',')) {
        std::uint32_t v = 0;
        if (!absl::SimpleAtoi(text, &v)) return Usage("bad source '" + std::string(text) + "'");
        sources.push_back(v);
      }
    } else {
      return Usage("unknown flag " + flag);
    }
  }
  if (server.empty() || mesh_id.empty() || sources.empty()) return Usage("missing flags");
  if (method != "fmm" && method != "open-boundary") return Usage("bad --method " + method);

  std::unique_ptr<geodesic::client::GeodesicClient> client =
      geodesic::client::GeodesicClient::Connect(server);
  geodesic::client::RemoteDistanceRequest request;
  request.mesh_id = mesh_id;
  request.method = method == "fmm" ? geodesic::DistanceMethod::kFastMarching
                                   : geodesic::DistanceMethod::kOpenBoundary;
  request.sources = {geodesic::SurfacePoint::AtVertex(sources.front())};
  if (absl::Status warm = client->ComputeDistance(request).status(); !warm.ok()) {
    std::cerr << "client_round_trip: " << warm << "\n";
    return 1;
  }
  for (std::size_t i = 1; i < sources.size(); ++i) {
    request.sources = {geodesic::SurfacePoint::AtVertex(sources[i])};
    const auto start = std::chrono::steady_clock::now();
    const absl::StatusOr<geodesic::client::RemoteDistanceResult> result =
        client->ComputeDistance(request);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!result.ok()) {
      std::cerr << "client_round_trip: " << result.status() << "\n";
      return 1;
    }
    std::cout << "round_trip_ms " << ms << "\n";
  }
  return 0;
}
