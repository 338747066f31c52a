// Ends a call whose client has gone quiet: an upload that sends nothing, a result stream the
// client does not read. Each of those holds server memory and, for uploads, one of the
// --max-concurrent-uploads slots, for as long as the client lets it.
//
// The reactor calls WaitForClient() when it starts a read or write that only the client can
// complete (StartRead of an upload; StartWrite of a result, which waits while the client does
// not read and flow control holds the message back) and ClientActed() when that completes. A
// wait that lasts the whole timeout stops the call: the call's CallCancellation records `status`
// (so the reactor finishes with it) and the call is cancelled with it, which ends the pending
// read or write and tells the client why.
//
// One grpc::Alarm at a time, armed when a wait starts and no alarm is pending, re-armed only when
// it fires before the wait is over: a read or write costs a lock and a clock read, not an alarm.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string_view>

#include "absl/status/status.h"
#include "grpcpp/alarm.h"
#include "grpcpp/grpcpp.h"

namespace geodesic::service {

class CallCancellation;  // server/reactor_support.h

// DEADLINE_EXCEEDED: "<what> for <timeout> (--idle-timeout)".
absl::Status IdleTimeoutStatus(std::string_view what, std::chrono::milliseconds timeout);

class IdleTimer {
 public:
  // A zero timeout never stops the call. `cancellation` must outlive the timer.
  IdleTimer(grpc::CallbackServerContext* context, std::chrono::milliseconds timeout,
            absl::Status status, CallCancellation* cancellation);
  IdleTimer(const IdleTimer&) = delete;
  IdleTimer& operator=(const IdleTimer&) = delete;

  void WaitForClient();
  void ClientActed();

  // From the reactor's OnDone: the timer stops the call no more, and `release` (the reactor's
  // `delete this`) runs now, or once a pending alarm's callback has returned (it uses the
  // reactor's timer).
  void Stop(std::function<void()> release);

 private:
  void ArmLocked(std::chrono::steady_clock::time_point at);
  void OnAlarm(bool fired);
  // Drops a hold on the reactor: the reactor's own until Stop, and one per pending alarm.
  void Release();

  grpc::CallbackServerContext* const context_;
  const std::chrono::milliseconds timeout_;
  const absl::Status status_;
  CallCancellation* const cancellation_;

  std::mutex mutex_;
  std::unique_ptr<grpc::Alarm> alarm_;
  bool alarm_pending_ = false;
  bool waiting_ = false;
  std::chrono::steady_clock::time_point waiting_since_;
  bool stopped_call_ = false;  // the timeout has passed once; the call is being cancelled
  bool stopped_ = false;       // Stop was called
  std::function<void()> release_;
  std::atomic<int> holds_{1};
};

}  // namespace geodesic::service
