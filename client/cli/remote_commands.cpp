// The commands that run on a geodesic server (geodesic --server ADDR ...): upload, info, list,
// delete, health, compute. Flags and output formats follow the local commands; `compute`
// writes exactly the values a local `geodesic compute` of the same request writes.
#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "client/cli/arguments.h"
#include "client/cli/command_helpers.h"
#include "client/cli/commands.h"
#include "client/cli/matrix_command.h"
#include "client/cli/path_command.h"
#include "client/cli/progress.h"
#include "client/geodesic_client.h"
#include "core/field_io.h"
#include "core/mesh_io.h"
#include "core/path_io.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"

namespace geodesic::cli {
namespace {

// The mesh's boundary loops, listed or not (the server lists the longest 1024; one without
// num_boundary_loops lists all).
std::uint64_t LoopCount(const v1::MeshInfo& info) {
  return std::max<std::uint64_t>(info.num_boundary_loops(),
                                 static_cast<std::uint64_t>(info.boundary_loops_size()));
}

using client::GeodesicClient;

constexpr double kDefaultTimeoutSeconds = 300;

void AddTimeoutFlag(ArgumentParser& parser, double* seconds) {
  parser.AddDouble("--timeout", "S",
                   absl::StrFormat("give up after S seconds (default %g)", kDefaultTimeoutSeconds),
                   seconds);
}

// The client for --server (TLS and token as the global options say), or a usage error for a
// bad timeout or an unusable --tls-ca / --auth-token-file.
absl::StatusOr<std::unique_ptr<GeodesicClient>> MakeClient(const GlobalOptions& global,
                                                           double timeout_seconds) {
  if (!(timeout_seconds > 0) || timeout_seconds > 1e7) {
    return absl::InvalidArgumentError(
        absl::StrCat("bad value for --timeout: ", timeout_seconds, " is not a positive duration"));
  }
  client::ClientOptions options;
  options.timeout = absl::Seconds(timeout_seconds);
  if (global.tls_ca_file) {
    if (absl::Status status = client::UseTlsCaFile(*global.tls_ca_file, &options); !status.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("bad value for --tls-ca: ", status.message()));
    }
  }
  if (global.auth_token_file) {
    if (absl::Status status = client::UseAuthTokenFile(*global.auth_token_file, &options);
        !status.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("bad value for --auth-token-file: ", status.message()));
    }
  }
  return GeodesicClient::Connect(*global.server, options);
}

// A mesh id argument that cannot be one is a usage error, like a bad number.
absl::Status CheckMeshIdArgument(absl::string_view what, const std::string& id) {
  if (client::IsWellFormedMeshId(id)) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("bad value for ", what, ": '", id,
                   "' is not a mesh id (32 lower-case hex digits, as printed by upload)"));
}

// The server's status, prefixed with where it came from when the server was unreachable.
int ReportRemoteFailure(absl::string_view command, const GlobalOptions& global,
                        const absl::Status& status) {
  if (status.code() == absl::StatusCode::kUnavailable ||
      status.code() == absl::StatusCode::kDeadlineExceeded) {
    return ReportFailure(
        command, absl::Status(status.code(),
                              absl::StrCat("server ", *global.server, ": ", status.message())));
  }
  return ReportFailure(command, status);
}

std::string JsonVec3(const v1::Vec3& v) {
  return absl::StrCat("[", JsonNumber(v.x()), ", ", JsonNumber(v.y()), ", ", JsonNumber(v.z()),
                      "]");
}

double Diagonal(const v1::MeshInfo& info) {
  const v1::Vec3& a = info.bounding_box_min();
  const v1::Vec3& b = info.bounding_box_max();
  return Distance({a.x(), a.y(), a.z()}, {b.x(), b.y(), b.z()});
}

// ----------------------------------------------------------------------------------- upload --

constexpr absl::string_view kUpload = "geodesic upload";

