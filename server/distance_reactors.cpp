#include "server/distance_reactors.h"

#include <algorithm>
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
      : StreamingWriteReactor(state, context) {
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
    state_.metrics.ObserveQueue(queue_ms_);
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    absl::StatusOr<DistanceOutcome> outcome = ComputeParsed(state_, request_, cancellation_);
    if (!outcome.ok()) return FinishWith(cancellation_.Translate(outcome.status()));
    outcome_ = *std::move(outcome);
    WriteNext();
  }

  void WriteNext() override {
    next_offset_ = FillDistanceChunk(*outcome_, request_, queue_ms_, next_offset_, &chunk_);
    WriteChunk(next_offset_ == outcome_->answer.distance().size());
  }

  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  std::size_t num_sources_ = 0;

  ParsedDistanceRequest request_;
  std::optional<DistanceOutcome> outcome_;
  double queue_ms_ = 0;
  std::size_t next_offset_ = 0;
};

// ---------------------------------------------------------------------------------------------
// BatchCompute and ComputeDistanceMatrix: items computed in parallel on the workers, each
// streamed (in one or more chunks) as soon as it is ready.

template <typename Message>
class ParallelItemsReactor : public grpc::ServerWriteReactor<Message> {
 public:
  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    idle_.ClientActed();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writing_ = false;
      if (!ok) FailLocked(cancellation_.BrokenStreamStatus());
    }
    Pump();
  }

  void OnCancel() override { cancellation_.CancelFromGrpc(this); }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine(call_name_, context_);
    AddToLogLine(line);
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 protected:
  struct Item {
    ParsedDistanceRequest request;
    absl::Status status;
    std::optional<DistanceOutcome> outcome;
    double queue_ms = 0;
    std::size_t next_offset = 0;
    bool started = false;  // handed to a worker (a failed parse never is)
  };

  ParallelItemsReactor(ServiceState& state, grpc::CallbackServerContext* context,
                       const char* call_name)
      : state_(state),
        context_(context),
        cancellation_(context),
        idle_(context, state.config.idle_timeout,
              IdleTimeoutStatus("the client read nothing", state.config.idle_timeout),
              &cancellation_),
        results_in_flight_limit_(2 * static_cast<std::size_t>(state.pool->num_threads())),
        call_name_(call_name) {}

  // Runs the items: those with a status already (failed at parsing) are streamed as they are;
  // the others are handed to workers as the in-flight bound allows (StartItemsLocked).
  void Start(std::vector<Item> items) {
    items_ = std::move(items);
    std::vector<std::size_t> to_run;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      remaining_ = items_.size();
      for (std::size_t i = 0; i < items_.size(); ++i) {
        if (items_[i].status.ok()) {
          not_started_.push_back(i);
        } else {
          ready_.push_back(i);
        }
      }
      to_run = StartItemsLocked();
    }
    Submit(to_run);
    Pump();
  }

  void FinishNow(const absl::Status& status) {
    finished_ = true;
    status_ = status;
    BeforeHandingToGrpc(this);
    this->Finish(ToGrpcStatus(status));
  }

  // Writes the next chunk of item `i` into `message`; returns true when it is the item's last.
  virtual bool FillChunk(std::size_t i, Item& item, Message* message) = 0;
  // Whether an item's error fails the whole call (a matrix) or is streamed as the item's
  // result (a batch).
  virtual bool ItemErrorFailsCall() const = 0;
  virtual void AddToLogLine(RequestLog::Line& line) = 0;

  ServiceState& state_;

 private:
  // On a worker. Items run independently; a stop request ends each at its next poll.
  void Run(std::size_t i) {
    Item& item = items_[i];
    item.queue_ms = MillisecondsSince(start_);
    state_.metrics.ObserveQueue(item.queue_ms);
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
    // Hands the item over and pumps in one step: once the lock is released, the reactor may
    // finish (and be deleted) on another thread, so this task must not touch it after that.
    Pump(i);
  }

  // Records the call's failure (the first one wins) and stops the items still computing.
  void FailLocked(const absl::Status& status) {
    if (failed_.has_value()) return;
    failed_ = status;
    cancellation_.Cancel();
  }

  // The items to hand to workers now: results not yet fully written (computing, or computed
  // and waiting for the client) are at most results_in_flight_limit_, so a client that reads
  // slowly, or not at all, holds that many results in server memory, not the whole call.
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

  // Takes the item a worker task has just computed (when given), starts the next write, or
  // finishes the call, if that is due, and submits the items the in-flight bound now has room for.
  // Decisions are made under the lock; gRPC and the pool are called outside it, and only by
  // the thread that decided to (a write in flight or a finished call keeps every other thread
  // away, so the reactor outlives the calls).
  void Pump(std::optional<std::size_t> computed = std::nullopt) {
    enum class Action { kNone, kWrite, kFinish } action = Action::kNone;
    absl::Status finish_status;
    std::vector<std::size_t> to_run;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (computed.has_value()) {
        --tasks_outstanding_;
        const absl::Status& status = items_[*computed].status;
        if (!status.ok() && ItemErrorFailsCall()) {
          FailLocked(status);
        } else {
          ready_.push_back(*computed);
        }
      }
      if (writing_ || finished_) return;
      if (failed_.has_value()) {
        // Finish only once no worker task can touch the reactor any more.
        if (tasks_outstanding_ == 0) {
          action = Action::kFinish;
          finish_status = *failed_;
        }
      } else if (!ready_.empty()) {
        FillNextChunkLocked();
        writing_ = true;
        action = Action::kWrite;
        to_run = StartItemsLocked();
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
    if (action == Action::kWrite) this->StartWrite(&message_);
    if (action == Action::kFinish) this->Finish(ToGrpcStatus(finish_status));
  }

  void FillNextChunkLocked() {
    const std::size_t i = ready_.front();
    Item& item = items_[i];
    message_.Clear();
    if (FillChunk(i, item, &message_)) {
      item.outcome.reset();  // its values are in message_ or already sent
      ready_.pop_front();
      --remaining_;
      // Its last chunk is in message_: the next result may start (one message at most).
      if (item.started) --results_in_flight_;
    }
  }

  grpc::CallbackServerContext* const context_;

 protected:
  CallCancellation cancellation_;

 private:
  IdleTimer idle_;
  // Twice the workers: every worker computing an item, with one more result per worker ready
  // for the stream.
  const std::size_t results_in_flight_limit_;
  const char* const call_name_;
  const Clock::time_point start_ = Clock::now();

  std::vector<Item> items_;  // sized once; each item touched by one task, then under the lock
  std::mutex mutex_;
  std::deque<std::size_t> not_started_;  // parsed items not yet handed to a worker, in order
  std::deque<std::size_t> ready_;        // items computed (or failed) and not fully written
  std::size_t remaining_ = 0;            // items not fully written
  std::size_t results_in_flight_ = 0;    // started items not fully written
  std::size_t tasks_outstanding_ = 0;
  bool writing_ = false;
  bool finished_ = false;
  std::optional<absl::Status> failed_;
  Message message_;
  absl::Status status_;
};

