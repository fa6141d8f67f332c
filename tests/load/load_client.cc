// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/load/load_client.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "grpcpp/grpcpp.h"
#include "pocketing/v1/pocketing.grpc.pb.h"

namespace pocketing::load {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void AddLine(v1::Loop* loop, double x0, double y0, double x1, double y1) {
  v1::Line* line = loop->add_segments()->mutable_line();
  line->mutable_start()->set_x(x0);
  line->mutable_start()->set_y(y0);
  line->mutable_end()->set_x(x1);
  line->mutable_end()->set_y(y1);
}

void AddRectangle(v1::Loop* loop, double x0, double y0, double x1, double y1) {
  AddLine(loop, x0, y0, x1, y0);
  AddLine(loop, x1, y0, x1, y1);
  AddLine(loop, x1, y1, x0, y1);
  AddLine(loop, x0, y1, x0, y0);
}

void AddCircle(v1::Loop* loop, double cx, double cy, double r) {
  v1::Arc* arc = loop->add_segments()->mutable_arc();
  arc->mutable_center()->set_x(cx);
  arc->mutable_center()->set_y(cy);
  arc->set_radius(r);
  arc->set_sweep_angle(2.0 * std::numbers::pi);
}

// Reference is what every OK result of one kind must equal.
struct Reference {
  uint32_t level_count = 0;
  uint64_t marched_nodes = 0;
  double max_distance = 0.0;
  uint32_t grid_width = 0;
  uint32_t grid_height = 0;
};

// Shared is the state the stream threads share.
struct Shared {
  std::mutex mu;
  LoadReport report;
  std::map<JobKind, Reference> references;
  std::vector<grpc::ClientContext*> open;  // calls in flight, for the hang cut-off
  std::condition_variable ended;
  uint32_t streams_ended = 0;
};

// RunCall makes one call, checks it (the rules in load_client.h) and returns
// its status code.
int RunCall(v1::PocketingService::Stub& stub, JobKind kind, bool cancel, const LoadOptions& options,
            Clock::time_point run_start, Shared& shared) {
  v1::GenerateToolpathRequest request = MakeRequest(kind, options.large_grid_nodes);
  if (kind == JobKind::kFile) {
    request = options.file_request;
    request.set_label("load-file");
  }
  CallRecord record;
  record.kind = kind;
  record.cancelled_by_client = cancel;
  std::vector<std::string> violations;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + options.call_deadline);
  {
    std::lock_guard<std::mutex> lock(shared.mu);
    ++shared.report.started;
    shared.open.push_back(&context);
  }
  const Clock::time_point start = Clock::now();
  record.start_seconds = SecondsBetween(run_start, start);
  std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader =
      stub.GenerateToolpath(&context, request);
  v1::GenerateToolpathResponse event;
  std::optional<v1::JobSummary> summary;
  std::optional<v1::JobAccepted> accepted;
  double last_offset = -1.0;
  uint64_t events = 0;
  while (reader->Read(&event)) {
    ++events;
    if (summary.has_value()) violations.push_back("an event after the summary");
    if (event.has_accepted()) {
      if (events != 1) violations.push_back("accepted is not the first event");
      accepted = event.accepted();
    } else if (event.has_level()) {
      if (!accepted.has_value()) violations.push_back("a level before accepted");
      if (event.level().index() != record.levels) {
        violations.push_back(absl::StrCat("level index ", event.level().index(), " where ",
                                          record.levels, " was due"));
      }
      if (!(event.level().offset() > last_offset)) violations.push_back("offsets do not grow");
      last_offset = event.level().offset();
      ++record.levels;
      if (cancel && record.levels == 1) context.TryCancel();
    } else if (event.has_summary()) {
      summary = event.summary();
    } else {
      violations.push_back("an event with nothing set");
    }
    event.Clear();
  }
  const grpc::Status status = reader->Finish();
  record.seconds = SecondsBetween(start, Clock::now());
  record.code = static_cast<int>(status.error_code());
  record.accepted = accepted.has_value();
  record.summary = summary.has_value();

  std::optional<Reference> got;
  if (status.ok()) {
    if (!accepted.has_value()) violations.push_back("OK without accepted");
    if (!summary.has_value()) {
      violations.push_back("OK without a summary (the stream was cut short)");
    } else {
      if (summary->level_count() != record.levels) {
        violations.push_back(absl::StrCat("summary says ", summary->level_count(), " levels, ",
                                          record.levels, " were streamed"));
      }
      if (summary->label() != request.label()) {
        violations.push_back(absl::StrCat("summary of \"", summary->label(), "\" on a call for \"",
                                          request.label(), "\""));
      }
      got = Reference{summary->level_count(), summary->marched_nodes(), summary->max_distance(),
                      accepted.has_value() ? accepted->grid_width() : 0,
                      accepted.has_value() ? accepted->grid_height() : 0};
    }
    if (kind == JobKind::kInvalid) violations.push_back("an invalid request succeeded");
  } else {
    if (summary.has_value()) violations.push_back("a summary, then an error status");
    if (status.error_message().empty()) violations.push_back("an error status with no message");
    const grpc::StatusCode code = status.error_code();
    const bool allowed =
        code == grpc::StatusCode::RESOURCE_EXHAUSTED || code == grpc::StatusCode::UNAVAILABLE ||
        (code == grpc::StatusCode::CANCELLED && cancel) ||
        (code == grpc::StatusCode::INVALID_ARGUMENT && kind == JobKind::kInvalid) ||
        (code == grpc::StatusCode::DEADLINE_EXCEEDED && options.allow_deadline_exceeded);
    if (!allowed) violations.push_back("status not allowed: " + status.error_message());
    if (kind == JobKind::kInvalid && code == grpc::StatusCode::INVALID_ARGUMENT &&
        record.accepted) {
      violations.push_back("an invalid request was accepted");
    }
  }

