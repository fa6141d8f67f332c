// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// jsonl_bench: the JSON-lines output of one job (issue 27). Runs the request
// in process (server::RunJob, what `pocket generate` runs), then prints its
// events as JSON lines twice: with protobuf's MessageToJsonString (the
// writer `pocket` had before) and with client::ResponseToJsonLine, checks
// that the bytes are the same, and prints one JSON object:
//
//   {"program":"jsonl_bench","input":..,"events":..,"bytes":..,
//    "job_seconds":..,"protobuf_seconds":..,"writer_seconds":..,
//    "identical":true}
//
// Exit status 1 when the two differ (the first differing line is named).
//
// Usage: jsonl_bench --input REQUEST.json

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "client/jsonl_output.h"
#include "google/protobuf/util/json_util.h"
#include "server/job_runner.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int Main(int argc, char** argv) {
  std::string input;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--input") && i + 1 < argc) {
      input = argv[++i];
    } else {
      input.clear();
      break;
    }
  }
  if (input.empty()) {
    std::fprintf(stderr, "usage: jsonl_bench --input REQUEST.json\n");
    return 2;
  }
  std::ifstream in(input);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) {
    std::fprintf(stderr, "jsonl_bench: cannot read %s\n", input.c_str());
    return 2;
  }
  v1::GenerateToolpathRequest request;
  if (!google::protobuf::util::JsonStringToMessage(text.str(), &request).ok()) {
    std::fprintf(stderr, "jsonl_bench: %s is not a GenerateToolpathRequest in JSON\n",
                 input.c_str());
    return 2;
  }
  std::vector<v1::GenerateToolpathResponse> events;
  const Clock::time_point job_start = Clock::now();
  const grpc::Status status =
      server::RunJob(request, server::JobLimits{}, "bench", [&](v1::GenerateToolpathResponse&& e) {
        events.push_back(std::move(e));
        return true;
      });
  const double job_seconds = Since(job_start);
  if (!status.ok()) {
    std::fprintf(stderr, "jsonl_bench: the job failed: %s\n", status.error_message().c_str());
    return 1;
  }

  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::vector<std::string> before(events.size());
  const Clock::time_point protobuf_start = Clock::now();
  for (size_t k = 0; k < events.size(); ++k) {
    if (!google::protobuf::util::MessageToJsonString(events[k], &before[k], options).ok()) {
      std::fprintf(stderr, "jsonl_bench: protobuf cannot print event %zu\n", k);
      return 1;
    }
  }
  const double protobuf_seconds = Since(protobuf_start);

  std::vector<std::string> after(events.size());
  const Clock::time_point writer_start = Clock::now();
  for (size_t k = 0; k < events.size(); ++k) {
    absl::StatusOr<std::string> line = client::ResponseToJsonLine(events[k]);
    if (!line.ok()) {
      std::fprintf(stderr, "jsonl_bench: %s\n", line.status().ToString().c_str());
      return 1;
    }
    after[k] = std::move(*line);
  }
  const double writer_seconds = Since(writer_start);

  size_t bytes = 0;
  long first_difference = -1;
  for (size_t k = 0; k < events.size(); ++k) {
    bytes += after[k].size() + 1;
    if (first_difference < 0 && before[k] != after[k]) first_difference = static_cast<long>(k);
  }
  std::printf(
      "{\"program\":\"jsonl_bench\",\"input\":\"%s\",\"events\":%zu,\"bytes\":%zu,"
      "\"job_seconds\":%.6g,\"protobuf_seconds\":%.6g,\"writer_seconds\":%.6g,"
      "\"identical\":%s}\n",
      input.c_str(), events.size(), bytes, job_seconds, protobuf_seconds, writer_seconds,
      first_difference < 0 ? "true" : "false");
  if (first_difference >= 0) {
    std::fprintf(stderr, "jsonl_bench: line %ld differs\n", first_difference + 1);
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
