// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/job_runner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <limits>
#include <new>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/convert.h"
#include "server/internal/fault_injection.h"
#include "server/rpc_status.h"

namespace pocketing::server {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// ToGrpc maps an absl status onto the same canonical code (both follow
// google.rpc.Code).
grpc::Status ToGrpc(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

grpc::Status GridTooLarge(double requested, uint64_t limit, double h) {
  return ErrorInfoStatus(
      grpc::StatusCode::RESOURCE_EXHAUSTED,
      absl::StrFormat("grid of %.0f nodes at grid_resolution %.10g exceeds this server's limit "
                      "of %d nodes (GetServerInfo.max_grid_nodes); use a coarser "
                      "grid_resolution or 0 to let the server choose",
                      requested, h, limit),
      "GRID_TOO_LARGE",
      {{"requested_nodes", absl::StrFormat("%.0f", requested)},
       {"max_grid_nodes", absl::StrCat(limit)}});
}

// g_fault_hook is the test seam's hook (internal/fault_injection.h).
std::atomic<internal::SolverFaultHook> g_fault_hook{nullptr};

void RunFaultHook(const PreparedJob& job, int64_t level) {
  if (internal::SolverFaultHook hook = g_fault_hook.load(std::memory_order_acquire)) {
    hook(job, level);
  }
}

// SendSummary sends a finished job's summary event and fills `out`;
// `plan`, when given, fills its machining summary.
grpc::Status SendSummary(const PreparedJob& job, ToolpathSummary& result, double queue_seconds,
                         Clock::time_point start, const EventSink& sink, JobOutcome& out,
                         const MachiningSummary* plan = nullptr) {
  v1::GenerateToolpathResponse event;
  v1::JobSummary* summary = event.mutable_summary();
  summary->set_level_count(result.level_count);
  summary->set_grid_nodes(result.grid.node_count());
  summary->set_queue_seconds(queue_seconds);
  summary->set_initialize_seconds(result.initialize_seconds);
  summary->set_march_seconds(result.march_seconds);
  summary->set_contour_seconds(result.contour_seconds);
  for (std::string& w : result.warnings) summary->add_warnings(std::move(w));
  summary->set_label(job.label);
  summary->set_job_id(job.job_id);
  summary->set_max_distance(result.max_distance);
  summary->set_initialized_nodes(result.initialized_nodes);
  summary->set_marched_nodes(result.marched_nodes);
  summary->set_grid_choice(job.grid_choice);
  summary->set_certified_levels(result.certified_levels);
  summary->set_certify_squares(result.certify_squares);
  summary->set_certify_distances(result.certify_distances);
  summary->set_certify_seconds(result.certify_seconds);
  if (plan != nullptr) ToProtoMachiningSummary(*plan, summary->mutable_machining());
  out.run_seconds = SecondsSince(start);
  summary->set_total_seconds(queue_seconds + out.run_seconds);
  out.summary = *summary;
  if (!sink(std::move(event))) {
    return grpc::Status(grpc::StatusCode::CANCELLED, "job stopped before its summary was sent");
  }
  return grpc::Status::OK;
}

}  // namespace

namespace internal {

SolverFaultHook SetSolverFaultHookForTesting(SolverFaultHook hook) {
  return g_fault_hook.exchange(hook, std::memory_order_acq_rel);
}

}  // namespace internal

grpc::Status PrepareJob(const v1::GenerateToolpathRequest& request, const JobLimits& limits,
                        std::string job_id, PreparedJob* job) {
  try {
    Pocket pocket;
    const std::vector<FieldViolation> violations =
        ValidateRequest(request, limits.request, &pocket);
    if (!violations.empty()) return BadRequestStatus(violations);

    ToolpathOptions options = ToCoreOptions(request);
    // The exact rebuild of a level may visit as many squares as the server
    // allows grid nodes (each one exact distance).
    options.certify_max_squares = limits.max_grid_nodes;
    // Refuse an explicit resolution whose grid is too large before anything
    // is built: GridNodeCount only does arithmetic on the outer loop's box.
    if (options.grid_resolution > 0.0) {
      const double requested = GridNodeCount(OuterBox(pocket), options.grid_resolution);
      if (requested > static_cast<double>(limits.max_grid_nodes)) {
        return GridTooLarge(requested, limits.max_grid_nodes, options.grid_resolution);
      }
    }

    Boundary boundary = Boundary::Build(pocket, options.tolerance);
    const Grid grid = PlanGrid(boundary.bounds(), options, limits.max_grid_nodes);
    if (grid.node_count() > limits.max_grid_nodes) {
      return GridTooLarge(static_cast<double>(grid.node_count()), limits.max_grid_nodes, grid.h);
    }
    if (grid.width == 0 || grid.height == 0) {
      return grpc::Status(grpc::StatusCode::INTERNAL,
                          "core planned no grid for a valid request (please report this)");
    }
    // A cap the solver never reaches (LevelCountBound), so that every job
    // ends even if rounding kept an offset from growing.
    const double bound = RequestLevelBound(request, boundary.bounds(), grid.h);
    if (bound < static_cast<double>(std::numeric_limits<uint32_t>::max()) &&
        (options.max_levels == 0 || options.max_levels > bound)) {
      options.max_levels = static_cast<uint32_t>(bound);
    }
    if (request.has_machining()) {
      MachiningOptions machining =
          ToCoreMachiningOptions(request.machining(), limits.max_grid_nodes);
      // validation.cc checked every field; core's own check is the backstop.
      if (absl::Status st = CheckMachiningOptions(machining, options.tool_radius); !st.ok()) {
        return BadRequestStatus({{"machining", std::string(st.message())}});
      }
      job->machining = machining;
    }
    job->job_id = std::move(job_id);
    job->label = request.label();
    job->boundary = std::move(boundary);
    job->options = options;
    job->grid = grid;
    job->grid_choice = DescribeGridChoice(job->boundary.bounds(), options, limits.max_grid_nodes);
  } catch (const std::bad_alloc&) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        "out of memory while preparing the pocket");
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        absl::StrCat("preparing the pocket failed: ", e.what()));
  } catch (...) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "preparing the pocket failed: an exception that is not a std::exception");
  }
  return grpc::Status::OK;
}

