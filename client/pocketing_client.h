// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketing_client.h: a small client of pocketd over the generated stub, and
// the embedded runner with the same interface.
//
// Remote calls (PocketingClient):
//  - Deadlines: every call has one (ClientOptions); a GenerateToolpath
//    deadline bounds the whole stream, and the server stops the job when it
//    passes (DEADLINE_EXCEEDED).
//  - Retries: a call that ends UNAVAILABLE (no server yet, draining),
//    RESOURCE_EXHAUSTED (queue full) or CANCELLED without the caller asking
//    (a server's final shutdown cancels calls it has not started) is made
//    again after an exponential backoff with jitter, at most RetryPolicy::max_attempts calls in all
//    and never past RetryPolicy::max_total from the first call's start. A GenerateToolpath call is
//    retried only while no event of it has reached the callback (a job that has started streaming
//    is never run twice), and a RESOURCE_EXHAUSTED whose ErrorInfo reason is GRID_TOO_LARGE is not
//    retried (the same request is refused again).
//  - Errors: ClientStatus (client_status.h) with the code, the message and
//    every google.rpc.BadRequest field violation.
//  - Security: TLS (ClientOptions::tls, a root PEM, a client certificate for
//    mutual TLS) and a bearer token on every call; LoadSecurityFiles reads
//    what `pocket --tls-ca/--tls-cert/--tls-key/--token-file` name, and a
//    failed call's message says which of TLS, certificate or token it was
//    (ExplainSecurityFailure). UNAUTHENTICATED is not retried.
//
// Embedded mode (EmbeddedRunner): the job runs in the calling thread through
// server/job_runner.h RunJob, the function pocketd's workers run, so its
// events are the ones pocketd would stream for the same request and limits
// (only the job id and the timings differ). No network, no threads.

#ifndef POCKETING_CLIENT_POCKETING_CLIENT_H_
#define POCKETING_CLIENT_POCKETING_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "client/client_status.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "pocketing/v1/pocketing.grpc.pb.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// EventCallback receives each event of a job's stream in order (accepted,
// each level, summary). Returning false stops the job: the call is cancelled
// and ends CANCELLED.
using EventCallback = std::function<bool(const v1::GenerateToolpathResponse& event)>;

// RetryPolicy bounds the retries of UNAVAILABLE, RESOURCE_EXHAUSTED and
// CANCELLED (see above).
struct RetryPolicy {
  // max_attempts is the most calls made for one request (>= 1; 1: no retry).
  int max_attempts = 5;
  // The k-th retry waits min(max_backoff, initial_backoff * multiplier^(k-1)),
  // scaled by a random factor in [1 - jitter, 1 + jitter].
  std::chrono::milliseconds initial_backoff{100};
  double multiplier = 2.0;
  std::chrono::milliseconds max_backoff{2000};
  double jitter = 0.2;
  // max_total: no retry starts later than this after the first call began
  // (a retry whose backoff would end past it is not made).
  std::chrono::milliseconds max_total{20000};
};

// ClientOptions configure a PocketingClient.
struct ClientOptions {
  // generate_deadline bounds a whole GenerateToolpath stream (each attempt);
  // 0: no deadline.
  std::chrono::milliseconds generate_deadline{600000};
  // unary_deadline bounds GetServerInfo and health checks (each attempt).
  std::chrono::milliseconds unary_deadline{10000};
  RetryPolicy retry;

  // tls: connect with TLS, trusting tls_root_pem (empty: the system's CAs).
  // tls_cert_pem and tls_key_pem (both or neither) are this client's
  // certificate for a server that requires one (mutual TLS).
  bool tls = false;
  std::string tls_root_pem;
  std::string tls_cert_pem;
  std::string tls_key_pem;
  // tls_server_name: the name the server's certificate must carry; empty:
  // the host of the target.
  std::string tls_server_name;
  // token: sent as `authorization: Bearer <token>` on every call; empty:
  // none.
  std::string token;
};

