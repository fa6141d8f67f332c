// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketing_service.h: pocketing.v1.PocketingService on gRPC's callback API.
//
// GenerateToolpath gets one reactor per call (a ServerWriteReactor). The gRPC
// thread only queues the request's validation (job_runner.h PrepareJob: linear
// in the request's size, 0.75 s at the 10^5-segment limit) on a small
// validation pool; a valid job then goes to the worker pool, where the solver
// runs. Events flow worker -> reactor -> client with one write in flight; when
// `max_unsent_levels` events wait unsent the worker blocks (a slow client never
// makes the server buffer a whole job), and when the client reads nothing for
// `stall_timeout` the job is cancelled and the call with it.
//
// A call that is cancelled or whose deadline passes stops its job: a queued
// job is taken out of the queue, a running one stops within one level's work
// (core polls the stop flag), its memory is freed and the worker takes the
// next job.
//
// Logging (spdlog, the default logger): one line when a job starts running and
// one when it ends, with id, client, label, grid, levels, timings and status
// (as text, or as JSON objects with --log-format json: log_format.h). Never
// the request body nor a token.

#ifndef POCKETING_SERVER_POCKETING_SERVICE_H_
#define POCKETING_SERVER_POCKETING_SERVICE_H_

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "grpcpp/grpcpp.h"
#include "pocketing/v1/pocketing.grpc.pb.h"
#include "server/client_auth.h"
#include "server/histogram.h"
#include "server/job_runner.h"
#include "server/worker_pool.h"

namespace pocketing::server {

// kSchemeCount is the number of solver schemes (core's Scheme values).
inline constexpr size_t kSchemeCount = 3;

// kDefaultMaxUnsentLevels is how many events may wait unsent per call before
// the worker waits for the client.
inline constexpr uint32_t kDefaultMaxUnsentLevels = 4;

// ServiceOptions configure the service.
struct ServiceOptions {
  JobLimits limits;
  uint32_t max_unsent_levels = kDefaultMaxUnsentLevels;
  // stall_timeout: a worker that has waited this long for a client to read
  // cancels the job (the client gets CANCELLED; the log says "client stalled").
  std::chrono::milliseconds stall_timeout{30000};
  // max_request_bytes is reported in GetServerInfo (the server builder
  // enforces it).
  uint64_t max_request_bytes = 0;
  // tokens: when not null, every GenerateToolpath and GetServerInfo call
  // needs `authorization: Bearer <token>` metadata with one of these tokens
  // (else UNAUTHENTICATED), and the token's client name is logged. Must
  // outlive the service.
  const TokenStore* tokens = nullptr;
  // client_limiter: with tokens, counts each client's jobs against its
  // limits (RESOURCE_EXHAUSTED, ErrorInfo reason CLIENT_LIMIT). Must outlive
  // the service.
  ClientLimiter* client_limiter = nullptr;
};

// ServiceStats counts calls by outcome since the service started.
struct ServiceStats {
  uint64_t accepted = 0;                  // passed validation and admission
  uint64_t completed = 0;                 // streamed their summary
  uint64_t client_cancelled = 0;          // the client cancelled (running or queued)
  uint64_t deadline_exceeded = 0;         // the client's deadline passed
  uint64_t client_stalled = 0;            // the client stopped reading
  uint64_t shutdown_cancelled = 0;        // cancelled by a drain past its grace
  uint64_t failed = 0;                    // the solver failed
  uint64_t rejected_invalid = 0;          // INVALID_ARGUMENT
  uint64_t rejected_too_large = 0;        // RESOURCE_EXHAUSTED: grid too large
  uint64_t rejected_queue_full = 0;       // RESOURCE_EXHAUSTED: queue full
  uint64_t rejected_draining = 0;         // UNAVAILABLE: draining
  uint64_t rejected_unauthenticated = 0;  // UNAUTHENTICATED: no or a wrong token
  uint64_t rejected_client_limit = 0;     // RESOURCE_EXHAUSTED: the client's limit
  // bytes_streamed: serialized response messages written to clients (the
  // events gRPC reported sent; without gRPC's 5-byte message framing).
  uint64_t bytes_streamed = 0;
  // accepted_by_scheme: accepted jobs by solver scheme, indexed by
  // static_cast<size_t>(Scheme) (axis, multi_stencil, exact).
  std::array<uint64_t, kSchemeCount> accepted_by_scheme{};
};

// ClientJobStats counts one token client's jobs.
struct ClientJobStats {
  uint64_t accepted = 0;
  uint64_t completed = 0;
  uint64_t client_limit = 0;  // refused: the client's limit
};

// PocketingService implements pocketing.v1.PocketingService. Thread-safe.
// Requests are validated on `validators` and solved on `pool`; both must
// outlive the service, and the service the gRPC server.
//
// GenerateToolpath is a raw method (bytes in, bytes out): the service parses
// the request itself, on a validation thread, so that a request that is not
// a valid message gets INVALID_ARGUMENT saying so (gRPC's own handler answers
// UNIMPLEMENTED with no message), and serializes its events on the worker,
// not on gRPC's threads. The wire format is the generated one.
class PocketingService final
    : public v1::PocketingService::WithRawCallbackMethod_GenerateToolpath<
          v1::PocketingService::WithCallbackMethod_GetServerInfo<v1::PocketingService::Service>> {
 public:
  PocketingService(const ServiceOptions& options, WorkerPool* pool, WorkerPool* validators);

  // GenerateToolpath takes a serialized GenerateToolpathRequest and streams
  // serialized GenerateToolpathResponse events.
  grpc::ServerWriteReactor<grpc::ByteBuffer>* GenerateToolpath(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) override;

  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* context,
                                          const v1::GetServerInfoRequest* request,
                                          v1::GetServerInfoResponse* response) override;

