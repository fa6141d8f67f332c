// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// load_bench: small jobs through pocketd on loopback (issue 27). Starts a
// pocketd (--workers W, its queue as deep as the clients) on 127.0.0.1, has
// C concurrent clients (each a connection of its own, through the C++ gRPC
// client of tests/load/load_client.h) send the same request one call after
// another for a bounded time, after a warm-up run of --warmup seconds whose
// calls are not counted, and prints one JSON object:
//
//   {"program":"load_bench","request":..,"clients":8,"workers":2,
//    "seconds":..,"calls":..,"ok":..,"jobs_per_second":..,"p50_seconds":..,
//    "p95_seconds":..,"p99_seconds":..,"max_seconds":..,"violations":0}
//
// Latency is a call's start to its status, as the client sees it. Every call
// is checked (load_client.h: the events in order, the same result for every
// call); exit status 1 when any rule was broken or a call failed.
//
// Usage: load_bench --pocketd PATH [--request FILE.json] [--clients C]
//                   [--workers W] [--seconds S] [--warmup S] [--grid H]
//                   [--pocketd-arg ARG]...
//   --request   default: examples/fig10_two_islands.json at the
//               server-chosen h (--grid 0; --grid H overrides the file's)
//   --seconds   the measured run, 0.5-600 (default 10); every call has a
//               60 s deadline, so the run ends within seconds + 70 s

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/json_util.h"
#include "tests/load/load_client.h"
#include "tests/load/pocketd_process.h"

#ifndef POCKETING_SOURCE_DIR
#define POCKETING_SOURCE_DIR "."
#endif

namespace {

int Usage() {
  std::fprintf(stderr,
               "usage: load_bench --pocketd PATH [--request FILE.json] [--clients C] "
               "[--workers W] [--seconds S] [--warmup S] [--grid H] [--pocketd-arg ARG]...\n");
  return 2;
}

int Main(int argc, char** argv) {
  std::string pocketd;
  std::string request_path = std::string(POCKETING_SOURCE_DIR) + "/examples/fig10_two_islands.json";
  long clients = 8, workers = 2;
  double seconds = 10.0, warmup = 2.0, grid = 0.0;
  std::vector<std::string> extra;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!has_value) return Usage();
    const char* flag = argv[i];
    const char* value = argv[++i];
    if (!std::strcmp(flag, "--pocketd")) {
      pocketd = value;
    } else if (!std::strcmp(flag, "--request")) {
      request_path = value;
    } else if (!std::strcmp(flag, "--clients")) {
      clients = std::atol(value);
    } else if (!std::strcmp(flag, "--workers")) {
      workers = std::atol(value);
    } else if (!std::strcmp(flag, "--seconds")) {
      seconds = std::atof(value);
    } else if (!std::strcmp(flag, "--warmup")) {
      warmup = std::atof(value);
    } else if (!std::strcmp(flag, "--grid")) {
      grid = std::atof(value);
    } else if (!std::strcmp(flag, "--pocketd-arg")) {
      extra.push_back(value);
    } else {
      return Usage();
    }
  }
  if (pocketd.empty()) {
    std::fprintf(stderr, "load_bench: --pocketd is required\n");
    return Usage();
  }
  if (clients < 1 || clients > 256 || workers < 1 || workers > 64) {
    std::fprintf(stderr, "load_bench: --clients must be in [1, 256], --workers in [1, 64]\n");
    return 2;
  }
  if (!(seconds >= 0.5 && seconds <= 600.0) || !(warmup >= 0.0 && warmup <= 60.0) ||
      !(grid >= 0.0)) {
    std::fprintf(stderr,
                 "load_bench: --seconds must be in [0.5, 600], --warmup in [0, 60], --grid >= 0\n");
    return 2;
  }
  pocketing::load::LoadOptions options;
  {
    std::ifstream in(request_path);
    std::stringstream text;
    text << in.rdbuf();
    if (!in ||
        !google::protobuf::util::JsonStringToMessage(text.str(), &options.file_request).ok()) {
      std::fprintf(stderr, "load_bench: --request %s: not a readable GenerateToolpathRequest\n",
                   request_path.c_str());
      return 2;
    }
  }
  options.file_request.set_grid_resolution(grid);

  char log_template[] = "/tmp/load_bench_pocketd.XXXXXX";
  const int log_fd = mkstemp(log_template);
  if (log_fd < 0) {
    std::fprintf(stderr, "load_bench: cannot create a log file in /tmp\n");
    return 1;
  }
  close(log_fd);
  const std::string log_path = log_template;
  std::vector<std::string> args = {absl::StrCat("--workers=", workers),
                                   absl::StrCat("--queue=", clients)};
  args.insert(args.end(), extra.begin(), extra.end());
  int exit_code = 0;
  {
    absl::StatusOr<pocketing::load::PocketdProcess> server = pocketing::load::PocketdProcess::Start(
        pocketd, args, log_path, std::chrono::milliseconds(20000));
    if (!server.ok()) {
      std::fprintf(stderr, "load_bench: %s\n", server.status().ToString().c_str());
      unlink(log_path.c_str());
      return 1;
    }
    options.address = server->address();
    options.streams = static_cast<uint32_t>(clients);
    options.weight_small = options.weight_islands = options.weight_large = 0;
    options.weight_invalid = 0;
    options.weight_file = 1;
    options.call_deadline = std::chrono::milliseconds(60000);
    if (warmup > 0.0) {
      options.duration = std::chrono::milliseconds(static_cast<int64_t>(warmup * 1000.0));
      const pocketing::load::LoadReport w = pocketing::load::RunLoad(options);
      if (!w.violations.empty()) {
        std::fprintf(stderr, "load_bench: warm-up: %s\n", pocketing::load::FormatReport(w).c_str());
        exit_code = 1;
      }
    }
    options.duration = std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
    const pocketing::load::LoadReport report = pocketing::load::RunLoad(options);
    uint64_t ok = 0;
    for (const pocketing::load::CallRecord& c : report.calls) ok += c.code == 0;
    if (!report.violations.empty() || ok != report.calls.size()) {
      std::fprintf(stderr, "load_bench: %s\n", pocketing::load::FormatReport(report).c_str());
      exit_code = 1;
    }
    std::printf(
        "{\"program\":\"load_bench\",\"request\":\"%s\",\"grid\":%g,\"clients\":%ld,"
        "\"workers\":%ld,\"seconds\":%.4g,\"calls\":%zu,\"ok\":%llu,\"jobs_per_second\":%.4g,"
        "\"p50_seconds\":%.4g,\"p95_seconds\":%.4g,\"p99_seconds\":%.4g,\"max_seconds\":%.4g,"
        "\"violations\":%zu}\n",
        request_path.c_str(), grid, clients, workers, report.seconds, report.calls.size(),
        static_cast<unsigned long long>(ok), report.jobs_per_second, report.p50, report.p95,
        report.p99, report.max, report.violations.size());
    if (!server->Signal(SIGTERM) || server->WaitExit(std::chrono::milliseconds(20000)) != 0) {
      std::fprintf(stderr, "load_bench: pocketd did not exit cleanly on SIGTERM:\n%s\n",
                   server->Log().c_str());
      exit_code = 1;
    }
  }
  unlink(log_path.c_str());
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
