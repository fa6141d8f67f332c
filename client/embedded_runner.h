// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// embedded_runner.h: jobs run in process, with no server and no network,
// through server/job_runner.h RunJob: the same function a pocketd worker
// runs, so for the same request and limits the events are those pocketd
// streams, except JobAccepted.job_id, JobSummary.job_id and the JobSummary
// timings (*_seconds). Errors carry the same google.rpc details, decoded
// the same way as a remote call's.

#ifndef POCKETING_CLIENT_EMBEDDED_RUNNER_H_
#define POCKETING_CLIENT_EMBEDDED_RUNNER_H_

#include <cstdint>

#include "client/pocketing_client.h"
#include "server/job_runner.h"

namespace pocketing::client {

// EmbeddedRunner runs each job in the calling thread.
class EmbeddedRunner final : public ToolpathRunner {
 public:
  // EmbeddedRunner applies `limits` (use pocketd's defaults, server::JobLimits{},
  // to get what a default pocketd would give).
  explicit EmbeddedRunner(const server::JobLimits& limits = {}) : limits_(limits) {}

  // Generate runs the job; job ids are "embedded-1", "embedded-2", ... in
  // call order. Attempts is 1 (nothing is retried).
  ClientStatus Generate(const v1::GenerateToolpathRequest& request,
                        const EventCallback& on_event) override;

 private:
  server::JobLimits limits_;
  uint64_t next_job_ = 1;
};

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_EMBEDDED_RUNNER_H_
