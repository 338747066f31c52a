#include "server/idle_timer.h"

#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "grpc/grpc.h"
#include "server/reactor_support.h"

namespace geodesic::service {

absl::Status IdleTimeoutStatus(std::string_view what, std::chrono::milliseconds timeout) {
  return absl::DeadlineExceededError(absl::StrCat(std::string(what), " for ",
                                                  absl::FormatDuration(absl::FromChrono(timeout)),
                                                  " (--idle-timeout)"));
}

IdleTimer::IdleTimer(grpc::CallbackServerContext* context, std::chrono::milliseconds timeout,
                     absl::Status status, CallCancellation* cancellation)
    : context_(context),
      timeout_(timeout),
      status_(std::move(status)),
      cancellation_(cancellation) {}

void IdleTimer::WaitForClient() {
  if (timeout_.count() <= 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  waiting_ = true;
  waiting_since_ = Clock::now();
  if (!alarm_pending_ && !stopped_ && !stopped_call_) ArmLocked(waiting_since_ + timeout_);
}

void IdleTimer::ClientActed() {
  if (timeout_.count() <= 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  waiting_ = false;
}

void IdleTimer::Stop(std::function<void()> release) {
  grpc::Alarm* pending = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
    release_ = std::move(release);
    // Not re-armed from here on, and alive until this hold is released below.
    if (alarm_pending_) pending = alarm_.get();
  }
  // Outside the lock: a cancelled alarm's callback takes it.
  if (pending != nullptr) pending->Cancel();
  Release();
}

void IdleTimer::ArmLocked(Clock::time_point at) {
  holds_.fetch_add(1, std::memory_order_relaxed);
  alarm_pending_ = true;
  // A fresh alarm each time: this may run inside the previous alarm's callback, which gRPC keeps
  // alive until it returns.
  alarm_ = std::make_unique<grpc::Alarm>();
  alarm_->Set(
      std::chrono::system_clock::now() +
          std::chrono::duration_cast<std::chrono::system_clock::duration>(at - Clock::now()),
      [this](bool fired) { OnAlarm(fired); });
}

void IdleTimer::OnAlarm(bool fired) {
  grpc_call* call = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    alarm_pending_ = false;
    if (fired && waiting_ && !stopped_ && !stopped_call_) {
      if (Clock::now() - waiting_since_ >= timeout_) {
        stopped_call_ = true;
        cancellation_->StopForIdleness(status_);
        // OnDone has not run (Stop was not called), so the call is alive; the reference keeps
        // it so while it is cancelled outside the lock.
        call = context_->c_call();
        grpc_call_ref(call);
      } else {
        ArmLocked(waiting_since_ + timeout_);  // the wait began after this alarm was armed
      }
    }
  }
  if (call != nullptr) {
    // Outside the lock: the cancel may run the reactor's reactions on this thread. It sends the
    // status to the client at once, ahead of any message flow control holds back.
    const std::string message(status_.message());
    grpc_call_cancel_with_status(call, static_cast<grpc_status_code>(status_.code()),
                                 message.c_str(), nullptr);
    grpc_call_unref(call);
  }
  Release();
}

void IdleTimer::Release() {
  if (holds_.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
  std::function<void()> release = std::move(release_);
  release();  // deletes the reactor, and this timer with it
}

}  // namespace geodesic::service