class BatchComputeReactor final : public ParallelItemsReactor<v1::BatchComputeChunk> {
 public:
  BatchComputeReactor(ServiceState& state, grpc::CallbackServerContext* context,
                      const v1::BatchComputeRequest& request)
      : ParallelItemsReactor(state, context, "BatchCompute") {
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
    std::vector<Item> items(n);
    for (std::size_t i = 0; i < n; ++i) {
      absl::StatusOr<ParsedDistanceRequest> parsed =
          ParseDistanceRequest(state_, request.requests(static_cast<int>(i)));
      if (!parsed.ok()) {
        items[i].status = parsed.status();
      } else {
        items[i].request = *std::move(parsed);
      }
    }
    Start(std::move(items));
  }

 private:
  bool FillChunk(std::size_t i, Item& item, v1::BatchComputeChunk* message) override {
    message->set_request_index(static_cast<std::uint32_t>(i));
    bool done = true;
    if (item.outcome.has_value()) {
      item.next_offset = FillDistanceChunk(*item.outcome, item.request, item.queue_ms,
                                           item.next_offset, message->mutable_chunk());
      done = item.next_offset == item.outcome->answer.distance().size();
    } else {
      ++failed_items_;
    }
    if (done) {
      message->set_done(true);
      message->set_status_code(static_cast<int>(item.status.code()));
      message->set_status_message(std::string(item.status.message()));
    }
    return done;
  }
  bool ItemErrorFailsCall() const override { return false; }
  void AddToLogLine(RequestLog::Line& line) override {
    line.Add("requests", num_requests_);
    line.Add("failed_requests", failed_items_);
  }

  std::size_t num_requests_ = 0;
  std::size_t failed_items_ = 0;  // under the base's lock
};

class DistanceMatrixReactor final : public ParallelItemsReactor<v1::DistanceMatrixChunk> {
 public:
  DistanceMatrixReactor(ServiceState& state, grpc::CallbackServerContext* context,
                        const v1::DistanceMatrixRequest& request)
      : ParallelItemsReactor(state, context, "ComputeDistanceMatrix") {
    mesh_id_ = request.request().mesh_id().substr(0, 64);
    num_rows_ = static_cast<std::size_t>(request.request().sources_size());
    num_columns_ = static_cast<std::size_t>(request.request().targets_size());
    absl::StatusOr<std::vector<ParsedDistanceRequest>> rows =
        ParseDistanceMatrixRequest(state_, request);
    if (!rows.ok()) {
      FinishNow(rows.status());
      return;
    }
    std::vector<Item> items(rows->size());
    for (std::size_t i = 0; i < items.size(); ++i) items[i].request = std::move((*rows)[i]);
    Start(std::move(items));
  }

 private:
  bool FillChunk(std::size_t i, Item& item, v1::DistanceMatrixChunk* message) override {
    message->set_row(static_cast<std::uint32_t>(i));
    item.next_offset = FillDistanceChunk(*item.outcome, item.request, item.queue_ms,
                                         item.next_offset, message->mutable_chunk());
    const bool done = item.next_offset == item.outcome->answer.distance().size();
    message->set_done(done);
    return done;
  }
  bool ItemErrorFailsCall() const override { return true; }
  void AddToLogLine(RequestLog::Line& line) override {
    line.Add("mesh", mesh_id_);
    line.Add("rows", num_rows_);
    line.Add("columns", num_columns_);
  }

  std::string mesh_id_;
  std::size_t num_rows_ = 0;
  std::size_t num_columns_ = 0;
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

grpc::ServerWriteReactor<v1::DistanceMatrixChunk>* StartComputeDistanceMatrix(
    ServiceState& state, grpc::CallbackServerContext* context,
    const v1::DistanceMatrixRequest& request) {
  return new DistanceMatrixReactor(state, context, request);
}

}  // namespace geodesic::service