  std::lock_guard<std::mutex> lock(shared.mu);
  shared.open.erase(std::find(shared.open.begin(), shared.open.end(), &context));
  if (got.has_value()) {
    auto [it, first] = shared.references.emplace(kind, *got);
    const Reference& want = it->second;
    if (!first &&
        (want.level_count != got->level_count || want.marched_nodes != got->marched_nodes ||
         want.max_distance != got->max_distance || want.grid_width != got->grid_width ||
         want.grid_height != got->grid_height)) {
      violations.push_back(absl::StrFormat(
          "result differs from the first %s result (%d levels, %d marched, max %.17g; got %d, "
          "%d, %.17g)",
          JobKindName(kind), want.level_count, want.marched_nodes, want.max_distance,
          got->level_count, got->marched_nodes, got->max_distance));
    }
  }
  for (const std::string& v : violations) {
    shared.report.violations.push_back(absl::StrFormat("call %d (%s, %s after %.3f s): %s",
                                                       shared.report.started, JobKindName(kind),
                                                       StatusName(record.code), record.seconds, v));
  }
  ++shared.report.finished;
  ++shared.report.by_status[StatusName(record.code)];
  shared.report.calls.push_back(record);
  return record.code;
}

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const size_t i = static_cast<size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

const char* JobKindName(JobKind kind) {
  switch (kind) {
    case JobKind::kSmall:
      return "small";
    case JobKind::kIslands:
      return "islands";
    case JobKind::kLarge:
      return "large";
    case JobKind::kInvalid:
      return "invalid";
    case JobKind::kFile:
      return "file";
  }
  return "unknown";
}

v1::GenerateToolpathRequest MakeRequest(JobKind kind, uint64_t large_grid_nodes) {
  v1::GenerateToolpathRequest r;
  v1::Pocket* pocket = r.mutable_pocket();
  switch (kind) {
    case JobKind::kSmall:
      AddRectangle(pocket->mutable_boundary(), 0, 0, 30, 20);
      AddCircle(pocket->add_islands(), 15, 10, 3);
      r.set_tool_radius(1.0);
      r.set_stepover(1.0);
      r.set_grid_resolution(0.2);
      r.set_scheme(v1::SCHEME_MULTI_STENCIL);
      break;
    case JobKind::kIslands:
      AddRectangle(pocket->mutable_boundary(), 0, 0, 100, 100);
      AddRectangle(pocket->add_islands(), 20, 60, 40, 80);
      AddRectangle(pocket->add_islands(), 60, 20, 80, 40);
      r.set_tool_radius(2.2);
      r.set_stepover(4.4);
      r.set_scheme(v1::SCHEME_EXACT);
      break;
    case JobKind::kLarge: {
      AddRectangle(pocket->mutable_boundary(), 0, 0, 100, 100);
      AddCircle(pocket->add_islands(), 50, 50, 10);
      r.set_tool_radius(1.0);
      r.set_stepover(1.0);
      r.set_scheme(v1::SCHEME_EXACT);
      // (ceil(100 / h) + 1 + 4)^2 <= large_grid_nodes nodes (grid.h).
      const double side = std::floor(std::sqrt(static_cast<double>(large_grid_nodes)));
      r.set_grid_resolution(100.0 / std::max(side - 6.0, 1.0));
      break;
    }
    case JobKind::kInvalid: {
      v1::Loop* b = pocket->mutable_boundary();
      AddLine(b, 0, 0, 40, 30);
      AddLine(b, 40, 30, 40, 0);
      AddLine(b, 40, 0, 0, 30);
      AddLine(b, 0, 30, 0, 0);
      r.set_tool_radius(1.0);
      r.set_stepover(1.0);
      break;
    }
    case JobKind::kFile:  // the caller's request (LoadOptions::file_request)
      break;
  }
  r.set_label(absl::StrCat("load-", JobKindName(kind)));
  return r;
}

std::string StatusName(int code) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  if (code >= 0 && code < 17) return kNames[code];
  return absl::StrCat("CODE_", code);
}

