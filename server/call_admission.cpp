#include "server/call_admission.h"

#include <optional>

#include "common/auth_token.h"

namespace geodesic::service {

absl::Status Authenticate(const ServiceState& state, const grpc::CallbackServerContext* context) {
  if (state.config.auth_token.empty()) return absl::OkStatus();
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find(kAuthorizationMetadataKey);
  std::optional<std::string_view> authorization;
  if (it != metadata.end()) authorization = std::string_view(it->second.data(), it->second.size());
  return CheckBearerAuthorization(authorization, state.config.auth_token);
}

void FinishUnary(ServiceState& state, grpc::CallbackServerContext* context,
                 grpc::ServerUnaryReactor* reactor, std::string_view rpc, std::string_view mesh_id,
                 Clock::time_point start, const absl::Status& status) {
  RequestLog::Line line = StartCallLine(rpc, context);
  if (!mesh_id.empty()) line.Add("mesh", mesh_id.substr(0, 64));
  WriteCallLine(state.log, line, start, status);
  reactor->Finish(ToGrpcStatus(status));
}

bool AdmitUnary(ServiceState& state, grpc::CallbackServerContext* context,
                grpc::ServerUnaryReactor* reactor, std::string_view rpc, Clock::time_point start) {
  const absl::Status status = Authenticate(state, context);
  if (!status.ok()) FinishUnary(state, context, reactor, rpc, "", start, status);
  return status.ok();
}

}  // namespace geodesic::service
