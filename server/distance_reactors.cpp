#include "server/distance_reactors.h"

#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "proto/conversions.h"
#include "server/distance_request.h"
#include "server/reactor_support.h"

namespace geodesic::service {
namespace {

class ComputeDistanceReactor final : public StreamingWriteReactor<v1::DistanceChunk> {
 public:
  ComputeDistanceReactor(ServiceState& state, grpc::CallbackServerContext* context,
                         const v1::DistanceRequest& request)
      : StreamingWriteReactor(context, state.config.idle_timeout),
        state_(state),
        context_(context) {
    mesh_id_ = request.mesh_id().substr(0, 64);
    num_sources_ = static_cast<std::size_t>(request.sources_size());
    absl::StatusOr<ParsedDistanceRequest> parsed = ParseDistanceRequest(state_, request);
    if (!parsed.ok()) {
      FinishWith(parsed.status());
      return;
    }
    request_ = *std::move(parsed);
    state_.pool->Submit([this] { Run(); });
  }

  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    idle_.ClientActed();
    if (finished_) return;
    // A broken stream: the client went away or the call was cancelled.
    if (!ok) return FinishWith(cancellation_.BrokenStreamStatus());
    WriteNext();
  }

  void OnCancel() override { cancellation_.CancelFromGrpc(this); }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine("ComputeDistance", context_);
    line.Add("mesh", mesh_id_);
    line.Add("sources", num_sources_);
    line.Add("method", MethodName(request_.options.method));
    if (outcome_.has_value()) {
      line.Add("cache_hit", outcome_->reference_cache_hit);
      line.Add("compute_ms", outcome_->compute_ms);
    }
    line.Add("queue_ms", queue_ms_);
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 private:
  // On a worker.
  void Run() {
    queue_ms_ = MillisecondsSince(start_);
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    absl::StatusOr<DistanceOutcome> outcome = ComputeParsed(state_, request_, cancellation_);
    if (!outcome.ok()) return FinishWith(cancellation_.Translate(outcome.status()));
    outcome_ = *std::move(outcome);
    WriteNext();
  }

  void WriteNext() {
    next_offset_ = FillDistanceChunk(*outcome_, request_, queue_ms_, next_offset_, &chunk_);
    WriteChunk(next_offset_ == outcome_->answer.distance().size());
  }

  ServiceState& state_;
  grpc::CallbackServerContext* const context_;
  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  std::size_t num_sources_ = 0;

