// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// rpc_status.h: gRPC statuses that carry google.rpc error details the
// standard way: a google.rpc.Status (same code and message, details packed as
// Any) serialized into grpc::Status::error_details(), which gRPC sends as the
// `grpc-status-details-bin` trailer.
//
// Trailers are small (gRPC refuses metadata beyond a few KiB by default), so
// every builder here bounds what it puts in: at most kMaxFieldViolations
// violations, descriptions cut at kMaxDescriptionBytes.

#ifndef POCKETING_SERVER_RPC_STATUS_H_
#define POCKETING_SERVER_RPC_STATUS_H_

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpcpp/support/status.h"

namespace pocketing::server {

// kErrorDomain is the google.rpc.ErrorInfo domain of this service's errors.
inline constexpr char kErrorDomain[] = "pocketing.v1";

// kMaxFieldViolations is the most field violations a BadRequest carries; when
// there are more, the last one says how many were left out.
inline constexpr size_t kMaxFieldViolations = 8;

// kMaxDescriptionBytes bounds each description (longer ones end in "...").
inline constexpr size_t kMaxDescriptionBytes = 240;

// FieldViolation is one invalid request field: `field` is its path in the
// request message ("pocket.islands[2].segments[0].arc.radius", "stepover"),
// `description` says what is wrong and what is allowed.
struct FieldViolation {
  std::string field;
  std::string description;
};

// BadRequestStatus returns INVALID_ARGUMENT with a google.rpc.BadRequest
// holding `violations` (bounded as above). The status message names the
// first violation and the count. `violations` must not be empty.
grpc::Status BadRequestStatus(const std::vector<FieldViolation>& violations);

// ErrorInfoStatus returns `code` with `message` and a google.rpc.ErrorInfo
// {reason, domain = kErrorDomain, metadata}.
grpc::Status ErrorInfoStatus(grpc::StatusCode code, const std::string& message,
                             const std::string& reason,
                             const std::map<std::string, std::string>& metadata);

// ParseRpcStatus returns the google.rpc.Status in a status's binary error
// details, or nullopt when there is none or it does not parse.
std::optional<google::rpc::Status> ParseRpcStatus(const grpc::Status& status);

// FindBadRequest returns the first google.rpc.BadRequest detail of a status.
std::optional<google::rpc::BadRequest> FindBadRequest(const grpc::Status& status);

// FindErrorInfo returns the first google.rpc.ErrorInfo detail of a status.
std::optional<google::rpc::ErrorInfo> FindErrorInfo(const grpc::Status& status);

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_RPC_STATUS_H_
