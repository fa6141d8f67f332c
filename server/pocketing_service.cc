// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/pocketing_service.h"

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/toolpath.h"
#include "server/auth_services.h"
#include "server/convert.h"
#include "server/internal/tsan_annotations.h"
#include "server/log_format.h"
#include "server/rpc_status.h"
#include "spdlog/spdlog.h"

#ifndef POCKETING_VERSION
#define POCKETING_VERSION "unknown"
#endif

namespace pocketing::server {
namespace {

static_assert(static_cast<size_t>(Scheme::kExact) + 1 == kSchemeCount &&
                  static_cast<size_t>(Scheme::kAxis) == 0,
              "ServiceStats::accepted_by_scheme is indexed by Scheme");

using Clock = std::chrono::steady_clock;
using Response = v1::GenerateToolpathResponse;

double SecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// StopReason is why a job was asked to stop; the first reason set wins.
enum class StopReason : int {
  kNone = 0,
  kClientCancelled,
  kDeadline,
  kClientStalled,
  kShutdown,
  kUnserializable,  // an event could not be serialized (beyond 2 GiB)
};

// Serialize writes `event` as the bytes of one stream message; false when
// protobuf cannot (a message beyond 2 GiB).
bool Serialize(const Response& event, grpc::ByteBuffer* out) {
  bool own_buffer = false;
  return grpc::SerializationTraits<Response>::Serialize(event, out, &own_buffer).ok();
}

const char* StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNRECOGNIZED";
  }
}

// LogSafe returns a label fit for one log line: control characters become
// '?', quotes and backslashes are escaped, at most 64 bytes are kept.
std::string LogSafe(std::string_view label) {
  std::string out;
  for (char c : label.substr(0, 64)) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += '?';
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else {
      out += c;
    }
  }
  if (label.size() > 64) out += "...";
  return out;
}

// LogLabel returns a label for a JSON log line: at most 64 bytes (JSON
// escaping is JsonFields' business).
std::string LogLabel(std::string_view label) {
  if (label.size() <= 64) return std::string(label);
  return std::string(label.substr(0, 64)) + "...";
}

}  // namespace

