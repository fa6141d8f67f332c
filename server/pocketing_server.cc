// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/pocketing_server.h"

#include <algorithm>
#include <climits>
#include <thread>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"

namespace pocketing::server {
namespace {

// kServiceName is the name health checks may ask about.
constexpr char kServiceName[] = "pocketing.v1.PocketingService";

absl::Status CheckOptions(const ServerOptions& o) {
  if (o.listen.empty()) return absl::InvalidArgumentError("listen address is empty");
  if (o.workers > 1024) return absl::InvalidArgumentError("workers must be at most 1024");
  if (o.queue_capacity > 1000000) {
    return absl::InvalidArgumentError("queue capacity must be at most 1000000");
  }
  if (o.validation_threads == 0 || o.validation_threads > 64) {
    return absl::InvalidArgumentError("validation threads must be in [1, 64]");
  }
  if (o.limits.max_grid_nodes == 0) {
    return absl::InvalidArgumentError("max grid nodes must be > 0");
  }
  if (o.max_request_bytes == 0 || o.max_request_bytes > static_cast<uint64_t>(INT_MAX)) {
    return absl::InvalidArgumentError("max request bytes must be in [1, 2^31 - 1]");
  }
  if (o.max_unsent_levels == 0) {
    return absl::InvalidArgumentError("max unsent levels must be > 0");
  }
  if (o.stall_timeout.count() <= 0) {
    return absl::InvalidArgumentError("stall timeout must be > 0");
  }
  if (o.flush_timeout.count() < 0) return absl::InvalidArgumentError("flush timeout is < 0");
  if (o.keepalive_time.count() <= 0 || o.keepalive_timeout.count() <= 0) {
    return absl::InvalidArgumentError("keepalive time and timeout must be > 0");
  }
  return absl::OkStatus();
}

// WithPort returns `listen` with its port replaced by `port`.
std::string WithPort(const std::string& listen, int port) {
  const size_t colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  return absl::StrCat(host, ":", port);
}

}  // namespace

absl::StatusOr<std::unique_ptr<PocketingServer>> PocketingServer::Start(
    const ServerOptions& options) {
  if (absl::Status status = CheckOptions(options); !status.ok()) return status;

  std::unique_ptr<PocketingServer> s(new PocketingServer());
  s->options_ = options;
  const uint32_t workers =
      options.workers > 0 ? options.workers : std::max(1u, std::thread::hardware_concurrency());
  s->pool_ = std::make_unique<WorkerPool>(workers, options.queue_capacity);
  s->validators_ =
      std::make_unique<WorkerPool>(options.validation_threads, options.validation_queue);

  ServiceOptions service_options;
  service_options.limits = options.limits;
  service_options.max_unsent_levels = options.max_unsent_levels;
  service_options.stall_timeout = options.stall_timeout;
  service_options.max_request_bytes = options.max_request_bytes;
  s->service_ =
      std::make_unique<PocketingService>(service_options, s->pool_.get(), s->validators_.get());

  // Both are process-wide switches read when a server is built.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  grpc::ServerBuilder builder;
  int bound_port = 0;
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &bound_port);
  // Two servers must never share a port by accident.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS,
                             static_cast<int>(options.keepalive_time.count()));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                             static_cast<int>(options.keepalive_timeout.count()));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // Clients may ping as often as every 10 s to keep long jobs' connections up.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_request_bytes));
  builder.RegisterService(s->service_.get());
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || bound_port == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", options.listen, " (address in use or not valid)"));
  }
  s->port_ = bound_port;
  s->address_ = WithPort(options.listen, bound_port);
  if (grpc::HealthCheckServiceInterface* health = s->server_->GetHealthCheckService()) {
    health->SetServingStatus(kServiceName, true);
    health->SetServingStatus(true);
  }
  return s;
}

PocketingServer::~PocketingServer() {
  if (server_ != nullptr) Drain(std::chrono::milliseconds(0));
}

DrainReport PocketingServer::Drain(std::chrono::milliseconds grace) {
  std::lock_guard<std::mutex> lock(drain_mu_);
  if (drained_) return drain_report_;
  const auto start = std::chrono::steady_clock::now();
  const auto grace_end = start + grace;

  service_->StartDraining();
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }

  DrainReport report;
  // Requests still being validated end UNAVAILABLE (the pool accepts no job
  // now); accepted jobs run.
  report.finished_in_grace = validators_->WaitIdle(grace_end) && pool_->WaitIdle(grace_end);
  if (!report.finished_in_grace) {
    report.cancelled = pool_->running() + pool_->waiting();
    validators_->CancelAll();
    pool_->CancelAll();
    // Running jobs poll their stop flag every few thousand nodes.
    validators_->WaitIdle(std::chrono::steady_clock::time_point::max());
    pool_->WaitIdle(std::chrono::steady_clock::time_point::max());
  }

  // Let the streams deliver what their jobs produced, then close. Waiting
  // for the calls ourselves and shutting down at once afterwards avoids
  // gRPC's graceful GOAWAY, which waits on idle clients' ping answers (up to
  // their 5 s backup poll).
  const auto flush_end = std::max(
      grace_end,
      std::chrono::steady_clock::now() +
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(options_.flush_timeout));
  service_->WaitForNoCalls(flush_end);
  server_->Shutdown(std::chrono::system_clock::now());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  drain_report_ = report;
  drained_ = true;
  return report;
}

}  // namespace pocketing::server
