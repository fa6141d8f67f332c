// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/pocketing_client.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"

namespace pocketing::client {
namespace {

using Clock = std::chrono::steady_clock;

std::chrono::system_clock::time_point DeadlineAfter(std::chrono::milliseconds timeout) {
  return std::chrono::system_clock::now() + timeout;
}

}  // namespace

std::chrono::milliseconds BackoffDelay(const RetryPolicy& policy, int retry) {
  double ms = static_cast<double>(policy.initial_backoff.count());
  for (int k = 1; k < retry && ms < static_cast<double>(policy.max_backoff.count()); ++k) {
    ms *= policy.multiplier;
  }
  ms = std::min(ms, static_cast<double>(policy.max_backoff.count()));
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(std::max(ms, 0.0))));
}

bool IsRetryable(const ClientStatus& status) {
  // CANCELLED reaches here only when the caller did not stop the call (its
  // own stop comes after an event, which forbids a retry): gRPC cancels a
  // call that races with a server's final shutdown before the service has
  // seen it, which is UNAVAILABLE in all but name.
  if (status.code == grpc::StatusCode::UNAVAILABLE || status.code == grpc::StatusCode::CANCELLED) {
    return true;
  }
  return status.code == grpc::StatusCode::RESOURCE_EXHAUSTED &&
         status.error_reason != "GRID_TOO_LARGE";
}

grpc::ChannelArguments PocketingChannelArguments(const RetryPolicy& policy) {
  grpc::ChannelArguments args;
  const int initial = static_cast<int>(std::max<int64_t>(policy.initial_backoff.count(), 10));
  const int max = static_cast<int>(std::max<int64_t>(policy.max_backoff.count(), initial));
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, initial);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, initial);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, max);
  args.SetMaxReceiveMessageSize(64 << 20);
  // Our own retries, not gRPC's transparent ones, decide what is made again.
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 0);
  return args;
}

namespace {

// ReadFile reads a whole file; false when it cannot.
bool ReadFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return false;
  *out = text.str();
  return true;
}

ClientStatus FileError(const char* flag, const std::string& path, const std::string& what) {
  return MakeClientStatus(grpc::StatusCode::INVALID_ARGUMENT,
                          absl::StrCat("--", flag, "=", path, ": ", what));
}

// ReadPem reads a PEM file given by --`flag` and checks that it holds a
// block of `kind`.
ClientStatus ReadPem(const char* flag, const std::string& path, const char* kind,
                     std::string* out) {
  if (!ReadFile(path, out)) return FileError(flag, path, "cannot read");
  const size_t begin = out->find("-----BEGIN ");
  const size_t end = begin == std::string::npos ? begin : out->find("-----", begin + 11);
  if (begin == std::string::npos || end == std::string::npos ||
      out->substr(begin, end - begin).find(kind) == std::string::npos) {
    return FileError(flag, path, absl::StrCat("not a PEM file with a ", kind, " block"));
  }
  return ClientStatus();
}

// CleanToken returns the first non-empty line of `text`, trimmed.
std::string CleanToken(absl::string_view text) {
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    line = absl::StripAsciiWhitespace(line);
    if (!line.empty()) return std::string(line);
  }
  return std::string();
}

bool Contains(const std::string& haystack, absl::string_view needle) {
  return absl::StrContains(absl::AsciiStrToLower(haystack), needle);
}

}  // namespace

ClientStatus LoadSecurityFiles(const SecurityFiles& files, ClientOptions* options) {
  if (files.tls_cert.empty() != files.tls_key.empty()) {
    return MakeClientStatus(grpc::StatusCode::INVALID_ARGUMENT,
                            "--tls-cert and --tls-key go together: give both or neither");
  }
  options->tls = files.tls || !files.tls_ca.empty() || !files.tls_cert.empty();
  if (!files.tls_ca.empty()) {
    ClientStatus s = ReadPem("tls-ca", files.tls_ca, "CERTIFICATE", &options->tls_root_pem);
    if (!s.ok()) return s;
  }
  if (!files.tls_cert.empty()) {
    ClientStatus s = ReadPem("tls-cert", files.tls_cert, "CERTIFICATE", &options->tls_cert_pem);
    if (!s.ok()) return s;
    s = ReadPem("tls-key", files.tls_key, "PRIVATE KEY", &options->tls_key_pem);
    if (!s.ok()) return s;
  }
  if (!files.token_file.empty()) {
    std::string text;
    if (!ReadFile(files.token_file, &text)) {
      return FileError("token-file", files.token_file, "cannot read");
    }
    options->token = CleanToken(text);
    if (options->token.empty()) return FileError("token-file", files.token_file, "holds no token");
  } else if (const char* env = std::getenv("POCKETING_TOKEN"); env != nullptr && *env != '\0') {
    options->token = CleanToken(env);
  }
  for (char c : options->token) {
    if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e) {
      return MakeClientStatus(grpc::StatusCode::INVALID_ARGUMENT,
                              files.token_file.empty()
                                  ? "POCKETING_TOKEN: the token must be printable ASCII"
                                  : absl::StrCat("--token-file=", files.token_file,
                                                 ": the token must be printable ASCII"));
    }
  }
  return ClientStatus();
}

