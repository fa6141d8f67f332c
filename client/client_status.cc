// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/client_status.h"

#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace pocketing::client {

std::string StatusCodeName(grpc::StatusCode code) {
  // gRPC's codes and Abseil's are both google.rpc.Code, value for value.
  std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
  // Abseil names no other number ("" for them); the client says which.
  if (name.empty()) return absl::StrCat("CODE_", static_cast<int>(code));
  return name;
}

std::string ClientStatus::ToString() const {
  std::string text = absl::StrCat(StatusCodeName(code), ": ",
                                  message.empty() ? std::string("(no message)") : message);
  for (const RequestFieldViolation& v : field_violations) {
    absl::StrAppend(&text, "\n  ", v.field.empty() ? std::string("(request)") : v.field, ": ",
                    v.description);
  }
  if (!error_reason.empty()) {
    absl::StrAppend(&text, "\n  reason: ", error_reason);
    for (const auto& [key, value] : error_metadata) absl::StrAppend(&text, " ", key, "=", value);
  }
  if (details_undecodable) absl::StrAppend(&text, "\n  (error details present but undecodable)");
  if (attempts > 1) absl::StrAppend(&text, "\n  after ", attempts, " attempts");
  return text;
}

ClientStatus DecodeStatus(const grpc::Status& status) {
  ClientStatus out;
  out.code = status.error_code();
  out.message = status.error_message();
  out.attempts = 1;
  if (status.ok() || status.error_details().empty()) return out;
  google::rpc::Status rpc;
  if (!rpc.ParseFromString(status.error_details())) {
    out.details_undecodable = true;
    return out;
  }
  bool have_info = false;
  for (const google::protobuf::Any& detail : rpc.details()) {
    if (detail.Is<google::rpc::BadRequest>()) {
      google::rpc::BadRequest bad;
      if (!detail.UnpackTo(&bad)) {
        out.details_undecodable = true;
        continue;
      }
      for (const google::rpc::BadRequest::FieldViolation& v : bad.field_violations()) {
        out.field_violations.push_back({v.field(), v.description()});
      }
    } else if (detail.Is<google::rpc::ErrorInfo>() && !have_info) {
      google::rpc::ErrorInfo info;
      if (!detail.UnpackTo(&info)) {
        out.details_undecodable = true;
        continue;
      }
      have_info = true;
      out.error_reason = info.reason();
      out.error_metadata.insert(info.metadata().begin(), info.metadata().end());
    }
  }
  return out;
}

ClientStatus MakeClientStatus(grpc::StatusCode code, std::string message) {
  ClientStatus out;
  out.code = code;
  out.message = std::move(message);
  return out;
}

}  // namespace pocketing::client
