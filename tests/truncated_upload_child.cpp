// The client of ServiceProcessTest's truncated-upload test: opens an UploadMesh stream, sends a
// file upload whose header declares no size (size_bytes = 0) and one message holding a complete,
// valid OBJ mesh, says "sent" on stdout, and then waits to be killed. It never half-closes the
// stream and never cancels it, so the server sees the stream end only because the process died.
//
//   truncated_upload_child ADDRESS SHIFT
//
// SHIFT moves the mesh along z, so every run uploads a different mesh (a different id).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: truncated_upload_child ADDRESS SHIFT\n");
    return 2;
  }
  const std::string z = argv[2];
  // A unit square of two triangles: valid on its own, so only the way the stream ended can
  // keep the server from storing it.
  const std::string obj = absl::StrCat("v 0 0 ", z, "\nv 1 0 ", z, "\nv 1 1 ", z, "\nv 0 1 ", z,
                                       "\nf 1 2 3\nf 1 3 4\n");

  std::unique_ptr<geodesic::v1::GeodesicService::Stub> stub =
      geodesic::v1::GeodesicService::NewStub(
          grpc::CreateChannel(argv[1], grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  geodesic::v1::MeshInfo info;
  std::unique_ptr<grpc::ClientWriter<geodesic::v1::MeshChunk>> writer =
      stub->UploadMesh(&context, &info);
  geodesic::v1::MeshChunk chunk;
  chunk.mutable_header()->mutable_file()->set_format("obj");  // size_bytes stays 0: unknown
  chunk.set_file_bytes(obj);
  if (!writer->Write(chunk)) return 1;
  std::printf("sent\n");
  std::fflush(stdout);
  for (;;) pause();  // until SIGKILL
}
