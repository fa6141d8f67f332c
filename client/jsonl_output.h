// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// jsonl_output.h: a job's stream as JSON lines: every GenerateToolpathResponse
// on one line, in the proto3 JSON mapping (lowerCamelCase names, enums by
// name, 64-bit integers as strings, every field printed even when it has its
// default value, so "index": 0 and "parent": -1 are always there).

#ifndef POCKETING_CLIENT_JSONL_OUTPUT_H_
#define POCKETING_CLIENT_JSONL_OUTPUT_H_

#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// ResponseToJsonLine returns one response as a line of JSON without the
// newline: the bytes protobuf's MessageToJsonString prints with the options
// above, ten or more times faster on a large level (AppendResponseJson).
absl::StatusOr<std::string> ResponseToJsonLine(const v1::GenerateToolpathResponse& response);

// AppendResponseJson appends `response` to *out as ResponseToJsonLine prints
// it, from reflection without protobuf's JSON printer, and returns true; or
// returns false (*out partly written) when the response holds what only
// protobuf's printer writes right: a string with a character it escapes
// (outside printable ASCII, or one of " \ < > &), a double that is not
// finite, an enum value without a name. ResponseToJsonLine then uses
// protobuf's printer for the line.
bool AppendResponseJson(const v1::GenerateToolpathResponse& response, std::string* out);

// JsonlWriter writes responses to a stream as they arrive, one line each,
// flushing after each so that a reader sees levels while the job runs.
class JsonlWriter {
 public:
  // JsonlWriter writes to `out`, which must outlive it.
  explicit JsonlWriter(std::ostream* out) : out_(out) {}

  // Write appends one response; DATA_LOSS when the stream fails.
  absl::Status Write(const v1::GenerateToolpathResponse& response);

 private:
  std::ostream* out_;
};

// ParseJsonl reads JSON lines back into responses (blank lines skipped);
// INVALID_ARGUMENT naming the line for one that is not a response.
absl::StatusOr<std::vector<v1::GenerateToolpathResponse>> ParseJsonl(absl::string_view text);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_JSONL_OUTPUT_H_