LoadReport RunLoad(const LoadOptions& options) {
  Shared shared;
  const Clock::time_point start = Clock::now();
  const Clock::time_point stop_starting = start + options.duration;
  const uint32_t total_weight = options.weight_small + options.weight_islands +
                                options.weight_large + options.weight_invalid + options.weight_file;
  std::vector<std::thread> streams;
  for (uint32_t s = 0; s < options.streams; ++s) {
    streams.emplace_back([&, s] {
      grpc::ChannelArguments args;
      args.SetMaxReceiveMessageSize(-1);
      // A channel of its own: every stream is a connection of its own.
      args.SetInt("pocketing.load.stream", static_cast<int>(s));
      auto stub = v1::PocketingService::NewStub(
          grpc::CreateCustomChannel(options.address, grpc::InsecureChannelCredentials(), args));
      std::mt19937 random(options.seed * 7919 + s);
      std::uniform_int_distribution<uint32_t> pick(0, std::max(total_weight, 1u) - 1);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      while (Clock::now() < stop_starting) {
        uint32_t w = pick(random);
        JobKind kind = JobKind::kSmall;
        if (w < options.weight_small) {
          kind = JobKind::kSmall;
        } else if ((w -= options.weight_small) < options.weight_islands) {
          kind = JobKind::kIslands;
        } else if ((w -= options.weight_islands) < options.weight_large) {
          kind = JobKind::kLarge;
        } else if ((w -= options.weight_large) < options.weight_file) {
          kind = JobKind::kFile;
        } else {
          kind = JobKind::kInvalid;
        }
        const bool cancel = kind != JobKind::kInvalid && unit(random) < options.cancel_fraction;
        const int code = RunCall(*stub, kind, cancel, options, start, shared);
        // A call refused at once is retried after a pause, not in a spin.
        if (code == static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED) ||
            code == static_cast<int>(grpc::StatusCode::UNAVAILABLE)) {
          std::this_thread::sleep_for(options.backoff);
        }
      }
      std::lock_guard<std::mutex> lock(shared.mu);
      ++shared.streams_ended;
      shared.ended.notify_all();
    });
  }
  {
    // Every stream ends within the duration plus one call deadline; give a
    // margin, then cancel what is still open and count it as hung.
    std::unique_lock<std::mutex> lock(shared.mu);
    const Clock::time_point give_up =
        stop_starting + options.call_deadline + std::chrono::seconds(10);
    if (!shared.ended.wait_until(lock, give_up,
                                 [&] { return shared.streams_ended == options.streams; })) {
      shared.report.hung = shared.open.size();
      shared.report.violations.push_back(
          absl::StrCat(shared.open.size(), " calls still open past their deadline: cancelled"));
      for (grpc::ClientContext* c : shared.open) c->TryCancel();
    }
  }
  for (std::thread& t : streams) t.join();

  LoadReport report = std::move(shared.report);
  report.seconds = SecondsBetween(start, Clock::now());
  if (report.started != report.finished) {
    report.violations.push_back(
        absl::StrCat(report.started, " calls started but ", report.finished, " ended"));
  }
  std::vector<double> latencies;
  for (const CallRecord& c : report.calls) {
    if (c.code == 0) latencies.push_back(c.seconds);
  }
  std::sort(latencies.begin(), latencies.end());
  report.p50 = Percentile(latencies, 0.50);
  report.p95 = Percentile(latencies, 0.95);
  report.p99 = Percentile(latencies, 0.99);
  report.max = latencies.empty() ? 0.0 : latencies.back();
  report.jobs_per_second =
      report.seconds > 0 ? static_cast<double>(latencies.size()) / report.seconds : 0.0;
  return report;
}

std::string FormatReport(const LoadReport& report) {
  std::string out = absl::StrFormat("calls: %d started, %d ended, %d hung, in %.1f s\n",
                                    report.started, report.finished, report.hung, report.seconds);
  out += "by status:";
  for (const auto& [name, count] : report.by_status) absl::StrAppend(&out, " ", name, "=", count);
  out += "\nOK by kind:";
  std::map<std::string, uint64_t> ok_by_kind;
  std::map<std::string, uint64_t> all_by_kind;
  for (const CallRecord& c : report.calls) {
    ++all_by_kind[JobKindName(c.kind)];
    if (c.code == 0) ++ok_by_kind[JobKindName(c.kind)];
  }
  for (const auto& [name, count] : all_by_kind) {
    absl::StrAppend(&out, " ", name, "=", ok_by_kind[name], "/", count);
  }
  absl::StrAppendFormat(&out,
                        "\nlatency of OK calls: p50 %.3f s, p95 %.3f s, p99 %.3f s, max %.3f s; "
                        "%.2f jobs/s\n",
                        report.p50, report.p95, report.p99, report.max, report.jobs_per_second);
  absl::StrAppend(&out, "violations: ", report.violations.size(), "\n");
  for (size_t i = 0; i < report.violations.size() && i < 20; ++i) {
    absl::StrAppend(&out, "  ", report.violations[i], "\n");
  }
  return out;
}

}  // namespace pocketing::load
