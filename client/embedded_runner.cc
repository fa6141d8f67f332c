// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/embedded_runner.h"

#include <string>
#include <utility>

#include "absl/strings/str_cat.h"

namespace pocketing::client {

ClientStatus EmbeddedRunner::Generate(const v1::GenerateToolpathRequest& request,
                                      const EventCallback& on_event) {
  std::string job_id = absl::StrCat("embedded-", next_job_++);
  bool stopped = false;
  const server::EventSink sink = [&](v1::GenerateToolpathResponse&& event) {
    if (on_event(event)) return true;
    stopped = true;
    return false;
  };
  const grpc::Status status = server::RunJob(request, limits_, std::move(job_id), sink);
  if (stopped) return MakeClientStatus(grpc::StatusCode::CANCELLED, "stopped by the caller");
  return DecodeStatus(status);
}

}  // namespace pocketing::client
