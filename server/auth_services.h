// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// auth_services.h: the bearer-token check shared by every service, and the
// health and reflection services of `pocketd --auth-health`, which ask for
// a token as PocketingService does (gRPC's own health and reflection
// services, used without --auth-health, let every caller in).

#ifndef POCKETING_SERVER_AUTH_SERVICES_H_
#define POCKETING_SERVER_AUTH_SERVICES_H_

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/impl/server_builder_option.h"
#include "server/client_auth.h"

namespace pocketing::server {

// kReflectionService is the service name of gRPC server reflection (v1alpha,
// what gRPC 1.51's plugin and grpcurl speak).
inline constexpr char kReflectionService[] = "grpc.reflection.v1alpha.ServerReflection";

// AuthenticateMetadata checks a call's `authorization: Bearer <token>`
// metadata against `tokens`: OK with *client filled in, or UNAUTHENTICATED
// saying what is wrong (never quoting the token).
grpc::Status AuthenticateMetadata(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata,
                                  const TokenStore& tokens, ClientIdentity* client);

// AuthHealthService is grpc.health.v1.Health with a token check on Check
// and Watch (UNAUTHENTICATED without a valid token). The serving statuses
// behave as gRPC's default service: "" is SERVING at the start,
// SetServingStatus(bool) sets every service, after Shutdown everything is
// NOT_SERVING for good, and an unknown service is NOT_FOUND (Check) or
// SERVICE_UNKNOWN (Watch). Thread-safe; `tokens` must outlive it.
class AuthHealthService final : public grpc::health::v1::Health::Service {
 public:
  explicit AuthHealthService(const TokenStore* tokens);

  grpc::Status Check(grpc::ServerContext* context,
                     const grpc::health::v1::HealthCheckRequest* request,
                     grpc::health::v1::HealthCheckResponse* response) override;

  // Watch streams the service's status now and at every change until the
  // call is cancelled (it looks for a cancel every 200 ms).
  grpc::Status Watch(grpc::ServerContext* context,
                     const grpc::health::v1::HealthCheckRequest* request,
                     grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>* writer) override;

  // SetServingStatus sets one service's status, or every service's.
  void SetServingStatus(const std::string& service, bool serving);
  void SetServingStatus(bool serving);

  // Shutdown makes every service NOT_SERVING and ignores later changes.
  void Shutdown();

  // Interface returns a HealthCheckServiceInterface that forwards to this
  // service, for grpc::HealthCheckServiceServerBuilderOption (the server
  // owns it; this service must outlive the server).
  std::unique_ptr<grpc::HealthCheckServiceInterface> Interface();

 private:
  using ServingStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;
  ServingStatus StatusLocked(const std::string& service) const;

  const TokenStore* const tokens_;
  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::map<std::string, bool> serving_;
  bool shutdown_ = false;
};

// AuthReflectionService is grpc.reflection.v1alpha.ServerReflection with a
// token check when the call starts (UNAUTHENTICATED without a valid token).
// It answers from the process's generated descriptor pool: list_services
// (the names given), file_by_filename, file_containing_symbol,
// file_containing_extension and all_extension_numbers_of_type; each file
// with the dependencies not yet sent on the stream, as gRPC's service does.
// `tokens` must outlive it.
class AuthReflectionService final : public grpc::Service {
 public:
  AuthReflectionService(const TokenStore* tokens, std::vector<std::string> services);

  // Answer returns the serialized ServerReflectionResponse to the
  // serialized ServerReflectionRequest `request` (`sent`: the files sent on
  // this stream so far, updated), or false when `request` does not parse.
  bool Answer(const std::string& request, std::set<std::string>* sent, std::string* response) const;

 private:
  class Reactor;
  const TokenStore* const tokens_;
  const std::vector<std::string> services_;
};

// WithoutReflectionPlugin is a server builder option that takes gRPC's
// reflection plugin (enabled process-wide by
// InitProtoReflectionServerBuilderPlugin) out of one server, so that
// AuthReflectionService can take its place.
class WithoutReflectionPlugin final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments* args) override;
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_AUTH_SERVICES_H_