v1::GenerateToolpathResponse AcceptedEvent(const PreparedJob& job) {
  v1::GenerateToolpathResponse event;
  v1::JobAccepted* accepted = event.mutable_accepted();
  accepted->set_job_id(job.job_id);
  accepted->set_grid_width(job.grid.width);
  accepted->set_grid_height(job.grid.height);
  accepted->set_grid_resolution(job.grid.h);
  ToProtoPoint(job.grid.origin, accepted->mutable_grid_origin());
  accepted->set_scheme(ToProtoScheme(job.options.scheme));
  return event;
}

grpc::Status RunPreparedJob(const PreparedJob& job, double queue_seconds, const EventSink& sink,
                            const StopRequested& stop, JobOutcome* outcome) {
  const Clock::time_point start = Clock::now();
  JobOutcome local;
  JobOutcome& out = outcome != nullptr ? *outcome : local;
  out = JobOutcome{};

  if (stop && stop()) {
    out.run_seconds = SecondsSince(start);
    return grpc::Status(grpc::StatusCode::CANCELLED, "job stopped before it started");
  }

  const LevelSink level_sink = [&job, &sink, &out](OffsetLevel&& level) {
    RunFaultHook(job, level.index);
    v1::GenerateToolpathResponse event;
    ToProtoLevel(std::move(level), event.mutable_level());
    if (!sink(std::move(event))) return false;
    ++out.levels_emitted;
    return true;
  };

  // Everything that may throw runs in here: a job that throws ends with a
  // status, never takes its worker thread down, and never sends a summary.
  try {
    RunFaultHook(job, internal::kBeforeSolve);
    if (job.machining) {
      const PassSink pass_sink = [&sink, &out](std::vector<MachiningPass>&& passes) {
        v1::GenerateToolpathResponse event;
        v1::MachiningPasses* batch = event.mutable_passes();
        batch->mutable_passes()->Reserve(static_cast<int>(passes.size()));
        uint32_t index = out.passes_emitted;
        for (MachiningPass& pass : passes)
          ToProtoPass(std::move(pass), index++, batch->add_passes());
        if (!sink(std::move(event))) return false;
        out.passes_emitted = index;
        return true;
      };
      absl::StatusOr<MachiningSummary> plan = GenerateMachiningPlan(
          job.boundary, job.options, *job.machining, job.grid, level_sink, pass_sink, stop);
      if (!plan.ok()) {
        out.run_seconds = SecondsSince(start);
        return ToGrpc(plan.status());
      }
      // The plan's warnings include the solver's (GenerateMachiningPlan
      // appends them), so they replace the solver summary's.
      plan->toolpath.warnings = std::move(plan->warnings);
      return SendSummary(job, plan->toolpath, queue_seconds, start, sink, out, &*plan);
    }
    absl::StatusOr<ToolpathSummary> result =
        GenerateToolpath(job.boundary, job.options, job.grid, level_sink, stop);
    if (!result.ok()) {
      out.run_seconds = SecondsSince(start);
      return ToGrpc(result.status());
    }
    return SendSummary(job, *result, queue_seconds, start, sink, out);
  } catch (const std::bad_alloc&) {
    out.run_seconds = SecondsSince(start);
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("out of memory solving a grid of ", job.grid.node_count(), " nodes"));
  } catch (const std::exception& e) {
    out.run_seconds = SecondsSince(start);
    return grpc::Status(grpc::StatusCode::INTERNAL, absl::StrCat("solver failed: ", e.what()));
  } catch (...) {
    out.run_seconds = SecondsSince(start);
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "solver failed: an exception that is not a std::exception");
  }
}

grpc::Status RunJob(const v1::GenerateToolpathRequest& request, const JobLimits& limits,
                    std::string job_id, const EventSink& sink, const StopRequested& stop,
                    JobOutcome* outcome) {
  PreparedJob job;
  grpc::Status status = PrepareJob(request, limits, std::move(job_id), &job);
  if (!status.ok()) return status;
  if (!sink(AcceptedEvent(job))) {
    return grpc::Status(grpc::StatusCode::CANCELLED, "job stopped before it started");
  }
  return RunPreparedJob(job, 0.0, sink, stop, outcome);
}

}  // namespace pocketing::server
