// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// request_fuzzer: bytes -> GenerateToolpathRequest -> PrepareJob ->
// RunPreparedJob, the path every pocketd job takes (minus gRPC). The first
// byte picks the encoding of the rest: even = binary protobuf (what pocketd
// parses), odd = the proto3 JSON mapping (what the pocket CLI reads).
//
// Each input is bounded: limits far below pocketd's defaults (a grid of at
// most kMaxGridNodes nodes, kMaxSegments pieces, kMaxLevels levels) and a
// stop callback that ends the solve after kSolveBudget of wall time, so an
// input costs at most a few hundred milliseconds even under ASan.
//
// Besides the sanitizers' findings, the target stops the process (a "crash"
// libFuzzer saves) on results that only a bug gives:
//  - INTERNAL from PrepareJob or RunPreparedJob (an exception in core or a
//    grid core could not plan);
//  - INVALID_ARGUMENT from the solver for a request validation accepted
//    (validation and core disagree);
//  - a level event with a non-finite point, or levels out of order.
//
// Built two ways (tests/fuzz/CMakeLists.txt): with libFuzzer under
// POCKETING_FUZZ, and with replay_main.cc in the normal build, where every
// file of tests/fuzz/regressions/ is replayed as a ctest.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "google/protobuf/stubs/logging.h"
#include "google/protobuf/util/json_util.h"
#include "pocketing/v1/pocketing.pb.h"
#include "server/job_runner.h"

namespace {

using Clock = std::chrono::steady_clock;

// kMaxGridNodes bounds a fuzzed job's grid (pocketd's default is 4096^2).
constexpr uint64_t kMaxGridNodes = 200000;
// kMaxSegments bounds a fuzzed pocket's segment pieces.
constexpr uint32_t kMaxSegments = 2000;
// kMaxLevels bounds a fuzzed job's level count.
constexpr uint32_t kMaxLevels = 40;
// kSolveBudget is the wall time after which the stop callback ends a solve.
constexpr std::chrono::milliseconds kSolveBudget(300);

// Fail reports a result only a bug gives and aborts (libFuzzer keeps the
// input as a crash; the replay's ctest fails).
[[noreturn]] void Fail(const std::string& what, const grpc::Status& status) {
  std::fprintf(stderr, "request_fuzzer: %s: code %d: %s\n", what.c_str(),
               static_cast<int>(status.error_code()), status.error_message().c_str());
  std::abort();
}

// Parse decodes the input as the first byte says; false when it does not
// decode (a normal outcome: pocketd answers INVALID_ARGUMENT).
bool Parse(const uint8_t* data, size_t size, pocketing::v1::GenerateToolpathRequest* request) {
  if (size == 0) return false;
  const bool json = (data[0] & 1) != 0;
  const char* rest = reinterpret_cast<const char*>(data + 1);
  const size_t rest_size = size - 1;
  if (!json) return request->ParseFromArray(rest, static_cast<int>(rest_size));
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;  // as client/json_input.cc
  return google::protobuf::util::JsonStringToMessage(google::protobuf::StringPiece(rest, rest_size),
                                                     request, options)
      .ok();
}

}  // namespace

// LLVMFuzzerTestOneInput runs one input through parse, validation,
// admission and the solver; returns 0 (libFuzzer's "keep going").
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pocketing::server;
  // protobuf logs every string field that is not UTF-8; fuzzed bytes have
  // many. Discard its log (the parse result says what matters).
  static const bool quiet = [] {
    google::protobuf::SetLogHandler(nullptr);
    return true;
  }();
  (void)quiet;
  pocketing::v1::GenerateToolpathRequest request;
  if (!Parse(data, size, &request)) return 0;

  JobLimits limits;
  limits.max_grid_nodes = kMaxGridNodes;
  limits.request.max_segments = kMaxSegments;
  limits.request.max_levels = kMaxLevels;
  PreparedJob job;
  const grpc::Status prepared = PrepareJob(request, limits, "fuzz", &job);
  if (prepared.error_code() == grpc::StatusCode::INTERNAL) Fail("PrepareJob", prepared);
  if (!prepared.ok()) return 0;
  if (job.grid.node_count() > kMaxGridNodes) {
    Fail("PrepareJob admitted a grid beyond max_grid_nodes", prepared);
  }

  const Clock::time_point give_up = Clock::now() + kSolveBudget;
  const pocketing::StopRequested stop = [give_up] { return Clock::now() > give_up; };
  // Levels come with indices 0, 1, 2, ... and non-decreasing offsets (equal
  // only where the stepover is below the offset's ulp).
  uint32_t next_index = 0;
  double last_offset = -INFINITY;
  const EventSink sink = [&](pocketing::v1::GenerateToolpathResponse&& event) {
    if (!event.has_level()) return true;
    const pocketing::v1::OffsetLevel& level = event.level();
    if (level.index() != next_index || !(level.offset() >= last_offset)) {
      Fail("levels out of order", grpc::Status::OK);
    }
    ++next_index;
    last_offset = level.offset();
    for (const pocketing::v1::Contour& contour : level.contours()) {
      for (const pocketing::v1::Point& p : contour.points()) {
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
          Fail("a level point is not finite", grpc::Status::OK);
        }
      }
    }
    return true;
  };
  const grpc::Status ran = RunPreparedJob(job, 0.0, sink, stop);
  if (ran.error_code() == grpc::StatusCode::INTERNAL) Fail("RunPreparedJob", ran);
  if (ran.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
    Fail("the solver refused a request validation accepted", ran);
  }
  return 0;
}