  // StartDraining makes every later GenerateToolpath fail with UNAVAILABLE
  // and stops the pool accepting jobs. Jobs already accepted go on.
  void StartDraining();

  // draining reports whether StartDraining was called.
  bool draining() const { return draining_.load(std::memory_order_acquire); }

  // stats returns the counters (each read atomically; not a snapshot).
  ServiceStats stats() const;

  // Histograms of accepted jobs (for metrics): seconds from admission to a
  // worker, to the first level streamed, and of the run; grid nodes.
  const Histogram& queue_wait_seconds() const { return queue_wait_seconds_; }
  const Histogram& first_level_seconds() const { return first_level_seconds_; }
  const Histogram& job_seconds() const { return job_seconds_; }
  const Histogram& grid_nodes() const { return grid_nodes_; }

  // client_stats returns each token client's job counts (with tokens only).
  std::map<std::string, ClientJobStats> client_stats() const;

  // WaitForNoCalls waits until no GenerateToolpath call is open (every
  // reactor is done), or until `deadline`; returns whether none is open.
  bool WaitForNoCalls(std::chrono::steady_clock::time_point deadline);

 private:
  class ToolpathReactor;

  // StatCounters mirrors ServiceStats with atomics.
  struct StatCounters {
    std::atomic<uint64_t> accepted{0}, completed{0}, client_cancelled{0}, deadline_exceeded{0},
        client_stalled{0}, shutdown_cancelled{0}, failed{0}, rejected_invalid{0},
        rejected_too_large{0}, rejected_queue_full{0}, rejected_draining{0},
        rejected_unauthenticated{0}, rejected_client_limit{0}, bytes_streamed{0};
    std::array<std::atomic<uint64_t>, kSchemeCount> accepted_by_scheme{};
  };

  // Authenticate checks the call's bearer token when options_.tokens is
  // set: OK with *client filled in, or UNAUTHENTICATED. Without tokens the
  // client is anonymous ("-"). Never blocks (a lookup under a short lock).
  grpc::Status Authenticate(const grpc::CallbackServerContext& context,
                            ClientIdentity* client) const;

  // CountClient adds to one of a client's counters (no-op without tokens).
  void CountClient(const std::string& client, uint64_t ClientJobStats::*counter);

  std::string NextJobId();
  void CallStarted();
  void CallEnded();

  const ServiceOptions options_;
  WorkerPool* const pool_;
  WorkerPool* const validators_;
  const uint32_t boot_id_;
  std::atomic<uint64_t> next_job_{1};
  std::atomic<bool> draining_{false};
  StatCounters stats_;

  Histogram queue_wait_seconds_{{0.001, 0.01, 0.1, 0.5, 1, 2.5, 5, 10, 30, 60, 300}};
  Histogram first_level_seconds_{{0.01, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60}};
  Histogram job_seconds_{{0.01, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 300}};
  Histogram grid_nodes_{{1e4, 1e5, 1e6, 4e6, 1.6e7, 6.4e7, 2.56e8}};

  mutable std::mutex client_stats_mu_;
  std::map<std::string, ClientJobStats> client_stats_;

  std::mutex calls_mu_;
  std::condition_variable calls_done_;
  uint64_t open_calls_ = 0;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_POCKETING_SERVICE_H_