// SecurityFiles name the files of a client's TLS and token (what `pocket`'s
// --tls-ca, --tls-cert, --tls-key and --token-file give).
struct SecurityFiles {
  std::string tls_ca;    // PEM roots; setting it turns TLS on
  std::string tls_cert;  // PEM client certificate (with tls_key)
  std::string tls_key;
  std::string token_file;  // first non-empty line is the token
  // tls: TLS with the system's roots when tls_ca is empty.
  bool tls = false;
};

// LoadSecurityFiles reads `files` into `options` (tls, the PEMs, token).
// Without a token file the token comes from the environment variable
// POCKETING_TOKEN when it is set. A client certificate turns TLS on. Errors
// name the flag and the file: "--tls-ca=ca.pem: cannot read".
ClientStatus LoadSecurityFiles(const SecurityFiles& files, ClientOptions* options);

// ExplainSecurityFailure rewrites a failed call's message to say which of
// TLS, the client certificate or the token is the likely cause, when the
// status points at one of them (UNAUTHENTICATED; UNAVAILABLE with a TLS or
// connection error). Other statuses are returned as they are.
ClientStatus ExplainSecurityFailure(ClientStatus status, const ClientOptions& options);

// BackoffDelay returns the wait before retry number `retry` (1 for the first
// retry) before jitter: min(max_backoff, initial_backoff *
// multiplier^(retry-1)).
std::chrono::milliseconds BackoffDelay(const RetryPolicy& policy, int retry);

// IsRetryable reports whether a failed call may be made again under the
// policy above (UNAVAILABLE; RESOURCE_EXHAUSTED except GRID_TOO_LARGE).
bool IsRetryable(const ClientStatus& status);

// ToolpathRunner runs jobs: remotely (PocketingClient) or in process
// (EmbeddedRunner).
class ToolpathRunner {
 public:
  virtual ~ToolpathRunner() = default;

  // Generate runs one job and hands every event to `on_event` as it
  // arrives; the result is how the job ended (OK after the summary).
  virtual ClientStatus Generate(const v1::GenerateToolpathRequest& request,
                                const EventCallback& on_event) = 0;
};

// PocketingClient calls one pocketd. Thread-safe (gRPC channels and stubs
// are); each call blocks its calling thread.
class PocketingClient final : public ToolpathRunner {
 public:
  // Connect returns a client of `target` ("host:port"; TLS when options.tls
  // says so, else plaintext). It does
  // not wait for the connection: the first call makes it (and retries while
  // the server is not up yet, within the retry policy).
  static std::unique_ptr<PocketingClient> Connect(const std::string& target,
                                                  const ClientOptions& options = {});

  // PocketingClient uses `channel` (for tests that build their own).
  PocketingClient(std::shared_ptr<grpc::Channel> channel, const ClientOptions& options);

  ClientStatus Generate(const v1::GenerateToolpathRequest& request,
                        const EventCallback& on_event) override;

  // GetServerInfo fills *info with the server's version, schemes and limits.
  ClientStatus GetServerInfo(v1::GetServerInfoResponse* info);

  // CheckHealth asks grpc.health.v1.Health/Check about `service` ("" : the
  // whole server) and stores the answer in *serving_status. It waits for the
  // connection until `timeout` (0: options' unary_deadline) and is not
  // retried; UNAVAILABLE or DEADLINE_EXCEEDED when no server answered within
  // it.
  ClientStatus CheckHealth(const std::string& service,
                           grpc::health::v1::HealthCheckResponse::ServingStatus* serving_status,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(0));

  // channel returns the channel the client uses.
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

 private:
  // Retrying calls `attempt` (which returns the decoded status and whether it
  // may be retried) under the retry policy.
  ClientStatus Retrying(const std::function<ClientStatus(bool* may_retry)>& attempt);

  // Prepare sets a call's token metadata.
  void Prepare(grpc::ClientContext* context) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::PocketingService::Stub> stub_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

// PocketingChannelArguments returns the channel arguments PocketingClient
// uses: reconnect backoff starting at the retry policy's initial backoff (so
// that a retry after a refused connection really tries to connect again) and
// capped at its max_backoff, and no limit on received message size beyond
// 64 MiB (a level of a large pocket can be several MiB).
grpc::ChannelArguments PocketingChannelArguments(const RetryPolicy& policy);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_POCKETING_CLIENT_H_
