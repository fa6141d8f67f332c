// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/pocketing_client.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>
#include <utility>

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

std::unique_ptr<PocketingClient> PocketingClient::Connect(const std::string& target,
                                                          const ClientOptions& options) {
  return std::make_unique<PocketingClient>(
      grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(),
                                PocketingChannelArguments(options.retry)),
      options);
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
    return DecodeStatus(reader->Finish());
  });
}

ClientStatus PocketingClient::GetServerInfo(v1::GetServerInfoResponse* info) {
  return Retrying([&](bool*) {
    grpc::ClientContext context;
    context.set_deadline(DeadlineAfter(options_.unary_deadline));
    return DecodeStatus(stub_->GetServerInfo(&context, v1::GetServerInfoRequest(), info));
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
  ClientStatus status = DecodeStatus(health_->Check(&context, request, &response));
  *serving_status =
      status.ok() ? response.status() : grpc::health::v1::HealthCheckResponse::UNKNOWN;
  return status;
}

}  // namespace pocketing::client