int RunUpload(const GlobalOptions& global, std::span<const std::string> args) {
  std::string mesh_path, name;
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(
      std::string(kUpload), "MESH [--name NAME]",
      "Reads a mesh file (as the local commands do) and uploads it to the server, which\n"
      "validates it, analyses its boundary and keeps it for queries. The mesh id is derived\n"
      "from the mesh's content: uploading the same mesh again returns the same id and stores\n"
      "nothing new. The id is the last line printed.");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  parser.AddString("--name", "NAME", "label shown by info and list (default: the file name)",
                   &name);
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kUpload, args)) return *exit;
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kUpload, client.status(), parser.UsageLine());
  if (name.empty()) name = mesh_path.substr(mesh_path.find_last_of('/') + 1);

  // Read here, as the local commands read meshes: a malformed file fails with the same message,
  // and the upload carries the content id a hashing load balancer routes on.
  absl::StatusOr<TriangleMesh> mesh;
  {
    ProgressLine progress(absl::StrCat("loading mesh ", mesh_path));
    mesh = LoadMesh(mesh_path);
  }
  if (!mesh.ok()) return ReportFailure(kUpload, mesh.status());
  absl::StatusOr<v1::MeshInfo> info;
  {
    ProgressLine progress(absl::StrCat("uploading ", mesh_path));
    info = (*client)->UploadMesh(*mesh, name);
  }
  if (!info.ok()) return ReportRemoteFailure(kUpload, global, info.status());
  std::string out;
  absl::StrAppendFormat(&out, "uploaded: %s\n", mesh_path);
  absl::StrAppendFormat(&out, "vertices: %d, faces: %d, boundary loops: %d\n", info->num_vertices(),
                        info->num_faces(), LoopCount(*info));
  if (info->already_stored()) {
    absl::StrAppend(&out, "stored: already on the server (nothing new stored)\n");
  } else {
    absl::StrAppendFormat(&out, "stored: %d bytes\n", info->memory_bytes());
  }
  absl::StrAppend(&out, info->mesh_id(), "\n");  // scripts read the last line
  std::cout << out;
  return kExitSuccess;
}

// ------------------------------------------------------------------------------------- info --

constexpr absl::string_view kInfo = "geodesic info";

void PrintInfoText(const v1::MeshInfo& info) {
  constexpr int kLoopsListed = 20;  // as the local command
  const v1::Vec3& lo = info.bounding_box_min();
  const v1::Vec3& hi = info.bounding_box_max();
  std::string out;
  absl::StrAppendFormat(&out, "mesh: %s\n", info.mesh_id());
  absl::StrAppendFormat(&out, "vertices: %d (%d isolated)\n", info.num_vertices(),
                        info.num_isolated_vertices());
  absl::StrAppendFormat(&out, "faces: %d\n", info.num_faces());
  absl::StrAppendFormat(&out, "edges: %d\n", info.num_edges());
  absl::StrAppendFormat(&out, "components: %d\n", info.num_components());
  absl::StrAppendFormat(&out, "euler characteristic: %d\n", info.euler_characteristic());
  absl::StrAppendFormat(&out, "genus: %d\n", info.genus());
  absl::StrAppend(&out, "orientable: ",
                  !info.nonorientable()
                      ? std::string("yes")
                      : absl::StrCat("no (non-orientable genus ", info.nonorientable_genus(), ")"),
                  "\n");
  absl::StrAppendFormat(&out, "watertight: %s\n", info.watertight() ? "yes" : "no");
  absl::StrAppendFormat(&out, "boundary loops: %d\n", LoopCount(info));
  for (int i = 0; i < info.boundary_loops_size() && i < kLoopsListed; ++i) {
    absl::StrAppendFormat(&out, "  loop %d: %d vertices, perimeter %.6g\n", i,
                          info.boundary_loops(i).num_vertices(),
                          info.boundary_loops(i).perimeter());
  }
  if (LoopCount(info) > kLoopsListed) {
    absl::StrAppendFormat(&out, "  ... %d more (see --json)\n", LoopCount(info) - kLoopsListed);
  }
  absl::StrAppendFormat(&out,
                        "bounding box: (%.6g, %.6g, %.6g) - (%.6g, %.6g, %.6g), diagonal %.6g\n",
                        lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), Diagonal(info));
  absl::StrAppendFormat(&out, "mean edge length: %.6g\n", info.mean_edge_length());
  absl::StrAppendFormat(&out, "total area: %.6g\n", info.total_area());
  absl::StrAppendFormat(&out, "name: %s\n", info.name());
  absl::StrAppendFormat(&out, "server memory: %d bytes\n", info.memory_bytes());
  std::cout << out;
}

