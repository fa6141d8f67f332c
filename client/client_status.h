// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// client_status.h: how a call (remote or embedded) ended, as the client sees
// it: the gRPC status code and message and the google.rpc error details the
// server attached (server/rpc_status.h: a google.rpc.Status serialized into
// grpc::Status::error_details(), the `grpc-status-details-bin` trailer),
// decoded: every google.rpc.BadRequest field violation and the
// google.rpc.ErrorInfo reason and metadata.

#ifndef POCKETING_CLIENT_CLIENT_STATUS_H_
#define POCKETING_CLIENT_CLIENT_STATUS_H_

#include <map>
#include <string>
#include <vector>

#include "grpcpp/support/status.h"

namespace pocketing::client {

// StatusCodeName returns the canonical name of a code ("INVALID_ARGUMENT");
// "CODE_<n>" for a number gRPC does not define.
std::string StatusCodeName(grpc::StatusCode code);

// RequestFieldViolation is one google.rpc.BadRequest.FieldViolation: `field`
// is the request path the server named ("pocket.islands[0].segments[2]",
// "stepover"), `description` what is wrong with it.
struct RequestFieldViolation {
  std::string field;
  std::string description;
};

// ClientStatus is the end of a call: OK, or the code, message and decoded
// details of the error.
struct ClientStatus {
  grpc::StatusCode code = grpc::StatusCode::OK;
  std::string message;
  // field_violations: every violation of every google.rpc.BadRequest detail,
  // in the order the server sent them.
  std::vector<RequestFieldViolation> field_violations;
  // error_reason and error_metadata: the first google.rpc.ErrorInfo detail
  // ("QUEUE_FULL", "GRID_TOO_LARGE", ...); empty when there is none.
  std::string error_reason;
  std::map<std::string, std::string> error_metadata;
  // details_undecodable: the call carried binary error details that are not
  // a google.rpc.Status (nothing above came from them).
  bool details_undecodable = false;
  // attempts: calls made (1 + retries); 0 when no call was made.
  int attempts = 0;

  // ok reports whether the call succeeded.
  bool ok() const { return code == grpc::StatusCode::OK; }

  // ToString returns "CODE: message", then one line per field violation
  // ("  field: description") and the ErrorInfo reason and metadata, and the
  // attempt count when the call was retried. Never empty.
  std::string ToString() const;
};

// DecodeStatus returns the ClientStatus of a gRPC status (attempts 1).
ClientStatus DecodeStatus(const grpc::Status& status);

// MakeClientStatus returns a status without details (for errors the client
// finds itself).
ClientStatus MakeClientStatus(grpc::StatusCode code, std::string message);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_CLIENT_STATUS_H_
