// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// plan_job.h: real machining plans for the writer tests, made in process by
// the server's job runner (the embedded mode's path, no network).

#ifndef POCKETING_TESTS_CLIENT_PLAN_JOB_H_
#define POCKETING_TESTS_CLIENT_PLAN_JOB_H_

#include <gtest/gtest.h>

#include <vector>

#include "pocketing/v1/pocketing.pb.h"
#include "server/job_runner.h"
#include "tests/client/synthetic_job.h"

namespace pocketing::client::testing {

// SquarePlanRequest is the 50 x 50 square [0, 50]^2 at R 5, S 9.5 (S just
// below 2R: corner cusps between levels), exact scheme, with `machining`.
inline v1::GenerateToolpathRequest SquarePlanRequest(const v1::MachiningOptions& machining) {
  v1::GenerateToolpathRequest r;
  *r.mutable_pocket()->mutable_boundary() = SquareLoop(0, 0, 50, 50);
  r.set_tool_radius(5);
  r.set_stepover(9.5);
  r.set_scheme(v1::SCHEME_EXACT);
  r.set_label("square plan");
  *r.mutable_machining() = machining;
  return r;
}

// RunPlan returns the whole stream of `request` (failing the test when the
// job fails).
inline std::vector<v1::GenerateToolpathResponse> RunPlan(
    const v1::GenerateToolpathRequest& request) {
  std::vector<v1::GenerateToolpathResponse> events;
  const grpc::Status status =
      server::RunJob(request, server::JobLimits(), "plan-1", [&](v1::GenerateToolpathResponse&& e) {
        events.push_back(std::move(e));
        return true;
      });
  EXPECT_TRUE(status.ok()) << status.error_message();
  return events;
}

// Passes returns every pass of a stream in order.
inline std::vector<const v1::MachiningPass*> Passes(
    const std::vector<v1::GenerateToolpathResponse>& events) {
  std::vector<const v1::MachiningPass*> out;
  for (const v1::GenerateToolpathResponse& e : events) {
    if (!e.has_passes()) continue;
    for (const v1::MachiningPass& p : e.passes().passes()) out.push_back(&p);
  }
  return out;
}

}  // namespace pocketing::client::testing

#endif  // POCKETING_TESTS_CLIENT_PLAN_JOB_H_