void PrintInfoJson(const v1::MeshInfo& info) {
  std::string out = "{\n";
  absl::StrAppend(&out, "  \"mesh\": ", JsonString(info.mesh_id()), ",\n");
  absl::StrAppend(&out, "  \"num_vertices\": ", info.num_vertices(), ",\n");
  absl::StrAppend(&out, "  \"num_faces\": ", info.num_faces(), ",\n");
  absl::StrAppend(&out, "  \"num_edges\": ", info.num_edges(), ",\n");
  absl::StrAppend(&out, "  \"num_isolated_vertices\": ", info.num_isolated_vertices(), ",\n");
  absl::StrAppend(&out, "  \"num_components\": ", info.num_components(), ",\n");
  absl::StrAppend(&out, "  \"euler_characteristic\": ", info.euler_characteristic(), ",\n");
  absl::StrAppend(&out, "  \"genus\": ", info.genus(), ",\n");
  absl::StrAppend(&out, "  \"orientable\": ", info.nonorientable() ? "false" : "true", ",\n");
  absl::StrAppend(&out, "  \"nonorientable_genus\": ", info.nonorientable_genus(), ",\n");
  absl::StrAppend(&out, "  \"watertight\": ", info.watertight() ? "true" : "false", ",\n");
  absl::StrAppend(&out, "  \"num_boundary_loops\": ", LoopCount(info), ",\n");
  absl::StrAppend(&out, "  \"boundary_loops\": [");
  for (int i = 0; i < info.boundary_loops_size(); ++i) {
    absl::StrAppend(&out, i == 0 ? "\n" : ",\n",
                    "    {\"num_vertices\": ", info.boundary_loops(i).num_vertices(),
                    ", \"perimeter\": ", JsonNumber(info.boundary_loops(i).perimeter()), "}");
  }
  absl::StrAppend(&out, info.boundary_loops_size() == 0 ? "],\n" : "\n  ],\n");
  absl::StrAppend(&out, "  \"bounding_box\": {\"min\": ", JsonVec3(info.bounding_box_min()),
                  ", \"max\": ", JsonVec3(info.bounding_box_max()),
                  ", \"diagonal\": ", JsonNumber(Diagonal(info)), "},\n");
  absl::StrAppend(&out, "  \"mean_edge_length\": ", JsonNumber(info.mean_edge_length()), ",\n");
  absl::StrAppend(&out, "  \"total_area\": ", JsonNumber(info.total_area()), ",\n");
  absl::StrAppend(&out, "  \"name\": ", JsonString(info.name()), ",\n");
  absl::StrAppend(&out, "  \"memory_bytes\": ", info.memory_bytes(), "\n");
  out += "}\n";
  std::cout << out;
}

int RunInfo(const GlobalOptions& global, std::span<const std::string> args) {
  std::string mesh_id;
  bool json = false;
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(std::string(kInfo), "ID [--json]",
                        "Prints the boundary analysis of a mesh stored on the server, as the\n"
                        "local 'geodesic info' does, plus its name and the memory it uses there.");
  parser.AddPositional("ID", "mesh id (printed by upload)", &mesh_id);
  parser.AddSwitch("--json", "print one JSON object instead of text", &json);
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kInfo, args)) return *exit;
  if (absl::Status status = CheckMeshIdArgument("ID", mesh_id); !status.ok()) {
    return ReportUsageError(kInfo, status, parser.UsageLine());
  }
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kInfo, client.status(), parser.UsageLine());
  absl::StatusOr<v1::MeshInfo> info = (*client)->GetMeshInfo(mesh_id);
  if (!info.ok()) return ReportRemoteFailure(kInfo, global, info.status());
  if (json) {
    PrintInfoJson(*info);
  } else {
    PrintInfoText(*info);
  }
  return kExitSuccess;
}

// ------------------------------------------------------------------------------------- list --

constexpr absl::string_view kList = "geodesic list";

