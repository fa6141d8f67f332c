// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/pocketing_server.h"

#include <algorithm>
#include <climits>
#include <fstream>
#include <sstream>
#include <thread>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/ext/health_check_service_server_builder_option.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/security/tls_certificate_provider.h"
#include "grpcpp/security/tls_credentials_options.h"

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
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key go together: give both or neither");
  }
  if (!o.tls_client_ca_file.empty() && o.tls_cert_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls-client-ca needs --tls-cert and --tls-key (mutual TLS is TLS)");
  }
  if (o.auth_health && o.auth_tokens_file.empty()) {
    return absl::InvalidArgumentError(
        "--auth-health needs --auth-tokens (the tokens health and reflection ask for)");
  }
  if (o.tls_refresh_interval.count() <= 0) {
    return absl::InvalidArgumentError("the TLS refresh interval must be > 0");
  }
  return absl::OkStatus();
}

// CheckPemFile checks that `path` (given by --`flag`) is readable and holds
// a PEM block of `kind` ("CERTIFICATE", "PRIVATE KEY"), so that a wrong
// file is refused at start, naming the flag, not at the first handshake.
absl::Status CheckPemFile(const char* flag, const std::string& path, const char* kind) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat("--", flag, "=", path, ": cannot read"));
  std::ostringstream text;
  text << in.rdbuf();
  const std::string pem = text.str();
  const size_t begin = pem.find("-----BEGIN ");
  const size_t line_end = begin == std::string::npos ? begin : pem.find("-----", begin + 11);
  if (begin == std::string::npos || line_end == std::string::npos ||
      pem.substr(begin, line_end - begin).find(kind) == std::string::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, "=", path, ": not a PEM file with a ", kind, " block"));
  }
  return absl::OkStatus();
}

// ServerCredentials returns plaintext credentials, or TLS ones fed by gRPC's
// file watcher (re-read every refresh interval; new handshakes use the new
// files, open connections and their jobs go on).
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const ServerOptions& o) {
  if (o.tls_cert_file.empty()) return grpc::InsecureServerCredentials();
  if (absl::Status s = CheckPemFile("tls-cert", o.tls_cert_file, "CERTIFICATE"); !s.ok()) return s;
  if (absl::Status s = CheckPemFile("tls-key", o.tls_key_file, "PRIVATE KEY"); !s.ok()) return s;
  if (!o.tls_client_ca_file.empty()) {
    if (absl::Status s = CheckPemFile("tls-client-ca", o.tls_client_ca_file, "CERTIFICATE");
        !s.ok()) {
      return s;
    }
  }
  auto provider = std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
      o.tls_key_file, o.tls_cert_file, o.tls_client_ca_file,
      static_cast<unsigned int>(o.tls_refresh_interval.count()));
  grpc::experimental::TlsServerCredentialsOptions tls(provider);
  tls.watch_identity_key_cert_pairs();
  if (o.tls_client_ca_file.empty()) {
    tls.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  } else {
    tls.watch_root_certs();
    tls.set_cert_request_type(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  }
  std::shared_ptr<grpc::ServerCredentials> credentials =
      grpc::experimental::TlsServerCredentials(tls);
  if (credentials == nullptr) return absl::InternalError("gRPC refused the TLS options");
  return credentials;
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

  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials = ServerCredentials(options);
  if (!credentials.ok()) return credentials.status();

  ServiceOptions service_options;
  if (!options.auth_tokens_file.empty()) {
    absl::StatusOr<std::vector<TokenEntry>> entries = LoadTokenFile(options.auth_tokens_file);
    if (!entries.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--auth-tokens: ", entries.status().message()));
    }
    s->tokens_ = std::make_unique<TokenStore>();
    s->tokens_->Replace(*std::move(entries));
    s->client_limiter_ = std::make_unique<ClientLimiter>();
    service_options.tokens = s->tokens_.get();
    service_options.client_limiter = s->client_limiter_.get();
  }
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
  builder.AddListeningPort(options.listen, *credentials, &bound_port);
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
  if (options.auth_health) {
    // In place of gRPC's open health service and reflection plugin.
    s->auth_health_ = std::make_unique<AuthHealthService>(s->tokens_.get());
    s->auth_reflection_ = std::make_unique<AuthReflectionService>(
        s->tokens_.get(), std::vector<std::string>{v1::PocketingService::service_full_name(),
                                                   grpc::health::v1::Health::service_full_name(),
                                                   kReflectionService});
    builder.SetOption(std::make_unique<grpc::HealthCheckServiceServerBuilderOption>(
        s->auth_health_->Interface()));
    builder.SetOption(std::make_unique<WithoutReflectionPlugin>());
    builder.RegisterService(s->auth_health_.get());
    builder.RegisterService(s->auth_reflection_.get());
  }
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

absl::StatusOr<size_t> PocketingServer::ReloadTokens() {
  if (tokens_ == nullptr) {
    return absl::FailedPreconditionError("no --auth-tokens file: nothing to reload");
  }
  absl::StatusOr<std::vector<TokenEntry>> entries = LoadTokenFile(options_.auth_tokens_file);
  if (!entries.ok()) return entries.status();
  const size_t count = entries->size();
  tokens_->Replace(*std::move(entries));
  return count;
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