// ToolpathReactor is one GenerateToolpath call: its validation on the
// validation pool, then its job on the worker pool, and the stream between
// the job and the client.
//
// Threads: the constructor, OnWriteDone and OnCancel run on gRPC threads and
// never block (the constructor only queues the validation); Prepare runs on a
// validation thread; Run and Complete on a worker; Abandon on whichever thread
// took the job out of a queue; RequestStop on a draining thread. Everything
// shared is guarded by mu_, except the stop reason and queued_ (atomics).
//
// Lifetime: reference counted. gRPC holds one reference until OnDone, which
// follows Finish; the validation holds one while it is queued or running.
// Finish is only called once the job has ended (EndJob, after its last use by
// the worker pool), so the worker never sees a dead reactor either.
class PocketingService::ToolpathReactor final : public grpc::ServerWriteReactor<grpc::ByteBuffer>,
                                                public PoolJob {
 public:
  ToolpathReactor(PocketingService* service, grpc::CallbackServerContext* context,
                  const grpc::ByteBuffer* request)
      : service_(service),
        context_(context),
        request_bytes_(*request),  // shares gRPC's slices (no copy)
        job_id_(service->NextJobId()),
        prepare_task_(this) {
    service_->CallStarted();
    StatCounters& stats = service_->stats_;
    if (grpc::Status auth = service_->Authenticate(*context_, &client_); !auth.ok()) {
      ++stats.rejected_unauthenticated;
      if (JsonLogs()) {
        LogEvent(spdlog::level::info, JsonFields()
                                          .Str("event", "job_rejected")
                                          .Str("job", job_id_)
                                          .Str("status", "UNAUTHENTICATED")
                                          .Str("outcome", "unauthenticated")
                                          .Str("peer", context_->peer())
                                          .Str("message", auth.error_message()));
      } else {
        spdlog::info("job {} rejected status=UNAUTHENTICATED peer={}: {}", job_id_,
                     context_->peer(), auth.error_message());
      }
      EndJob(std::move(auth));
      return;
    }
    if (ClientLimiter* limiter = service_->options_.client_limiter;
        limiter != nullptr && service_->options_.tokens != nullptr) {
      uint32_t in_server = 0;
      if (!limiter->TryAdmit(client_, &in_server)) {
        ++stats.rejected_client_limit;
        service_->CountClient(client_.name, &ClientJobStats::client_limit);
        grpc::Status status = ClientLimit(in_server);
        if (JsonLogs()) {
          LogEvent(spdlog::level::info, JsonFields()
                                            .Str("event", "job_rejected")
                                            .Str("job", job_id_)
                                            .Str("status", "RESOURCE_EXHAUSTED")
                                            .Str("outcome", "client_limit")
                                            .Str("client", client_.name)
                                            .Str("peer", context_->peer())
                                            .Str("message", status.error_message()));
        } else {
          spdlog::info("job {} rejected status=RESOURCE_EXHAUSTED client={} peer={}: {}", job_id_,
                       client_.name, context_->peer(), status.error_message());
        }
        EndJob(std::move(status));
        return;
      }
      admitted_by_limiter_ = true;
    }
    if (service_->draining()) {
      ++stats.rejected_draining;
      EndJob(Draining());
      return;
    }
    // Fast path: do not validate what cannot be queued anyway.
    if (!service_->pool_->HasRoom()) {
      ++stats.rejected_queue_full;
      EndJob(QueueFull());
      return;
    }
    Ref();  // the validation's, released by PrepareTask::Complete or Abandon
    switch (service_->validators_->TrySubmit(&prepare_task_)) {
      case WorkerPool::SubmitResult::kAccepted:
        return;
      case WorkerPool::SubmitResult::kQueueFull:
        Unref();
        ++stats.rejected_queue_full;
        EndJob(ErrorInfoStatus(grpc::StatusCode::RESOURCE_EXHAUSTED,
                               "server busy: too many requests waiting for validation; retry "
                               "later",
                               "VALIDATION_QUEUE_FULL", {}));
        return;
      case WorkerPool::SubmitResult::kStopped:
        Unref();
        ++stats.rejected_draining;
        EndJob(Draining());
        return;
    }
  }

  // gRPC reactions.

  void OnWriteDone(bool ok) override {
    internal::CalledBackByGrpc(this);
    // A failed write means the call is over; OnCancel may come later than the
    // worker's next look at the stop flag, so record why now.
    if (!ok) SetStop(ClientGoneReason());
    std::unique_lock<std::mutex> lock(mu_);
    writing_ = false;
    if (ok) service_->stats_.bytes_streamed.fetch_add(in_flight_bytes_);
    if (!ok) BreakLocked();
    Pump(lock);
  }

  void OnCancel() override {
    internal::CalledBackByGrpc(this);
    SetStop(ClientGoneReason());
    {
      std::lock_guard<std::mutex> lock(mu_);
      BreakLocked();
    }
    // A queued job or validation never runs: Remove calls Abandon, which
    // finishes the call. A running one sees the stop flag; a finished one is
    // finishing already. (Dekker with FinishPrepare: the stop flag is set
    // before queued_ is read here, and queued_ set before the flag is read
    // there, so one of the two removes a job queued at this moment.)
    if (queued_.load()) {
      service_->pool_->Remove(this);
    } else {
      service_->validators_->Remove(&prepare_task_);
    }
  }

  void OnDone() override {
    internal::CalledBackByGrpc(this);
    Unref();
  }

  // Validation (on the validation pool).

  // Prepare validates and prepares the job (validation thread).
  void Prepare() {
    // Stands only if something below throws (the pool then drops the
    // exception and calls FinishPrepare).
    prepare_status_ = grpc::Status(grpc::StatusCode::INTERNAL, "validation ended without a result");
    if (StopRequested()) return;  // FinishPrepare ends the call
    // gRPC calls a raw method without a payload when the call ended before
    // its request had arrived (a short deadline on a large request, on a
    // busy server): that is the client's deadline, not a bad request. A live
    // call without a message (a client that half-closed sending nothing) is
    // a bad request.
    if (!request_bytes_.Valid()) {
      if (ClientGoneReason() == StopReason::kDeadline) {
        SetStop(StopReason::kDeadline);
        return;
      }
      prepare_status_ = grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                     "the call carried no GenerateToolpathRequest message");
      return;
    }
    v1::GenerateToolpathRequest request;
    const bool parsed = grpc::SerializationTraits<v1::GenerateToolpathRequest>::Deserialize(
                            &request_bytes_, &request)
                            .ok();
    request_bytes_.Clear();
    if (!parsed) {
      prepare_status_ = grpc::Status(
          grpc::StatusCode::INVALID_ARGUMENT,
          "the request is not a valid pocketing.v1.GenerateToolpathRequest message (binary "
          "protobuf; strings must be UTF-8, groups nested at most 100 deep)");
      return;
    }
    label_ = request.label();
    auto job = std::make_unique<PreparedJob>();
    prepare_status_ = PrepareJob(request, service_->options_.limits, job_id_, job.get());
    if (!prepare_status_.ok()) return;
    grid_ = job->grid;
    scheme_ = job->options.scheme;
    job_ = std::move(job);
  }

  // FinishPrepare queues a prepared job on the worker pool, or ends the call
  // (validation thread, after Prepare; releases the validation's reference).
  void FinishPrepare() {
    StatCounters& stats = service_->stats_;
    // gRPC tells us of a passed deadline by OnCancel, which may come after a
    // quick validation: check it here too, so that no job is queued (or run)
    // for a client that has already given up.
    StopIfDeadlinePassed();
    if (StopRequested()) {  // the client left (or a drain ended) meanwhile
      job_.reset();
      const grpc::Status status = StoppedBeforeStart();
      Count(status);
      EndJob(status);
      Unref();
      return;
    }
    const grpc::Status& status = prepare_status_;
    if (!status.ok()) {
      if (status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
        ++stats.rejected_invalid;
      } else if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
        ++stats.rejected_too_large;
      } else {
        ++stats.failed;
      }
      if (JsonLogs()) {
        LogEvent(spdlog::level::info,
                 JsonFields()
                     .Str("event", "job_rejected")
                     .Str("job", job_id_)
                     .Str("status", StatusCodeName(status.error_code()))
                     .Str("outcome", status.error_code() == grpc::StatusCode::INVALID_ARGUMENT
                                         ? "invalid_argument"
                                     : status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED
                                         ? "grid_too_large"
                                         : "failed")
                     .Str("client", client_.name)
                     .Str("label", LogLabel(label_))
                     .Str("peer", context_->peer())
                     .Str("message", status.error_message()));
      } else {
        spdlog::info("job {} rejected status={} client={} label=\"{}\" peer={}: {}", job_id_,
                     StatusCodeName(status.error_code()), client_.name, LogSafe(label_),
                     context_->peer(), status.error_message());
      }
      EndJob(status);
      Unref();
      return;
    }
    {
      grpc::ByteBuffer accepted;
      Serialize(AcceptedEvent(*job_), &accepted);  // a few dozen bytes
      std::lock_guard<std::mutex> lock(mu_);
      pending_.push_back(std::move(accepted));
    }
    submitted_ = Clock::now();
    queued_.store(true);
    switch (service_->pool_->TrySubmit(this)) {
      case WorkerPool::SubmitResult::kAccepted: {
        ++stats.accepted;
        ++stats.accepted_by_scheme[static_cast<size_t>(scheme_)];
        service_->CountClient(client_.name, &ClientJobStats::accepted);
        if (StopRequested()) {
          // The client left while the job was being queued (see OnCancel).
          service_->pool_->Remove(this);
        } else {
          std::unique_lock<std::mutex> lock(mu_);
          Pump(lock);
        }
        break;
      }
      case WorkerPool::SubmitResult::kQueueFull:
        ++stats.rejected_queue_full;
        RejectAdmitted(QueueFull());
        break;
      case WorkerPool::SubmitResult::kStopped:
        ++stats.rejected_draining;
        RejectAdmitted(Draining());
        break;
    }
    Unref();
  }

  // AbandonPrepare ends a call whose validation never ran.
  void AbandonPrepare() {
    SetStop(StopReason::kShutdown);  // no effect when the client already left
    const grpc::Status status = StoppedBeforeStart();
    Count(status);
    EndJob(status);
    Unref();
  }

  // PrepareTask runs the validation on the validation pool.
  class PrepareTask final : public PoolJob {
   public:
    explicit PrepareTask(ToolpathReactor* reactor) : reactor_(reactor) {}
    void Run() override { reactor_->Prepare(); }
    void Complete() override { reactor_->FinishPrepare(); }
    void Abandon() override { reactor_->AbandonPrepare(); }
    void RequestStop() override { reactor_->SetStop(StopReason::kShutdown); }

   private:
    ToolpathReactor* const reactor_;
  };

  // PoolJob (the solver job, on the worker pool).

  void Run() override {
    // Stands until RunPreparedJob returns (which catches what the solver
    // throws); it covers anything else that throws here, since the pool then
    // drops the exception and calls Complete.
    run_status_ = grpc::Status(grpc::StatusCode::INTERNAL, "the job ended without a result");
    started_ = Clock::now();
    StopIfDeadlinePassed();  // RunPreparedJob then runs nothing
    const double queue_seconds = SecondsBetween(submitted_, started_);
    service_->queue_wait_seconds_.Observe(queue_seconds);
    service_->grid_nodes_.Observe(static_cast<double>(grid_.node_count()));
    if (JsonLogs()) {
      LogEvent(spdlog::level::info, JsonFields()
                                        .Str("event", "job_start")
                                        .Str("job", job_id_)
                                        .Str("client", client_.name)
                                        .Str("label", LogLabel(label_))
                                        .Str("peer", context_->peer())
                                        .Uint("grid_width", grid_.width)
                                        .Uint("grid_height", grid_.height)
                                        .Num("grid_resolution", grid_.h)
                                        .Uint("grid_nodes", grid_.node_count())
                                        .Str("scheme", SchemeName(scheme_))
                                        .Num("queue_seconds", queue_seconds));
    } else {
      spdlog::info(
          "job {} start client={} label=\"{}\" peer={} grid={}x{} h={:.6g} nodes={} scheme={} "
          "queue={:.3f}s",
          job_id_, client_.name, LogSafe(label_), context_->peer(), grid_.width, grid_.height,
          grid_.h, grid_.node_count(), SchemeName(scheme_), queue_seconds);
    }
    run_status_ = RunPreparedJob(
        *job_, queue_seconds, [this](Response&& event) { return Emit(std::move(event)); },
        [this] { return StopRequested(); }, &outcome_);
  }

  void Complete() override {
    // The job's memory (boundary, solver state) goes now, not when the
    // client has read the last event.
    job_.reset();
    const grpc::Status status = FinalStatus(run_status_);
    const char* outcome = Count(status);
    service_->job_seconds_.Observe(outcome_.run_seconds);
    const v1::JobSummary& s = outcome_.summary;
    if (JsonLogs()) {
      JsonFields fields;
      fields.Str("event", "job_end")
          .Str("job", job_id_)
          .Str("status", StatusCodeName(status.error_code()))
          .Str("outcome", outcome)
          .Str("client", client_.name)
          .Str("label", LogLabel(label_))
          .Uint("grid_width", grid_.width)
          .Uint("grid_height", grid_.height)
          .Str("scheme", SchemeName(scheme_))
          .Int("levels", outcome_.levels_emitted)
          .Num("queue_seconds", SecondsBetween(submitted_, started_))
          .Num("init_seconds", s.initialize_seconds())
          .Num("march_seconds", s.march_seconds())
          .Num("contour_seconds", s.contour_seconds())
          .Num("run_seconds", outcome_.run_seconds);
      if (s.has_machining()) {
        fields.Int("passes", outcome_.passes_emitted)
            .Num("residual_area", s.machining().coverage().residual_area());
      }
      if (!status.ok()) fields.Str("message", status.error_message());
      LogEvent(spdlog::level::info, fields);
      EndJob(status);
      return;
    }
    spdlog::info(
        "job {} end status={} client={} label=\"{}\" grid={}x{} levels={} queue={:.3f}s "
        "init={:.3f}s march={:.3f}s contour={:.3f}s run={:.3f}s{}{}{}",
        job_id_, StatusCodeName(status.error_code()), client_.name, LogSafe(label_), grid_.width,
        grid_.height, outcome_.levels_emitted, SecondsBetween(submitted_, started_),
        s.initialize_seconds(), s.march_seconds(), s.contour_seconds(), outcome_.run_seconds,
        s.has_machining()
            ? absl::StrFormat(" passes=%d residual_area=%.6g", outcome_.passes_emitted,
                              s.machining().coverage().residual_area())
            : std::string(),
        status.ok() ? "" : ": ", status.error_message());
    EndJob(status);
  }

  void Abandon() override {
    job_.reset();
    SetStop(StopReason::kShutdown);  // no effect when the client already left
    const grpc::Status status = StoppedBeforeStart();
    const char* outcome = Count(status);
    if (JsonLogs()) {
      LogEvent(spdlog::level::info, JsonFields()
                                        .Str("event", "job_end")
                                        .Str("job", job_id_)
                                        .Str("status", StatusCodeName(status.error_code()))
                                        .Str("outcome", outcome)
                                        .Str("client", client_.name)
                                        .Str("label", LogLabel(label_))
                                        .Uint("grid_width", grid_.width)
                                        .Uint("grid_height", grid_.height)
                                        .Str("scheme", SchemeName(scheme_))
                                        .Int("levels", 0)
                                        .Str("message", status.error_message()));
    } else {
      spdlog::info("job {} end status={} client={} label=\"{}\" grid={}x{} levels=0 never ran: {}",
                   job_id_, StatusCodeName(status.error_code()), client_.name, LogSafe(label_),
                   grid_.width, grid_.height, status.error_message());
    }
    EndJob(status);
  }

  void RequestStop() override {
    SetStop(StopReason::kShutdown);
    std::lock_guard<std::mutex> lock(mu_);
    space_.notify_all();
  }

  // A client's jobs share its max_running (set before the job is queued).
  std::string group() const override { return client_.name; }
  uint32_t group_max_running() const override {
    return admitted_by_limiter_ ? client_.limits.max_running : 0;
  }

 private:
  StopReason stop_reason() const { return static_cast<StopReason>(stop_.load()); }
  bool StopRequested() const { return stop_reason() != StopReason::kNone; }
  void SetStop(StopReason reason) {
    int expected = static_cast<int>(StopReason::kNone);
    stop_.compare_exchange_strong(expected, static_cast<int>(reason));
  }

  // ClientGoneReason tells a passed deadline from a client's cancel. A client
  // whose deadline passes cancels the call itself, which can reach us just
  // before our copy of the deadline (set when the request arrived) passes:
  // allow 250 ms for that race (it only affects the status logged).
  StopReason ClientGoneReason() const {
    return context_->deadline() <= std::chrono::system_clock::now() + std::chrono::milliseconds(250)
               ? StopReason::kDeadline
               : StopReason::kClientCancelled;
  }

  // StopIfDeadlinePassed stops the job when the call's deadline has passed
  // (the deadline is fixed when the call arrives; reading it is safe from
  // any thread).
  void StopIfDeadlinePassed() {
    if (context_->deadline() <= std::chrono::system_clock::now()) SetStop(StopReason::kDeadline);
  }

  grpc::Status Draining() const {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        "server is draining and accepts no new jobs; retry on another instance");
  }

  grpc::Status ClientLimit(uint32_t in_server) const {
    const ClientLimits& limits = client_.limits;
    return ErrorInfoStatus(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrFormat("client %s has %d jobs in the server, its limit (max_running=%d + "
                        "max_queued=%d); retry when one has ended",
                        client_.name, in_server, limits.max_running, limits.max_queued),
        "CLIENT_LIMIT",
        {{"client", client_.name},
         {"max_running", absl::StrCat(limits.max_running)},
         {"max_queued", absl::StrCat(limits.max_queued)}});
  }

  grpc::Status QueueFull() const {
    const WorkerPool& pool = *service_->pool_;
    return ErrorInfoStatus(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrFormat("server busy: %d jobs running and %d waiting (the queue holds %d); "
                        "retry later",
                        pool.running(), pool.waiting(), pool.queue_capacity()),
        "QUEUE_FULL",
        {{"workers", absl::StrCat(pool.workers())},
         {"queue_capacity", absl::StrCat(pool.queue_capacity())}});
  }

  void Ref() { refs_.fetch_add(1, std::memory_order_relaxed); }
  void Unref() {
    if (refs_.fetch_sub(1, std::memory_order_acq_rel) == 1) delete this;
  }
  ~ToolpathReactor() override {
    if (admitted_by_limiter_) service_->options_.client_limiter->Release(client_.name);
    service_->CallEnded();
  }

  // StoppedBeforeStart is the status of a job stopped before it ran.
  grpc::Status StoppedBeforeStart() const {
    switch (stop_reason()) {
      case StopReason::kClientCancelled:
        return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by the client");
      case StopReason::kDeadline:
        return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                            "deadline passed before the job started");
      default:
        return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                            "server shutting down: the job was cancelled before it started");
    }
  }

  // RejectAdmitted ends a call whose job was prepared but not queued.
  void RejectAdmitted(const grpc::Status& status) {
    queued_.store(false);
    job_.reset();
    {
      std::lock_guard<std::mutex> lock(mu_);
      pending_.clear();
    }
    EndJob(status);
  }

  // Emit is the job's EventSink (worker thread). Blocks while
  // max_unsent_levels events wait; false stops the job.
  bool Emit(Response&& event) {
    std::unique_lock<std::mutex> lock(mu_);
    // Levels and pass batches are the bulk of a stream: both wait for room.
    if (event.has_level() || event.has_passes()) {
      const Clock::time_point give_up = Clock::now() + service_->options_.stall_timeout;
      const size_t max_unsent = std::max<uint32_t>(service_->options_.max_unsent_levels, 1);
      while (!broken_ && !StopRequested() && pending_.size() >= max_unsent) {
        if (space_.wait_until(lock, give_up) == std::cv_status::timeout && !broken_ &&
            !StopRequested() && pending_.size() >= max_unsent) {
          SetStop(StopReason::kClientStalled);
          lock.unlock();
          // The write in flight may never complete: cancel the call so it does.
          context_->TryCancel();
          return false;
        }
      }
    }
    if (broken_ || StopRequested()) return false;
    // Serialized here, on the worker (outside the lock), not on a gRPC thread.
    lock.unlock();
    grpc::ByteBuffer bytes;
    if (!Serialize(event, &bytes)) {
      SetStop(StopReason::kUnserializable);
      return false;
    }
    lock.lock();
    if (broken_ || StopRequested()) return false;
    if (event.has_level() && !first_level_seen_) {
      first_level_seen_ = true;
      service_->first_level_seconds_.Observe(SecondsBetween(submitted_, Clock::now()));
    }
    pending_.push_back(std::move(bytes));
    Pump(lock);
    return true;
  }

  // EndJob records the job's final status; the call finishes once every
  // event still pending is written (or the stream broke).
  void EndJob(grpc::Status status) {
    std::unique_lock<std::mutex> lock(mu_);
    job_done_ = true;
    final_status_ = std::move(status);
    Pump(lock);
  }

  // BreakLocked marks the stream dead: nothing more will be written.
  void BreakLocked() {
    broken_ = true;
    pending_.clear();
    space_.notify_all();
  }

  // Pump starts the next write, or the Finish when the job has ended and
  // nothing is left to write, and releases the lock. The reactor may be gone
  // when Pump returns after a Finish: callers return at once.
  void Pump(std::unique_lock<std::mutex>& lock) {
    if (writing_ || finished_) {
      lock.unlock();
      return;
    }
    if (!broken_ && !pending_.empty()) {
      in_flight_ = std::move(pending_.front());
      in_flight_bytes_ = in_flight_.Length();
      pending_.pop_front();
      writing_ = true;
      space_.notify_all();
      lock.unlock();
      internal::HandOffToGrpc(this);
      StartWrite(&in_flight_);
      return;
    }
    if (job_done_) {
      finished_ = true;
      const grpc::Status status = final_status_;
      lock.unlock();
      internal::HandOffToGrpc(this);
      Finish(status);
      return;
    }
    lock.unlock();
  }

  // FinalStatus is the call's status for the runner's result: a stop the
  // server asked for is reported as what caused it.
  grpc::Status FinalStatus(const grpc::Status& run) const {
    if (run.ok() || run.error_code() != grpc::StatusCode::CANCELLED) return run;
    switch (stop_reason()) {
      case StopReason::kDeadline:
        return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline passed");
      case StopReason::kClientStalled:
        return grpc::Status(
            grpc::StatusCode::RESOURCE_EXHAUSTED,
            absl::StrFormat("client read nothing for %d ms with %d events unsent; job cancelled",
                            service_->options_.stall_timeout.count(),
                            service_->options_.max_unsent_levels));
      case StopReason::kShutdown:
        return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                            "server shutting down: the job was cancelled when the drain grace "
                            "period ended");
      case StopReason::kUnserializable:
        return grpc::Status(grpc::StatusCode::INTERNAL,
                            "a level of the job is too large to send (over 2 GiB serialized)");
      case StopReason::kClientCancelled:
      case StopReason::kNone:
        break;
    }
    return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by the client");
  }

  // Count counts an accepted job's end and returns its outcome's name (the
  // label of pocketing_jobs_total).
  const char* Count(const grpc::Status& status) {
    StatCounters& stats = service_->stats_;
    if (status.ok()) {
      ++stats.completed;
      service_->CountClient(client_.name, &ClientJobStats::completed);
      return "completed";
    }
    switch (status.error_code()) {
      case grpc::StatusCode::CANCELLED:
        ++stats.client_cancelled;
        return "client_cancelled";
      case grpc::StatusCode::DEADLINE_EXCEEDED:
        ++stats.deadline_exceeded;
        return "deadline_exceeded";
      case grpc::StatusCode::UNAVAILABLE:
        ++stats.shutdown_cancelled;
        return "shutdown_cancelled";
      default:
        break;
    }
    if (stop_reason() == StopReason::kClientStalled) {
      ++stats.client_stalled;
      return "client_stalled";
    }
    ++stats.failed;
    return "failed";
  }

  PocketingService* const service_;
  grpc::CallbackServerContext* const context_;
  // request_bytes_ is the serialized request until Prepare parses it.
  grpc::ByteBuffer request_bytes_;
  const std::string job_id_;
  std::atomic<int> refs_{1};  // gRPC's, until OnDone
  PrepareTask prepare_task_;
  // client_ is set by the constructor (Authenticate), then read-only.
  ClientIdentity client_;
  bool admitted_by_limiter_ = false;  // counted by the client limiter

  // Set before the job is queued (constructor, Prepare, FinishPrepare), then
  // read-only; the pools' locks order these writes before the reads.
  std::string label_;
  Grid grid_;
  Scheme scheme_ = kDefaultScheme;
  grpc::Status prepare_status_;
  Clock::time_point submitted_;
  std::atomic<bool> queued_{false};  // on the worker pool (not validating)

  // Owned by the worker between TrySubmit and Complete/Abandon.
  std::unique_ptr<PreparedJob> job_;
  Clock::time_point started_;
  grpc::Status run_status_;
  JobOutcome outcome_;

  std::atomic<int> stop_{static_cast<int>(StopReason::kNone)};

  std::mutex mu_;
  std::condition_variable space_;         // pending_ shrank, or the stream broke, or stop
  std::deque<grpc::ByteBuffer> pending_;  // serialized events not yet handed to gRPC
  grpc::ByteBuffer in_flight_;            // the event being written
  size_t in_flight_bytes_ = 0;            // its serialized size
  bool writing_ = false;
  bool first_level_seen_ = false;  // the first level's time was observed
  bool broken_ = false;            // cancelled or a write failed: write nothing more
  bool job_done_ = false;
  bool finished_ = false;
  grpc::Status final_status_;
};