int RunList(const GlobalOptions& global, std::span<const std::string> args) {
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(std::string(kList), "",
                        "Lists the meshes stored on the server, in id order (fetched in pages):\n"
                        "one line per mesh with its id, sizes, boundary loops, memory and name,\n"
                        "then a line with the cache's use.");
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kList, args)) return *exit;
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kList, client.status(), parser.UsageLine());
  absl::StatusOr<v1::ListMeshesResponse> list = (*client)->ListAllMeshes();
  if (!list.ok()) return ReportRemoteFailure(kList, global, list.status());
  std::string out;
  for (const v1::MeshInfo& mesh : list->meshes()) {
    absl::StrAppendFormat(&out, "%s  vertices %d  faces %d  loops %d  bytes %d  %s\n",
                          mesh.mesh_id(), mesh.num_vertices(), mesh.num_faces(), LoopCount(mesh),
                          mesh.memory_bytes(), mesh.name());
  }
  absl::StrAppendFormat(&out, "%d meshes, %d of %d cache bytes used\n", list->meshes_size(),
                        list->cache_bytes_used(), list->cache_bytes_budget());
  std::cout << out;
  return kExitSuccess;
}

// ----------------------------------------------------------------------------------- delete --

constexpr absl::string_view kDelete = "geodesic delete";

int RunDelete(const GlobalOptions& global, std::span<const std::string> args) {
  std::string mesh_id;
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(std::string(kDelete), "ID",
                        "Removes a mesh and its cached reference fields from the server. Queries\n"
                        "already running on it finish normally.");
  parser.AddPositional("ID", "mesh id", &mesh_id);
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kDelete, args)) return *exit;
  if (absl::Status status = CheckMeshIdArgument("ID", mesh_id); !status.ok()) {
    return ReportUsageError(kDelete, status, parser.UsageLine());
  }
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kDelete, client.status(), parser.UsageLine());
  absl::StatusOr<std::uint64_t> freed = (*client)->DeleteMesh(mesh_id);
  if (!freed.ok()) return ReportRemoteFailure(kDelete, global, freed.status());
  std::cout << absl::StrFormat("deleted %s (freed %d bytes)\n", mesh_id, *freed);
  return kExitSuccess;
}

// ----------------------------------------------------------------------------------- health --

constexpr absl::string_view kHealth = "geodesic health";

int RunHealth(const GlobalOptions& global, std::span<const std::string> args) {
  std::string service;
  double timeout = 5;
  ArgumentParser parser(
      std::string(kHealth), "[--service NAME]",
      "Asks the server's grpc.health.v1 service and prints SERVING, NOT_SERVING or\n"
      "SERVICE_UNKNOWN. Exit status 0 only when serving, so it works as a container\n"
      "health check.");
  parser.AddString("--service", "NAME",
                   "service to ask about, e.g. geodesic.v1.GeodesicService (default: the server)",
                   &service);
  parser.AddDouble("--timeout", "S", "give up after S seconds (default 5)", &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kHealth, args)) return *exit;
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kHealth, client.status(), parser.UsageLine());
  absl::StatusOr<client::ServingStatus> status = (*client)->CheckHealth(service);
  if (!status.ok()) return ReportRemoteFailure(kHealth, global, status.status());
  std::cout << client::ServingStatusName(*status) << "\n";
  return *status == client::ServingStatus::kServing ? kExitSuccess : kExitFailure;
}

// ---------------------------------------------------------------------------------- compute --

constexpr absl::string_view kCompute = "geodesic compute";

