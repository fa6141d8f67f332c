// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/rpc_status.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace pocketing::server {
namespace {

std::string Bounded(const std::string& text) {
  if (text.size() <= kMaxDescriptionBytes) return text;
  size_t cut = kMaxDescriptionBytes - 3;
  // Do not cut a UTF-8 sequence in half (continuation bytes are 10xxxxxx).
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return text.substr(0, cut) + "...";
}

grpc::Status WithDetail(grpc::StatusCode code, const std::string& message,
                        const google::protobuf::Message& detail) {
  google::rpc::Status rpc;
  rpc.set_code(static_cast<int>(code));
  rpc.set_message(message);
  rpc.add_details()->PackFrom(detail);
  return grpc::Status(code, message, rpc.SerializeAsString());
}

template <typename Detail>
std::optional<Detail> FindDetail(const grpc::Status& status) {
  std::optional<google::rpc::Status> rpc = ParseRpcStatus(status);
  if (!rpc) return std::nullopt;
  for (const google::protobuf::Any& any : rpc->details()) {
    Detail detail;
    if (any.Is<Detail>() && any.UnpackTo(&detail)) return detail;
  }
  return std::nullopt;
}

}  // namespace

grpc::Status BadRequestStatus(const std::vector<FieldViolation>& violations) {
  google::rpc::BadRequest bad_request;
  const size_t shown =
      violations.size() <= kMaxFieldViolations ? violations.size() : kMaxFieldViolations - 1;
  for (size_t i = 0; i < shown; ++i) {
    google::rpc::BadRequest::FieldViolation* v = bad_request.add_field_violations();
    v->set_field(violations[i].field);
    v->set_description(Bounded(violations[i].description));
  }
  if (shown < violations.size()) {
    google::rpc::BadRequest::FieldViolation* v = bad_request.add_field_violations();
    v->set_field(violations[shown].field);
    v->set_description(absl::StrCat("and ", violations.size() - shown,
                                    " more violations not listed (fix the ones above first)"));
  }
  std::string message = "invalid request";
  if (!violations.empty()) {
    message = absl::StrCat("invalid request: ", violations[0].field, ": ",
                           Bounded(violations[0].description));
    if (violations.size() > 1) absl::StrAppend(&message, " (and ", violations.size() - 1, " more)");
  }
  return WithDetail(grpc::StatusCode::INVALID_ARGUMENT, message, bad_request);
}

grpc::Status ErrorInfoStatus(grpc::StatusCode code, const std::string& message,
                             const std::string& reason,
                             const std::map<std::string, std::string>& metadata) {
  google::rpc::ErrorInfo info;
  info.set_reason(reason);
  info.set_domain(kErrorDomain);
  for (const auto& [key, value] : metadata) (*info.mutable_metadata())[key] = value;
  return WithDetail(code, message, info);
}

std::optional<google::rpc::Status> ParseRpcStatus(const grpc::Status& status) {
  if (status.error_details().empty()) return std::nullopt;
  google::rpc::Status rpc;
  if (!rpc.ParseFromString(status.error_details())) return std::nullopt;
  return rpc;
}

std::optional<google::rpc::BadRequest> FindBadRequest(const grpc::Status& status) {
  return FindDetail<google::rpc::BadRequest>(status);
}

std::optional<google::rpc::ErrorInfo> FindErrorInfo(const grpc::Status& status) {
  return FindDetail<google::rpc::ErrorInfo>(status);
}

}  // namespace pocketing::server
