// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketing_server.h: pocketd assembled: the worker pool, PocketingService,
// the standard health service, server reflection, keepalive and message-size
// limits on one listening address, and the drain that ends it all.
//
// pocketd's main and the tests use this same class, so what the tests run is
// what ships.

#ifndef POCKETING_SERVER_POCKETING_SERVER_H_
#define POCKETING_SERVER_POCKETING_SERVER_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "server/auth_services.h"
#include "server/pocketing_service.h"
#include "server/worker_pool.h"

namespace pocketing::server {

// kDefaultMaxRequestBytes is the largest request message accepted by
// default: room for the default segment limit (10^5 pieces) many times over.
inline constexpr uint64_t kDefaultMaxRequestBytes = uint64_t{16} << 20;

// kDefaultQueueCapacity is how many jobs may wait beyond the running ones.
inline constexpr uint32_t kDefaultQueueCapacity = 16;

// kDefaultValidationThreads and kDefaultValidationQueue size the validation
// pool: validation is linear in the request (0.75 s at the 10^5-segment
// limit), so two threads keep small requests from waiting long behind a large
// one.
inline constexpr uint32_t kDefaultValidationThreads = 2;
inline constexpr uint32_t kDefaultValidationQueue = 64;

// ServerOptions configure a PocketingServer.
struct ServerOptions {
  // listen is host:port; port 0 picks a free port (see PocketingServer::port).
  std::string listen = "127.0.0.1:50051";
  // workers: solver threads; 0: the hardware threads.
  uint32_t workers = 0;
  // queue_capacity: jobs waiting beyond the running ones.
  uint32_t queue_capacity = kDefaultQueueCapacity;
  // validation_threads validate requests off the gRPC threads; at most
  // validation_queue more requests wait for them.
  uint32_t validation_threads = kDefaultValidationThreads;
  uint32_t validation_queue = kDefaultValidationQueue;
  JobLimits limits;
  uint64_t max_request_bytes = kDefaultMaxRequestBytes;
  uint32_t max_unsent_levels = kDefaultMaxUnsentLevels;
  std::chrono::milliseconds stall_timeout{30000};
  // flush_timeout: after a drain's jobs have ended, how long their streams
  // may take to deliver what is left, at least (see Drain).
  std::chrono::milliseconds flush_timeout{2000};
  // keepalive_time: the server pings an idle connection this often and drops
  // it when no answer comes within keepalive_timeout.
  std::chrono::milliseconds keepalive_time{60000};
  std::chrono::milliseconds keepalive_timeout{20000};
  // tls_cert_file and tls_key_file (PEM): serve TLS with this certificate
  // chain and key (both or neither; neither: plaintext). gRPC's file
  // watcher re-reads them every tls_refresh_interval, so a renewed
  // certificate is used for new connections without a restart.
  std::string tls_cert_file;
  std::string tls_key_file;
  // tls_client_ca_file (PEM, needs TLS): require every client to present a
  // certificate signed by one of these CAs (mutual TLS); others are refused
  // at the handshake. Re-read like the certificate.
  std::string tls_client_ca_file;
  std::chrono::seconds tls_refresh_interval{10};
  // auth_tokens_file: when not empty, calls need a bearer token from this
  // file (client_auth.h has the format); ReloadTokens re-reads it.
  std::string auth_tokens_file;
  // auth_health (needs auth_tokens_file): grpc.health.v1 and server
  // reflection need a token too (AuthHealthService, AuthReflectionService);
  // without it they stay open, for probes.
  bool auth_health = false;
};

// DrainReport says how a drain went.
struct DrainReport {
  // finished_in_grace: every accepted job ended before the grace period did.
  bool finished_in_grace = true;
  // cancelled: jobs running or waiting when the grace period ended.
  uint32_t cancelled = 0;
  double seconds = 0.0;
};

// PocketingServer is a running pocketd. Thread-safe.
class PocketingServer {
 public:
  // Start builds and starts a server, or returns an error when `options` are
  // out of range or the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<PocketingServer>> Start(const ServerOptions& options);

  // ~PocketingServer drains with no grace if Drain was not called.
  ~PocketingServer();

  PocketingServer(const PocketingServer&) = delete;
  PocketingServer& operator=(const PocketingServer&) = delete;

  // port returns the bound port (the one chosen when options.listen said 0).
  int port() const { return port_; }

  // address returns "host:port" with the bound port.
  const std::string& address() const { return address_; }

  // Drain stops accepting jobs (GenerateToolpath: UNAVAILABLE; health:
  // NOT_SERVING), lets accepted jobs finish within `grace`, then cancels the
  // rest (their calls end with UNAVAILABLE), lets every stream flush within
  // what remains of the grace (at least options.flush_timeout) and shuts the
  // gRPC server down (calls still open then are cancelled).
  // Later calls return the first report at once.
  DrainReport Drain(std::chrono::milliseconds grace);

  // ReloadTokens re-reads options.auth_tokens_file (pocketd calls it on
  // SIGHUP). On an error the tokens in use stay as they were. Returns the
  // number of tokens loaded; FailedPrecondition when the server has none.
  absl::StatusOr<size_t> ReloadTokens();

  // tls reports whether the server serves TLS (mutual_tls: and requires a
  // client certificate).
  bool tls() const { return !options_.tls_cert_file.empty(); }
  bool mutual_tls() const { return !options_.tls_client_ca_file.empty(); }

  // service and pool are for inspection (tests, metrics).
  const PocketingService& service() const { return *service_; }
  const WorkerPool& pool() const { return *pool_; }

 private:
  PocketingServer() = default;

  ServerOptions options_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<WorkerPool> validators_;
  std::unique_ptr<TokenStore> tokens_;
  std::unique_ptr<ClientLimiter> client_limiter_;
  std::unique_ptr<PocketingService> service_;
  // With auth_health; declared before server_, which refers to them.
  std::unique_ptr<AuthHealthService> auth_health_;
  std::unique_ptr<AuthReflectionService> auth_reflection_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;

  std::mutex drain_mu_;
  bool drained_ = false;
  DrainReport drain_report_;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_POCKETING_SERVER_H_