int RunCompute(const GlobalOptions& global, std::span<const std::string> args) {
  std::string mesh_id;
  ComputeFlags flags;
  double timeout = kDefaultTimeoutSeconds;

  ArgumentParser parser(
      std::string(kCompute),
      "--mesh-id ID --source V [--source V ...] [--source-point F:b0,b1,b2]\n"
      "       --method fmm|open-boundary [--lambda L] [--max-distance D] --output FILE\n"
      "       [--shadow-output FILE] [--target V ...] [--target-point F:b0,b1,b2 ...]",
      "Computes the geodesic distance from the sources to every vertex of a mesh stored on\n"
      "the server and writes it to FILE in the format its extension names (.txt, .csv, .npy,\n"
      "or .ply, for which the mesh is fetched from the server). The values are exactly those\n"
      "of a local 'geodesic compute' of the same mesh and request. The server keeps the plain\n"
      "FMM reference field of recent source sets, so a lambda sweep or a switch of method on\n"
      "the same sources does not march it again; the summary says whether it did.\n"
      "--shadow-output writes one 0/1 per vertex, as the local command. With --target /\n"
      "--target-point, only the values at those points travel and are written, in order.");
  parser.AddString("--mesh-id", "ID", "mesh id (printed by upload)", &mesh_id, /*required=*/true);
  AddComputeFlags(parser, flags);
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kCompute, args)) return *exit;

  auto usage = [&](std::string message) {
    return ReportUsageError(kCompute, absl::InvalidArgumentError(message), parser.UsageLine());
  };
  if (absl::Status status = CheckMeshIdArgument("--mesh-id", mesh_id); !status.ok()) {
    return usage(std::string(status.message()));
  }
  absl::StatusOr<DistanceOptions> checked = CheckComputeFlags(flags);
  if (!checked.ok()) return usage(std::string(checked.status().message()));
  const bool write_ply =
      FieldFormatFromPath(flags.output_path).value_or(FieldFormat::kText) == FieldFormat::kPly;
  absl::StatusOr<std::unique_ptr<GeodesicClient>> connected = MakeClient(global, timeout);
  if (!connected.ok()) return usage(std::string(connected.status().message()));
  GeodesicClient& client = **connected;

  absl::StatusOr<v1::MeshInfo> info = client.GetMeshInfo(mesh_id);
  if (!info.ok()) return ReportRemoteFailure(kCompute, global, info.status());
  for (std::uint64_t v : flags.source_vertices) {
    if (v >= info->num_vertices()) {
      return ReportFailure(kCompute,
                           absl::InvalidArgumentError(absl::StrFormat(
                               "source vertex %d is out of range: the mesh has %d vertices", v,
                               info->num_vertices())));
    }
  }

  // Face points first, then vertices: the order the local command builds its sources in.
  client::RemoteDistanceRequest request;
  request.mesh_id = mesh_id;
  static_cast<DistanceOptions&>(request) = *checked;
  request.return_shadow = !flags.shadow_path.empty();
  request.sources = flags.face_points;
  for (std::uint64_t v : flags.source_vertices) {
    request.sources.push_back(SurfacePoint::AtVertex(static_cast<VertexId>(v)));
  }
  request.targets = flags.targets;

  const Clock::time_point start = Clock::now();
  absl::StatusOr<client::RemoteDistanceResult> result;
  {
    ProgressLine progress("computing on the server");
    result = client.ComputeDistance(request);
  }
  if (!result.ok()) return ReportRemoteFailure(kCompute, global, result.status());
  const double round_trip_ms = MillisecondsSince(start);

  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    std::optional<TriangleMesh> mesh;
    if (write_ply) {
      absl::StatusOr<TriangleMesh> fetched = client.GetMeshGeometry(mesh_id);
      if (!fetched.ok()) return ReportRemoteFailure(kCompute, global, fetched.status());
      mesh = *std::move(fetched);
    }
    if (absl::Status status =
            WriteField(flags.output_path, result->distance, mesh.has_value() ? &*mesh : nullptr,
                       flags.targets.empty() ? "vertex" : "target");
        !status.ok()) {
      return ReportFailure(kCompute, status);
    }
    if (!flags.shadow_path.empty()) {
      if (absl::Status status = WriteMask(flags.shadow_path, result->shadow); !status.ok()) {
        return ReportFailure(kCompute, status);
      }
    }
  }

  const std::string summary = FormatComputeSummary(
      {.options = *checked,
       .mesh = mesh_id,
       .num_vertices = info->num_vertices(),
       .num_faces = info->num_faces(),
       .time_line = absl::StrFormat(
           "time: server compute %.1f ms (reference field %s), queue %.1f ms, round trip %.1f ms",
           result->compute_ms, result->reference_cache_hit ? "from the server's cache" : "computed",
           result->queue_ms, round_trip_ms),
       .distance = result->distance,
       .unreached_count = result->unreached_count,
       .shadow_count = result->shadow_count,
       .corrected_count = result->corrected_count},
      flags);
  std::cout << summary;
  return kExitSuccess;
}

