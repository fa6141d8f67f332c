// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// job_runner.h: THE way a GenerateToolpathRequest becomes its stream of
// GenerateToolpathResponse events. pocketd's workers and the client's embedded
// mode both call it, so a job's events are the same whether it ran remotely or
// in process.
//
// A job has two steps:
//  1. PrepareJob: validation (validation.h), conversion, the prepared
//     boundary, the grid plan and the admission check against max_grid_nodes.
//     Cost: linear in the request's size (bounded by the segment limit); the
//     grid is planned, not allocated.
//  2. RunPreparedJob: the solver. Emits one level event per level as soon as
//     core has it, then the summary. A job with machining options runs
//     core's GenerateMachiningPlan instead: the same level events, and one
//     passes event per batch of passes core makes final (outside-in: after
//     the levels that made them final; the rest after the last level), then
//     the summary with its MachiningSummary. Without machining options
//     nothing but the levels is computed (no coverage field, no planner), so
//     such jobs run exactly as before.
// The event stream of a job is AcceptedEvent(job), the levels (and passes),
// the summary; RunJob does all of it in one call.
//
// No logging and no gRPC server classes here: errors are grpc::Status values
// (with google.rpc details, see rpc_status.h) that the caller logs or returns.

#ifndef POCKETING_SERVER_JOB_RUNNER_H_
#define POCKETING_SERVER_JOB_RUNNER_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "core/grid.h"
#include "core/machining.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "grpcpp/support/status.h"
#include "pocketing/v1/pocketing.pb.h"
#include "server/validation.h"

namespace pocketing::server {

// kDefaultMaxGridNodes is the default limit on a job's grid: 4096^2 nodes,
// a few hundred MiB of solver state per job.
inline constexpr uint64_t kDefaultMaxGridNodes = uint64_t{4096} * 4096;

// JobLimits are what a job may ask for.
struct JobLimits {
  RequestLimits request;
  // max_grid_nodes bounds width * height of the grid. A request with
  // grid_resolution 0 gets the resolution core chooses within this bound; an
  // explicit resolution beyond it is refused.
  uint64_t max_grid_nodes = kDefaultMaxGridNodes;
};

// PreparedJob is a request that passed validation and admission: what the
// solver needs and nothing else. Immutable once prepared.
struct PreparedJob {
  std::string job_id;
  std::string label;
  Boundary boundary;
  ToolpathOptions options;
  Grid grid;
  // grid_choice says which h the grid has and why (DescribeGridChoice).
  std::string grid_choice;
  // machining is set when the request asked for a plan (its coverage grid
  // capped at the job's max_grid_nodes).
  std::optional<MachiningOptions> machining;
};

// PrepareJob validates `request` and prepares it as job `job_id`. Returns OK
// and fills *job, or:
//  - INVALID_ARGUMENT with a google.rpc.BadRequest naming every violated
//    field (validation.h);
//  - RESOURCE_EXHAUSTED with a google.rpc.ErrorInfo (reason GRID_TOO_LARGE,
//    metadata requested_nodes and max_grid_nodes) when the grid would exceed
//    limits.max_grid_nodes; nothing is allocated for the grid;
//  - INTERNAL when core plans no grid for a valid request (a bug).
grpc::Status PrepareJob(const v1::GenerateToolpathRequest& request, const JobLimits& limits,
                        std::string job_id, PreparedJob* job);

// AcceptedEvent returns the first event of a prepared job's stream.
v1::GenerateToolpathResponse AcceptedEvent(const PreparedJob& job);

// EventSink receives each event of a job in stream order. Returning false
// stops the job: RunPreparedJob then returns CANCELLED.
using EventSink = std::function<bool(v1::GenerateToolpathResponse&& event)>;

// JobOutcome is what a run reports besides its events (for the caller's log).
struct JobOutcome {
  uint32_t levels_emitted = 0;
  // passes_emitted counts the passes sent (machining jobs).
  uint32_t passes_emitted = 0;
  // run_seconds is the wall time of RunPreparedJob.
  double run_seconds = 0.0;
  // summary is the summary event's content when the job completed.
  v1::JobSummary summary;
};

// RunPreparedJob solves a prepared job, emitting one level event per level in
// increasing offset and then one summary event through `sink`.
// `queue_seconds` is how long the job waited before it ran (reported in the
// summary). `stop` is polled by the solver (every few thousand nodes and
// between levels); when it returns true the job ends within one level's work
// with CANCELLED and all its solver memory freed. Other results: OK after
// the summary; RESOURCE_EXHAUSTED when memory runs out; INTERNAL when the
// solver fails. Thread-safe: different jobs may run concurrently, and
// `job` is only read.
grpc::Status RunPreparedJob(const PreparedJob& job, double queue_seconds, const EventSink& sink,
                            const StopRequested& stop = nullptr, JobOutcome* outcome = nullptr);

// RunJob is PrepareJob, the accepted event, then RunPreparedJob with a queue
// time of 0: the whole job in the calling thread (the client's embedded mode).
grpc::Status RunJob(const v1::GenerateToolpathRequest& request, const JobLimits& limits,
                    std::string job_id, const EventSink& sink, const StopRequested& stop = nullptr,
                    JobOutcome* outcome = nullptr);

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_JOB_RUNNER_H_