ClientStatus ExplainSecurityFailure(ClientStatus status, const ClientOptions& options) {
  if (status.code == grpc::StatusCode::UNAUTHENTICATED) {
    status.message = absl::StrCat(
        "token refused by the server (",
        options.token.empty() ? "no token was sent: give --token-file or set POCKETING_TOKEN"
                              : "check --token-file or POCKETING_TOKEN",
        "): ", status.message);
    return status;
  }
  if (status.code != grpc::StatusCode::UNAVAILABLE) return status;
  const std::string& m = status.message;
  if (options.tls) {
    if (Contains(m, "certificate_verify_failed") || Contains(m, "certificate verify failed")) {
      status.message = absl::StrCat(
          "TLS failed: the server's certificate is not trusted by --tls-ca or does not carry "
          "the server's name",
          options.tls_server_name.empty() ? "" : absl::StrCat(" (", options.tls_server_name, ")"),
          ": ", m);
    } else if (Contains(m, "certificate") || Contains(m, "alert") || Contains(m, "handshake") ||
               Contains(m, "ssl") || Contains(m, "tls") || Contains(m, "socket closed") ||
               Contains(m, "connection reset") || Contains(m, "end of tcp stream")) {
      status.message = absl::StrCat(
          options.tls_cert_pem.empty()
              ? "TLS failed (the server may require a client certificate: give --tls-cert and "
                "--tls-key; or it does not serve TLS)"
              : "TLS failed (the server may have refused the client certificate --tls-cert: "
                "not signed by its client CA, or expired; or it does not serve TLS)",
          ": ", m);
    }
  } else if (Contains(m, "socket closed") || Contains(m, "connection reset") ||
             Contains(m, "end of tcp stream") || Contains(m, "handshake")) {
    status.message =
        absl::StrCat("the connection was closed (if the server serves TLS, give --tls-ca): ", m);
  }
  return status;
}

std::unique_ptr<PocketingClient> PocketingClient::Connect(const std::string& target,
                                                          const ClientOptions& options) {
  grpc::ChannelArguments args = PocketingChannelArguments(options.retry);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.tls_root_pem;
    ssl.pem_cert_chain = options.tls_cert_pem;
    ssl.pem_private_key = options.tls_key_pem;
    credentials = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty()) {
      args.SetSslTargetNameOverride(options.tls_server_name);
    }
  }
  return std::make_unique<PocketingClient>(grpc::CreateCustomChannel(target, credentials, args),
                                           options);
}

void PocketingClient::Prepare(grpc::ClientContext* context) const {
  if (!options_.token.empty()) {
    context->AddMetadata("authorization", absl::StrCat("Bearer ", options_.token));
  }
}

PocketingClient::PocketingClient(std::shared_ptr<grpc::Channel> channel,
                                 const ClientOptions& options)
    : options_(options),
      channel_(std::move(channel)),
      stub_(v1::PocketingService::NewStub(channel_)),
      health_(grpc::health::v1::Health::NewStub(channel_)) {}

ClientStatus PocketingClient::Retrying(
    const std::function<ClientStatus(bool* may_retry)>& attempt) {
  const Clock::time_point start = Clock::now();
  const int max_attempts = std::max(1, options_.retry.max_attempts);
  std::mt19937_64 random(std::random_device{}());
  std::uniform_real_distribution<double> jitter(-options_.retry.jitter, options_.retry.jitter);
  ClientStatus status;
  for (int n = 1;; ++n) {
    bool may_retry = true;
    status = attempt(&may_retry);
    status.attempts = n;
    if (status.ok() || !may_retry || !IsRetryable(status) || n >= max_attempts) return status;
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
        BackoffDelay(options_.retry, n) * (1.0 + jitter(random)));
    if (Clock::now() + wait - start > options_.retry.max_total) return status;
    std::this_thread::sleep_for(wait);
  }
}

ClientStatus PocketingClient::Generate(const v1::GenerateToolpathRequest& request,
                                       const EventCallback& on_event) {
  return Retrying([&](bool* may_retry) {
    grpc::ClientContext context;
    Prepare(&context);
    if (options_.generate_deadline.count() > 0) {
      context.set_deadline(DeadlineAfter(options_.generate_deadline));
    }
    std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader =
        stub_->GenerateToolpath(&context, request);
    v1::GenerateToolpathResponse event;
    bool stopped = false;
    while (reader->Read(&event)) {
      *may_retry = false;  // the callback has seen this job: never run it again
      if (!on_event(event)) {
        stopped = true;
        context.TryCancel();
        break;
      }
    }
    if (stopped) {
      // After TryCancel the stream ends at once; read it out before Finish.
      while (reader->Read(&event)) {
      }
      reader->Finish();
      return MakeClientStatus(grpc::StatusCode::CANCELLED, "stopped by the caller");
    }
    return ExplainSecurityFailure(DecodeStatus(reader->Finish()), options_);
  });
}

ClientStatus PocketingClient::GetServerInfo(v1::GetServerInfoResponse* info) {
  return Retrying([&](bool*) {
    grpc::ClientContext context;
    Prepare(&context);
    context.set_deadline(DeadlineAfter(options_.unary_deadline));
    return ExplainSecurityFailure(
        DecodeStatus(stub_->GetServerInfo(&context, v1::GetServerInfoRequest(), info)), options_);
  });
}

ClientStatus PocketingClient::CheckHealth(
    const std::string& service,
    grpc::health::v1::HealthCheckResponse::ServingStatus* serving_status,
    std::chrono::milliseconds timeout) {
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfter(timeout.count() > 0 ? timeout : options_.unary_deadline));
  context.set_wait_for_ready(true);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  Prepare(&context);
  ClientStatus status =
      ExplainSecurityFailure(DecodeStatus(health_->Check(&context, request, &response)), options_);
  *serving_status =
      status.ok() ? response.status() : grpc::health::v1::HealthCheckResponse::UNKNOWN;
  return status;
}

}  // namespace pocketing::client