// A remote command on a stored mesh's sources and targets (matrix, path): its flags parsed and
// checked for `command`, a client connected, the request built. Holds the exit status instead
// when the command stops before calling the server (help shown or a usage error reported).
struct RemoteQuery {
  std::optional<int> exit;
  ComputeFlags flags;
  DistanceOptions options;
  std::unique_ptr<GeodesicClient> client;
  client::RemoteDistanceRequest request;
};
RemoteQuery ParseRemoteQuery(const GlobalOptions& global, std::span<const std::string> args,
                             absl::string_view name, ComputeCommand command,
                             const std::string& usage_line, const std::string& description) {
  RemoteQuery query;
  std::string mesh_id;
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(std::string(name), usage_line, description);
  parser.AddString("--mesh-id", "ID", "mesh id (printed by upload)", &mesh_id, /*required=*/true);
  AddComputeFlags(parser, query.flags, command);
  AddTimeoutFlag(parser, &timeout);
  if ((query.exit = ParseOrExit(parser, name, args))) return query;
  auto usage = [&](absl::string_view message) {
    query.exit = ReportUsageError(name, absl::InvalidArgumentError(message), parser.UsageLine());
    return std::move(query);
  };
  if (absl::Status status = CheckMeshIdArgument("--mesh-id", mesh_id); !status.ok()) {
    return usage(status.message());
  }
  absl::StatusOr<DistanceOptions> checked = CheckComputeFlags(query.flags, command);
  if (!checked.ok()) return usage(checked.status().message());
  absl::StatusOr<std::unique_ptr<GeodesicClient>> connected = MakeClient(global, timeout);
  if (!connected.ok()) return usage(connected.status().message());
  query.options = *checked;
  query.client = *std::move(connected);
  query.request.mesh_id = mesh_id;
  static_cast<DistanceOptions&>(query.request) = *checked;
  query.request.sources = query.flags.sources_in_order;
  query.request.targets = query.flags.targets;
  return query;
}

constexpr absl::string_view kMatrix = "geodesic matrix";

int RunRemoteMatrix(const GlobalOptions& global, std::span<const std::string> args) {
  RemoteQuery query = ParseRemoteQuery(
      global, args, kMatrix, ComputeCommand::kMatrix,
      "--mesh-id ID --source V ... [--source-point F:b0,b1,b2 ...]\n"
      "       --target V ... [--target-point F:b0,b1,b2 ...]\n"
      "       --method fmm|open-boundary [--lambda L] [--max-distance D] --output FILE",
      absl::StrCat(kMatrixDescription,
                   "\nOn the server, the rows run on its workers and stream back as each is "
                   "done."));
  if (query.exit) return *query.exit;
  const ComputeFlags& flags = query.flags;
  const std::string& mesh_id = query.request.mesh_id;
  const Clock::time_point start = Clock::now();
  absl::StatusOr<client::RemoteDistanceMatrix> matrix;
  {
    ProgressLine progress("computing on the server");
    matrix = query.client->ComputeDistanceMatrix(query.request);
  }
  if (!matrix.ok()) return ReportRemoteFailure(kMatrix, global, matrix.status());
  const double round_trip_ms = MillisecondsSince(start);
  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    if (absl::Status status =
            WriteMatrix(flags.output_path, matrix->rows, matrix->columns, matrix->values);
        !status.ok()) {
      return ReportFailure(kMatrix, status);
    }
  }
  std::cout << FormatMatrixSummary(
      query.options, mesh_id, matrix->rows, matrix->columns, matrix->values,
      absl::StrFormat("time: round trip %.1f ms", round_trip_ms), flags.output_path);
  return kExitSuccess;
}

// ------------------------------------------------------------------------------------- path --

constexpr absl::string_view kPath = "geodesic path";

