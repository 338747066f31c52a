// What a GeodesicService is configured with: the cache budgets, the request limits and the
// bearer token (geodesic-server's flags of the same names).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "server/mesh_upload.h"

namespace geodesic::service {

// Request limits; exceeding one is RESOURCE_EXHAUSTED with the limit in the message. The
// defaults keep one request within a few GiB of server memory (a prepared 10M-vertex mesh
// takes about 3.3 GiB) and are raised by the geodesic-server flags of the same names.
struct ServiceLimits {
  UploadLimits upload_limits() const {
    return {.max_mesh_vertices = max_mesh_vertices,
            .max_mesh_faces = max_mesh_faces,
            .max_file_bytes =
                max_file_bytes != 0 ? max_file_bytes : DefaultMaxFileBytes(max_mesh_vertices)};
  }
  // What one upload may carry; the defaults are UploadLimits' (server/mesh_upload.h).
  std::uint64_t max_mesh_vertices = UploadLimits{}.max_mesh_vertices;  // --max-vertices
  std::uint64_t max_mesh_faces = UploadLimits{}.max_mesh_faces;        // --max-faces
  // --max-upload-bytes: bytes of one file upload; 0 derives it from max_mesh_vertices
  // (DefaultMaxFileBytes: 1 KiB per vertex, from 1 MiB to 4 GiB).
  std::uint64_t max_file_bytes = 0;
  std::size_t max_sources = 100'000;  // --max-sources, per request (and per batch item)
  std::size_t max_batch_requests = 1024;
  // Targets per request (and per matrix). A matrix's rows are bounded by max_sources; its
  // memory is not, by rows times targets, because only a few rows per worker are computed
  // ahead of the stream.
  std::size_t max_targets = 1'000'000;  // --max-targets
  // Uploads being received or prepared at once (--max-concurrent-uploads): each holds its whole
  // mesh in memory until it is stored, so this bounds upload memory. One more is refused at once.
  std::size_t max_concurrent_uploads = 4;
  // Distance values per streamed chunk when the request leaves it at 0 (1 MiB of doubles), and
  // the largest a request may ask for (keeps every message under gRPC's default 4 MiB limit).
  std::uint32_t default_values_per_chunk = 131072;
  std::uint32_t max_values_per_chunk = 393216;
  // --max-list-response-bytes: the serialized meshes of one ListMeshes response. A page stops
  // short of its page_size when the next mesh would pass it (a mesh's info grows with its name
  // and boundary loops), and a listing of every mesh (page_size 0) over it is refused, so
  // that no response trips a client's receive limit (gRPC's default is 4 MiB).
  std::size_t max_list_response_bytes = std::size_t{3} << 20;
};

struct ServiceConfig {
  std::size_t cache_bytes = std::size_t{4} << 30;            // mesh cache budget
  std::size_t reference_cache_bytes = std::size_t{1} << 30;  // reference-field cache budget
  // --max-result-bytes: computed results held for calls still streaming them (server/
  // result_budget.h); a result that would pass it fails with RESOURCE_EXHAUSTED.
  std::size_t result_bytes = std::size_t{1} << 30;
  ServiceLimits limits;
  // --idle-timeout: how long an upload may send nothing, and a result stream go unread, before
  // the call is ended with DEADLINE_EXCEEDED (server/idle_timer.h); zero never ends one.
  std::chrono::milliseconds idle_timeout{60'000};
  // When not empty, every GeodesicService call must carry "authorization: Bearer <token>"
  // with this token, or it fails with UNAUTHENTICATED (health and reflection stay open).
  std::string auth_token;
};

}  // namespace geodesic::service
