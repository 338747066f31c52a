// What the service's reactors share: the ThreadSanitizer hand-over annotations, the call's
// cancellation state, and the base of the server-streaming reactors.
#pragma once

#include <atomic>
#include <chrono>
#include <string_view>
#include <utility>

#include "absl/status/status.h"
#include "core/execution_context.h"
#include "grpcpp/grpcpp.h"
#include "proto/conversions.h"
#include "server/idle_timer.h"
#include "server/request_log.h"
#include "server/service_state.h"
#include "server/tsan_annotations.h"

namespace geodesic::service {

using Clock = std::chrono::steady_clock;

inline double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Every call logs one line: it starts with the RPC and the peer, the reactor adds its own
// fields, and it ends with the call's duration and status.
inline RequestLog::Line StartCallLine(std::string_view rpc,
                                      const grpc::CallbackServerContext* context) {
  RequestLog::Line line("rpc", rpc);
  line.Add("peer", context->peer());
  return line;
}
inline void WriteCallLine(RequestLog* log, RequestLog::Line& line, Clock::time_point start,
                          const absl::Status& status) {
  line.Add("ms", MillisecondsSince(start));
  line.Status(status);
  log->Write(line);
}

// ThreadSanitizer and the callback API. gRPC runs a reactor's reactions on its own threads and
// our workers call into the reactor from theirs; gRPC orders the two, but inside libgrpc, which
// TSan does not see (Debian's build is not instrumented). Each reactor states those orderings
// with its own address as the token (server/tsan_annotations.h; nothing outside a TSan build):
//  - BeforeHandingToGrpc(this) just before StartRead, StartWrite, StartWriteAndFinish or
//    Finish: gRPC reports a read or write through OnReadDone / OnWriteDone only after the
//    StartRead / StartWrite that began it, and calls OnDone only after Finish;
//  - AfterGrpcCallsBack(this) first thing in OnReadDone, OnWriteDone and OnDone;
//  - BeforeHandingToGrpc(this) at the end of OnCancel: gRPC calls OnDone only after every other
//    reaction of the call, OnCancel included, has returned ("OnDone is called when all
//    operations associated with the RPC have completed and all other reactions have been
//    called"). OnCancel itself acquires nothing: it may run at any time, concurrently with
//    the other reactions and our workers, and touches only an atomic.
// Not covered, because no code of ours runs at those points: the message reads serialization
// makes inside StartWrite (after the release), the parse of a read message on the thread that
// completes it (before OnReadDone), and gRPC's replay on the handler thread of a write or Finish
// started before it bound the reactor. TSan reports those (docs/reliability.md).
// Built against TSan-instrumented gRPC (GEODESIC_TSAN_INSTRUMENTED_GRPC, scripts/sanitize.sh
// thread-service) both do nothing: TSan sees gRPC's own synchronisation there, so the orderings
// stated above are checked rather than assumed.
#ifdef GEODESIC_TSAN_INSTRUMENTED_GRPC
inline void BeforeHandingToGrpc(const void* reactor) { static_cast<void>(reactor); }
inline void AfterGrpcCallsBack(const void* reactor) { static_cast<void>(reactor); }
#else
inline void BeforeHandingToGrpc(const void* reactor) { GEODESIC_TSAN_RELEASE(reactor); }
inline void AfterGrpcCallsBack(const void* reactor) { GEODESIC_TSAN_ACQUIRE(reactor); }
#endif

// Whether a call should stop: set by OnCancel (client cancelled, connection lost, server
// shutting down past its drain deadline) or by the deadline passing. Polled by the marches.
class CallCancellation {
 public:
  explicit CallCancellation(const grpc::CallbackServerContext* context)
      : deadline_(context->deadline()) {}

  void Cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  // A reactor's OnCancel: flips the flag, then states the hand-over to gRPC (see above).
  void CancelFromGrpc(const void* reactor) {
    Cancel();
    BeforeHandingToGrpc(reactor);
  }
  // The idle timeout (server/idle_timer.h) stopped the call: the stop statuses are `status`.
  void StopForIdleness(absl::Status status) {
    idle_status_ = std::move(status);
    idle_.store(true, std::memory_order_release);
    Cancel();
  }
  bool DeadlinePassed() const { return std::chrono::system_clock::now() >= deadline_; }
  bool ShouldStop() const { return cancelled_.load(std::memory_order_relaxed) || DeadlinePassed(); }
  CancelCallback AsCallback() const {
    return [this] { return ShouldStop(); };
  }
  // The status to finish a stopped call with.
  absl::Status StopStatus() const {
    if (idle_.load(std::memory_order_acquire)) return idle_status_;
    if (DeadlinePassed())
      return absl::DeadlineExceededError("deadline exceeded; computation stopped");
    return absl::CancelledError("call cancelled; computation stopped");
  }
  // The status to finish a call whose stream broke: the stop, if there was one, or else the
  // client going away.
  absl::Status BrokenStreamStatus() const {
    if (ShouldStop()) return StopStatus();
    return absl::CancelledError("the client stopped reading the stream");
  }
  // The core reports any stop as Cancelled; say which one it was.
  absl::Status Translate(const absl::Status& status) const {
    if (status.code() == absl::StatusCode::kCancelled) return StopStatus();
    return status;
  }

 private:
  const std::chrono::system_clock::time_point deadline_;
  std::atomic<bool> cancelled_{false};
  std::atomic<bool> idle_{false};
  absl::Status idle_status_;  // written once, before idle_
};

// A server-streaming reactor that sends chunk_ repeatedly and remembers how the call ended, for
// its request log line. A write the client does not take up (it does not read, so flow control
// holds the message) for `idle_timeout` ends the call (IdleTimer). The derived reactor calls
// idle_.ClientActed() first thing in OnWriteDone and ends OnDone with idle_.Stop([this] { delete
// this; }).

template <typename Chunk>
class StreamingWriteReactor : public grpc::ServerWriteReactor<Chunk> {
 public:
  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    idle_.ClientActed();
    if (finished_) return;
    // A broken stream: the client went away or the call was cancelled.
    if (!ok) return FinishWith(cancellation_.BrokenStreamStatus());
    WriteNext();
  }

  void OnCancel() override { cancellation_.CancelFromGrpc(this); }

 protected:
  StreamingWriteReactor(ServiceState& state, grpc::CallbackServerContext* context)
      : state_(state),
        context_(context),
        cancellation_(context),
        idle_(context, state.config.idle_timeout,
              IdleTimeoutStatus("the client read nothing", state.config.idle_timeout),
              &cancellation_) {}

  // Fills chunk_ with the next chunk and sends it with WriteChunk.
  virtual void WriteNext() = 0;

  // Sends chunk_; after the last one the call finishes with OK.
  void WriteChunk(bool last) {
    idle_.WaitForClient();
    if (last) {
      status_ = absl::OkStatus();
      finished_ = true;
      BeforeHandingToGrpc(this);
      this->StartWriteAndFinish(&chunk_, grpc::WriteOptions(), grpc::Status::OK);
    } else {
      BeforeHandingToGrpc(this);
      this->StartWrite(&chunk_);
    }
  }

  void FinishWith(const absl::Status& status) {
    status_ = status;
    finished_ = true;
    BeforeHandingToGrpc(this);
    this->Finish(ToGrpcStatus(status));
  }

  ServiceState& state_;
  grpc::CallbackServerContext* const context_;
  CallCancellation cancellation_;
  IdleTimer idle_;
  Chunk chunk_;
  bool finished_ = false;
  absl::Status status_;
};

}  // namespace geodesic::service