int RunRemotePath(const GlobalOptions& global, std::span<const std::string> args) {
  RemoteQuery query = ParseRemoteQuery(
      global, args, kPath, ComputeCommand::kPath,
      "--mesh-id ID --source V ... [--source-point F:b0,b1,b2 ...]\n"
      "       --target V ... [--target-point F:b0,b1,b2 ...]\n"
      "       --method fmm|open-boundary [--lambda L] [--max-distance D] "
      "--output P.obj|P.csv|P.json",
      absl::StrCat(kPathDescription,
                   "\nOn the server, the field and the paths are computed on one of its "
                   "workers."));
  if (query.exit) return *query.exit;
  const ComputeFlags& flags = query.flags;
  const Clock::time_point start = Clock::now();
  absl::StatusOr<client::RemotePaths> paths;
  {
    ProgressLine progress("computing on the server");
    paths = query.client->ComputePaths(query.request);
  }
  if (!paths.ok()) return ReportRemoteFailure(kPath, global, paths.status());
  const double round_trip_ms = MillisecondsSince(start);
  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    if (absl::Status status = WritePaths(flags.output_path, paths->paths); !status.ok()) {
      return ReportFailure(kPath, status);
    }
  }
  std::cout << FormatPathSummary(
      query.options, query.request.mesh_id, paths->paths,
      absl::StrFormat("time: server compute %.1f ms (reference field %s), queue %.1f ms, round "
                      "trip %.1f ms",
                      paths->compute_ms,
                      paths->reference_cache_hit ? "from the server's cache" : "computed",
                      paths->queue_ms, round_trip_ms),
      flags.output_path);
  return kExitSuccess;
}

// ------------------------------------------------------------------------------------- fill --

constexpr absl::string_view kFill = "geodesic fill";

int RunFill(const GlobalOptions& global, std::span<const std::string> args) {
  std::string mesh_id, output_path;
  double timeout = kDefaultTimeoutSeconds;
  ArgumentParser parser(
      std::string(kFill), "--mesh-id ID --output OUT",
      "Writes a stored mesh with its holes filled, the surface the server's open-boundary\n"
      "queries march across, to OUT (format by extension: .obj .off .ply .stl): the mesh's\n"
      "vertices and faces first, in their order, then the fills'. The same mesh a local\n"
      "'geodesic fill' of the uploaded file writes. The server builds the fills on first need.");
  parser.AddString("--mesh-id", "ID", "mesh id (printed by upload)", &mesh_id, /*required=*/true);
  parser.AddString("--output", "OUT", "filled mesh output", &output_path, /*required=*/true);
  AddTimeoutFlag(parser, &timeout);
  if (std::optional<int> exit = ParseOrExit(parser, kFill, args)) return *exit;
  for (absl::Status status :
       {CheckMeshIdArgument("--mesh-id", mesh_id), CheckMeshOutputPath(output_path)}) {
    if (!status.ok()) return ReportUsageError(kFill, status, parser.UsageLine());
  }
  absl::StatusOr<std::unique_ptr<GeodesicClient>> client = MakeClient(global, timeout);
  if (!client.ok()) return ReportUsageError(kFill, client.status(), parser.UsageLine());
  absl::StatusOr<TriangleMesh> filled;
  {
    ProgressLine progress("filling holes on the server");
    filled = (*client)->GetMeshGeometry(mesh_id, {}, client::MeshGeometry::kFilled);
  }
  if (!filled.ok()) return ReportRemoteFailure(kFill, global, filled.status());
  {
    ProgressLine progress(absl::StrCat("writing ", output_path));
    if (absl::Status status = WriteMesh(*filled, output_path); !status.ok()) {
      return ReportFailure(kFill, status);
    }
  }
  std::cout << absl::StrFormat("filled mesh of %s: %d vertices, %d faces\nwrote %s\n", mesh_id,
                               filled->num_vertices(), filled->num_faces(), output_path);
  return kExitSuccess;
}

constexpr Command kRemoteCommands[] = {
    {"upload", "upload a mesh file; prints its content-derived id last", RunUpload},
    {"info", "print a stored mesh's boundary analysis", RunInfo},
    {"list", "list the stored meshes and the cache's use", RunList},
    {"delete", "remove a stored mesh", RunDelete},
    {"health", "check that the server is serving (exit 0) or not (exit 1)", RunHealth},
    {"compute", "compute geodesic distance on a stored mesh (--mesh-id ID)", RunCompute},
    {"fill", "write a stored mesh with its holes filled (--mesh-id ID)", RunFill},
    {"matrix", "distances from sources to targets on a stored mesh, as .npy or .csv",
     RunRemoteMatrix},
    {"path", "geodesic paths from targets to their nearest source on a stored mesh", RunRemotePath},
};

}  // namespace

std::span<const Command> RemoteCommands() { return kRemoteCommands; }

}  // namespace geodesic::cli