PocketingService::PocketingService(const ServiceOptions& options, WorkerPool* pool,
                                   WorkerPool* validators)
    : options_(options), pool_(pool), validators_(validators), boot_id_(std::random_device{}()) {}

std::string PocketingService::NextJobId() {
  return absl::StrFormat("%08x-%d", boot_id_, next_job_.fetch_add(1, std::memory_order_relaxed));
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* PocketingService::GenerateToolpath(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  auto* reactor = new ToolpathReactor(this, context, request);
  internal::HandOffToGrpc(reactor);
  return reactor;
}

grpc::Status PocketingService::Authenticate(const grpc::CallbackServerContext& context,
                                            ClientIdentity* client) const {
  client->name = "-";
  if (options_.tokens == nullptr) return grpc::Status::OK;
  return AuthenticateMetadata(context.client_metadata(), *options_.tokens, client);
}

grpc::ServerUnaryReactor* PocketingService::GetServerInfo(grpc::CallbackServerContext* context,
                                                          const v1::GetServerInfoRequest*,
                                                          v1::GetServerInfoResponse* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  ClientIdentity client;
  if (grpc::Status auth = Authenticate(*context, &client); !auth.ok()) {
    stats_.rejected_unauthenticated.fetch_add(1);
    if (JsonLogs()) {
      LogEvent(spdlog::level::info, JsonFields()
                                        .Str("event", "call_rejected")
                                        .Str("method", "GetServerInfo")
                                        .Str("status", "UNAUTHENTICATED")
                                        .Str("peer", context->peer())
                                        .Str("message", auth.error_message()));
    } else {
      spdlog::info("GetServerInfo rejected status=UNAUTHENTICATED peer={}: {}", context->peer(),
                   auth.error_message());
    }
    reactor->Finish(auth);
    return reactor;
  }
  response->set_version(POCKETING_VERSION);
  response->add_schemes(v1::SCHEME_AXIS);
  response->add_schemes(v1::SCHEME_MULTI_STENCIL);
  response->add_schemes(v1::SCHEME_EXACT);
  response->set_max_grid_nodes(options_.limits.max_grid_nodes);
  response->set_workers(pool_->workers());
  response->set_queue_capacity(pool_->queue_capacity());
  response->set_max_request_bytes(options_.max_request_bytes);
  response->set_max_segments(options_.limits.request.max_segments);
  response->set_max_label_bytes(options_.limits.request.max_label_bytes);
  response->set_default_tolerance(kDefaultTolerance);
  response->set_default_scheme(ToProtoScheme(kDefaultScheme));
  response->set_draining(draining());
  // "machining": GenerateToolpathRequest.machining is honoured (passes and
  // coverage are streamed).
  response->add_features("machining");
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

void PocketingService::CountClient(const std::string& client, uint64_t ClientJobStats::*counter) {
  if (options_.tokens == nullptr) return;
  std::lock_guard<std::mutex> lock(client_stats_mu_);
  ++(client_stats_[client].*counter);
}

std::map<std::string, ClientJobStats> PocketingService::client_stats() const {
  std::lock_guard<std::mutex> lock(client_stats_mu_);
  return client_stats_;
}

void PocketingService::CallStarted() {
  std::lock_guard<std::mutex> lock(calls_mu_);
  ++open_calls_;
}

void PocketingService::CallEnded() {
  std::lock_guard<std::mutex> lock(calls_mu_);
  if (--open_calls_ == 0) calls_done_.notify_all();
}

bool PocketingService::WaitForNoCalls(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(calls_mu_);
  return calls_done_.wait_until(lock, deadline, [this] { return open_calls_ == 0; });
}

void PocketingService::StartDraining() {
  draining_.store(true, std::memory_order_release);
  validators_->StopAccepting();
  pool_->StopAccepting();
}

ServiceStats PocketingService::stats() const {
  ServiceStats s;
  s.accepted = stats_.accepted.load();
  s.completed = stats_.completed.load();
  s.client_cancelled = stats_.client_cancelled.load();
  s.deadline_exceeded = stats_.deadline_exceeded.load();
  s.client_stalled = stats_.client_stalled.load();
  s.shutdown_cancelled = stats_.shutdown_cancelled.load();
  s.failed = stats_.failed.load();
  s.rejected_invalid = stats_.rejected_invalid.load();
  s.rejected_too_large = stats_.rejected_too_large.load();
  s.rejected_queue_full = stats_.rejected_queue_full.load();
  s.rejected_draining = stats_.rejected_draining.load();
  s.rejected_unauthenticated = stats_.rejected_unauthenticated.load();
  s.rejected_client_limit = stats_.rejected_client_limit.load();
  s.bytes_streamed = stats_.bytes_streamed.load();
  for (size_t i = 0; i < s.accepted_by_scheme.size(); ++i) {
    s.accepted_by_scheme[i] = stats_.accepted_by_scheme[i].load();
  }
  return s;
}

}  // namespace pocketing::server
