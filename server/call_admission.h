// Admission: the checks every call passes before its handler does any work (the bearer token),
// and the shapes a refused or a unary call finishes with. Each RPC of the service is one
// ServeUnary or AdmitStreaming call (geodesic_service.cpp).
#pragma once

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "grpcpp/grpcpp.h"
#include "server/reactor_support.h"
#include "server/service_state.h"

namespace geodesic::service {

// OK when the server needs no token or the call carries the right one. The token is compared
// in constant time and never copied into a message or a log line.
absl::Status Authenticate(const ServiceState& state, const grpc::CallbackServerContext* context);

// A streaming call refused before its handler ran: finishes at once and logs one line.
template <typename Reactor>
class RefusedCall final : public Reactor {
 public:
  RefusedCall(ServiceState& state, grpc::CallbackServerContext* context, std::string_view rpc,
              const absl::Status& status)
      : state_(state), context_(context), rpc_(rpc), status_(status) {
    BeforeHandingToGrpc(this);
    this->Finish(ToGrpcStatus(status));
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine(rpc_, context_);
    line.Status(status_);
    state_.log->Write(line);
    delete this;
  }

 private:
  ServiceState& state_;
  grpc::CallbackServerContext* const context_;
  const std::string rpc_;
  const absl::Status status_;
};

// A streaming RPC: `start()` builds its reactor once the call is authenticated (and may itself
// return a RefusedCall, for a limit of its own); an unauthenticated call is refused.
template <typename Reactor, typename Start>
Reactor* AdmitStreaming(ServiceState& state, grpc::CallbackServerContext* context,
                        std::string_view rpc, Start start) {
  if (absl::Status status = Authenticate(state, context); !status.ok()) {
    return new RefusedCall<Reactor>(state, context, rpc, status);
  }
  return start();
}

// Logs a unary call's line and finishes it on `reactor`, the one the handler returned
// (context->DefaultReactor() makes a new one at each call, so it is asked for once).
void FinishUnary(ServiceState& state, grpc::CallbackServerContext* context,
                 grpc::ServerUnaryReactor* reactor, std::string_view rpc, std::string_view mesh_id,
                 Clock::time_point start, const absl::Status& status);

// Whether a unary call passes admission (the token); when not, it has been logged and finished
// on `reactor`.
bool AdmitUnary(ServiceState& state, grpc::CallbackServerContext* context,
                grpc::ServerUnaryReactor* reactor, std::string_view rpc, Clock::time_point start);

// A unary RPC answered on the gRPC thread: `answer()` fills the response and returns the
// status, once the call is authenticated. `mesh_id` (from the request; may be empty) goes into
// the log line.
template <typename Answer>
grpc::ServerUnaryReactor* ServeUnary(ServiceState& state, grpc::CallbackServerContext* context,
                                     std::string_view rpc, std::string_view mesh_id,
                                     Answer answer) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (AdmitUnary(state, context, reactor, rpc, start)) {
    FinishUnary(state, context, reactor, rpc, mesh_id, start, answer());
  }
  return reactor;
}

// ServeUnary for an answer that may read a file: `answer()` runs on a worker, and the call is
// finished from there. `answer` must own (or point to) what it uses: it outlives this call.
template <typename Answer>
grpc::ServerUnaryReactor* ServeUnaryOnWorker(ServiceState& state,
                                             grpc::CallbackServerContext* context,
                                             std::string_view rpc, std::string_view mesh_id,
                                             Answer answer) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (AdmitUnary(state, context, reactor, rpc, start)) {
    state.pool->Submit([&state, context, reactor, rpc = std::string(rpc),
                        mesh_id = std::string(mesh_id), start,
                        answer = std::move(answer)]() mutable {
      FinishUnary(state, context, reactor, rpc, mesh_id, start, answer());
    });
  }
  return reactor;
}

}  // namespace geodesic::service