  ParsedDistanceRequest request_;
  std::optional<DistanceOutcome> outcome_;
  double queue_ms_ = 0;
  std::size_t next_offset_ = 0;
};

// ---------------------------------------------------------------------------------------------
// BatchCompute

class BatchComputeReactor final : public grpc::ServerWriteReactor<v1::BatchComputeChunk> {
 public:
  BatchComputeReactor(ServiceState& state, grpc::CallbackServerContext* context,
                      const v1::BatchComputeRequest& request)
      : state_(state),
        context_(context),
        cancellation_(context),
        idle_(context, state.config.idle_timeout,
              IdleTimeoutStatus("the client read nothing", state.config.idle_timeout),
              &cancellation_),
        results_in_flight_limit_(2 * static_cast<std::size_t>(state.pool->num_threads())) {
    const std::size_t n = static_cast<std::size_t>(request.requests_size());
    num_requests_ = n;
    if (n == 0) {
      FinishNow(absl::InvalidArgumentError("batch has no requests"));
      return;
    }
    if (n > state_.config.limits.max_batch_requests) {
      FinishNow(absl::ResourceExhaustedError(
          absl::StrCat("batch has ", n, " requests; the server accepts at most ",
                       state_.config.limits.max_batch_requests)));
      return;
    }
    items_.resize(n);
    std::vector<std::size_t> to_run;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      remaining_ = n;
      for (std::size_t i = 0; i < n; ++i) {
        absl::StatusOr<ParsedDistanceRequest> parsed =
            ParseDistanceRequest(state_, request.requests(static_cast<int>(i)));
        if (!parsed.ok()) {
          items_[i].status = parsed.status();
          ready_.push_back(i);
        } else {
          items_[i].request = *std::move(parsed);
          not_started_.push_back(i);
        }
      }
      to_run = StartItemsLocked();
    }
    Submit(to_run);
    Pump();
  }

  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    idle_.ClientActed();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writing_ = false;
      if (!ok && !failed_.has_value()) {
        failed_ = cancellation_.BrokenStreamStatus();
        cancellation_.Cancel();  // stop the items still computing
      }
    }
    Pump();
  }

  void OnCancel() override { cancellation_.CancelFromGrpc(this); }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine("BatchCompute", context_);
    line.Add("requests", num_requests_);
    line.Add("failed_requests", failed_items_);
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 private:
  struct Item {
    ParsedDistanceRequest request;
    absl::Status status;
    std::optional<DistanceOutcome> outcome;
    double queue_ms = 0;
    std::size_t next_offset = 0;
    bool started = false;  // handed to a worker (a failed parse never is)
  };

  // The items to hand to workers now: results not yet fully written (computing, or computed
  // and waiting for the client) are at most results_in_flight_limit_, so a client that reads
  // slowly, or not at all, holds that many results in server memory, not the whole batch.
  std::vector<std::size_t> StartItemsLocked() {
    std::vector<std::size_t> start;
    while (!failed_.has_value() && !not_started_.empty() &&
           results_in_flight_ < results_in_flight_limit_) {
      const std::size_t i = not_started_.front();
      not_started_.pop_front();
      items_[i].started = true;
      ++results_in_flight_;
      ++tasks_outstanding_;
      start.push_back(i);
    }
    return start;
  }

  void Submit(const std::vector<std::size_t>& items) {
    for (std::size_t i : items) state_.pool->Submit([this, i] { Run(i); });
  }

  // On a worker. Items run independently; a stop request ends each at its next poll.
  void Run(std::size_t i) {
    Item& item = items_[i];
    item.queue_ms = MillisecondsSince(start_);
    if (cancellation_.ShouldStop()) {
      item.status = cancellation_.StopStatus();
    } else {
      absl::StatusOr<DistanceOutcome> outcome = ComputeParsed(state_, item.request, cancellation_);
      if (outcome.ok()) {
        item.outcome = *std::move(outcome);
      } else {
        item.status = cancellation_.Translate(outcome.status());
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.push_back(i);
      --tasks_outstanding_;
    }
    Pump();
  }

  // Starts the next write, or finishes the call, if that is due, and hands the items a written
  // result made room for to workers. Decisions are made under the lock; gRPC and the pool are
  // called outside it.
  void Pump() {
    enum class Action { kNone, kWrite, kFinish } action = Action::kNone;
    absl::Status finish_status;
    std::vector<std::size_t> to_run;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (writing_ || finished_) return;
      if (failed_.has_value()) {
        // Finish only once no worker task can touch the reactor any more.
        if (tasks_outstanding_ == 0) {
          action = Action::kFinish;
          finish_status = *failed_;
        }
      } else if (!ready_.empty()) {
        FillNextChunkLocked();
        to_run = StartItemsLocked();
        writing_ = true;
        action = Action::kWrite;
      } else if (remaining_ == 0) {
        action = Action::kFinish;
      }
      if (action == Action::kFinish) {
        finished_ = true;
        status_ = finish_status;
      }
    }
    Submit(to_run);
    if (action == Action::kNone) return;
    if (action == Action::kWrite) idle_.WaitForClient();
    BeforeHandingToGrpc(this);
    if (action == Action::kWrite) StartWrite(&chunk_);
    if (action == Action::kFinish) Finish(ToGrpcStatus(finish_status));
  }

  void FillNextChunkLocked() {
    const std::size_t i = ready_.front();
    Item& item = items_[i];
    chunk_.Clear();
    chunk_.set_request_index(static_cast<std::uint32_t>(i));
    bool done = true;
    if (item.outcome.has_value()) {
      item.next_offset = FillDistanceChunk(*item.outcome, item.request, item.queue_ms,
                                           item.next_offset, chunk_.mutable_chunk());
      done = item.next_offset == item.outcome->answer.distance().size();
    } else {
      ++failed_items_;
    }
    if (done) {
      chunk_.set_done(true);
      chunk_.set_status_code(static_cast<int>(item.status.code()));
      chunk_.set_status_message(std::string(item.status.message()));
      item.outcome.reset();  // its values are in chunk_ or already sent
      ready_.pop_front();
      --remaining_;
      // Its last chunk is in chunk_: the next result may start (chunk_ is one message at most).
      if (item.started) --results_in_flight_;
    }
  }

  void FinishNow(const absl::Status& status) {
    finished_ = true;
    status_ = status;
    BeforeHandingToGrpc(this);
    Finish(ToGrpcStatus(status));
  }

  ServiceState& state_;
  grpc::CallbackServerContext* const context_;
  CallCancellation cancellation_;
  IdleTimer idle_;
  const Clock::time_point start_ = Clock::now();
  std::size_t num_requests_ = 0;
  // Twice the workers: every worker computing an item, with one more result per worker ready
  // for the stream.
  const std::size_t results_in_flight_limit_;

  std::vector<Item> items_;  // sized once; each item touched by one task, then under the lock
  std::mutex mutex_;
  std::deque<std::size_t> not_started_;  // parsed items not yet handed to a worker, in order
  std::deque<std::size_t> ready_;        // items computed (or failed) and not fully written
  std::size_t remaining_ = 0;            // items not fully written
  std::size_t results_in_flight_ = 0;    // started items not fully written
  std::size_t tasks_outstanding_ = 0;
  std::size_t failed_items_ = 0;
  bool writing_ = false;
  bool finished_ = false;
  std::optional<absl::Status> failed_;
  v1::BatchComputeChunk chunk_;
  absl::Status status_;
};

}  // namespace

grpc::ServerWriteReactor<v1::DistanceChunk>* StartComputeDistance(
    ServiceState& state, grpc::CallbackServerContext* context, const v1::DistanceRequest& request) {
  return new ComputeDistanceReactor(state, context, request);
}

grpc::ServerWriteReactor<v1::BatchComputeChunk>* StartBatchCompute(
    ServiceState& state, grpc::CallbackServerContext* context,
    const v1::BatchComputeRequest& request) {
  return new BatchComputeReactor(state, context, request);
}

}  // namespace geodesic::service
