// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// load_client.h: drives a pocketd with C concurrent GenerateToolpath streams
// for a bounded time and accounts for every call.
//
// Each stream is a thread with its own channel (its own connection) that
// makes one call after another from a fixed mix of jobs until the time is up.
// Every call has a deadline, so none can hang; the run ends when every
// stream has ended (bounded: the duration plus one deadline plus a margin;
// past that the remaining calls are cancelled and reported as hung).
//
// Every call is checked, and each broken rule is a violation:
//  - OK: the first event is `accepted`, then levels with indices 0, 1, ...
//    and increasing offsets, then one `summary` (last) whose level_count is
//    the number of levels and whose label is the request's; and the summary
//    equals (level count, marched nodes, largest distance, grid) the first OK
//    result of the same job kind: no stream gets another's result.
//  - not OK: no summary was streamed, the status has a message, and the code
//    is one the run allows (RESOURCE_EXHAUSTED from a full queue, UNAVAILABLE
//    from a drain, CANCELLED for calls the client cancelled, INVALID_ARGUMENT
//    for the invalid kind, DEADLINE_EXCEEDED when the options allow it).

#ifndef POCKETING_TESTS_LOAD_LOAD_CLIENT_H_
#define POCKETING_TESTS_LOAD_LOAD_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::load {

// JobKind is one job of the mix.
enum class JobKind {
  kSmall,    // 30 x 20 with a circular island, h = 0.2 (~16k nodes)
  kIslands,  // the paper's Fig. 10 pocket at 1/5 scale, server-chosen grid
  kLarge,    // 100 x 100 with an island, R = S = 1, exact scheme, on a grid
             // of close to LoadOptions::large_grid_nodes nodes (the memory
             // bound's worst case when that is the server's limit)
  kInvalid,  // a bow-tie boundary: INVALID_ARGUMENT
  kFile,     // LoadOptions::file_request (load_generator --request=FILE.json)
};

// JobKindName returns "small", "islands", "large", "invalid" or "file".
const char* JobKindName(JobKind kind);

// MakeRequest returns the request of a job kind, labelled "load-<kind>";
// `large_grid_nodes` sizes the kLarge grid (at most that many nodes).
v1::GenerateToolpathRequest MakeRequest(JobKind kind, uint64_t large_grid_nodes);

// LoadOptions configure a run.
struct LoadOptions {
  std::string address;
  // streams: concurrent calls (C).
  uint32_t streams = 4;
  // duration: no call starts after it.
  std::chrono::milliseconds duration{10000};
  // call_deadline bounds every call.
  std::chrono::milliseconds call_deadline{60000};
  // Mix weights (relative).
  uint32_t weight_small = 5;
  uint32_t weight_islands = 3;
  uint32_t weight_large = 2;
  uint32_t weight_invalid = 0;
  uint32_t weight_file = 0;
  // file_request is the kFile job (its label is replaced by "load-file").
  v1::GenerateToolpathRequest file_request;
  // large_grid_nodes: the kLarge job's grid size (at most).
  uint64_t large_grid_nodes = uint64_t{1} << 20;
  // cancel_fraction: share of calls the client cancels after their first
  // level (they must end CANCELLED, or OK when the job was done first).
  double cancel_fraction = 0.0;
  // allow_deadline_exceeded: DEADLINE_EXCEEDED is an allowed outcome.
  bool allow_deadline_exceeded = false;
  // backoff after a call refused at once (queue full, unavailable).
  std::chrono::milliseconds backoff{20};
  uint32_t seed = 1;
};

// CallRecord is one call as the client saw it.
struct CallRecord {
  JobKind kind = JobKind::kSmall;
  int code = 0;  // grpc::StatusCode
  bool accepted = false;
  bool summary = false;
  bool cancelled_by_client = false;
  uint32_t levels = 0;
  double seconds = 0.0;  // start of the call to its status
  // start_seconds is when the call started, from the start of the run.
  double start_seconds = 0.0;
};

// LoadReport is a whole run.
struct LoadReport {
  std::vector<CallRecord> calls;
  // by_status counts calls by status code name ("OK", "RESOURCE_EXHAUSTED").
  std::map<std::string, uint64_t> by_status;
  // violations lists every broken rule (empty: the run is sound).
  std::vector<std::string> violations;
  uint64_t started = 0;
  uint64_t finished = 0;
  uint64_t hung = 0;
  double seconds = 0.0;
  // Latency of OK calls, in seconds.
  double p50 = 0.0, p95 = 0.0, p99 = 0.0, max = 0.0;
  // jobs_per_second: OK calls per second of the run.
  double jobs_per_second = 0.0;
};

// RunLoad runs the load described by `options` and returns its report.
LoadReport RunLoad(const LoadOptions& options);

// StatusName returns the canonical name of a grpc::StatusCode value.
std::string StatusName(int code);

// FormatReport returns a few lines describing a report: the counts by
// status and by kind, latency percentiles, jobs per second, violations.
std::string FormatReport(const LoadReport& report);

}  // namespace pocketing::load

#endif  // POCKETING_TESTS_LOAD_LOAD_CLIENT_H_
