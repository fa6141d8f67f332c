// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/jsonl_output.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "google/protobuf/util/json_util.h"

namespace pocketing::client {

absl::StatusOr<std::string> ResponseToJsonLine(const v1::GenerateToolpathResponse& response) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string line;
  const auto status = google::protobuf::util::MessageToJsonString(response, &line, options);
  if (!status.ok()) {
    return absl::InternalError(
        absl::StrCat("cannot print a response as JSON: ", std::string(status.message())));
  }
  return line;
}

absl::Status JsonlWriter::Write(const v1::GenerateToolpathResponse& response) {
  absl::StatusOr<std::string> line = ResponseToJsonLine(response);
  if (!line.ok()) return line.status();
  *out_ << *line << '\n';
  out_->flush();
  if (!*out_) return absl::DataLossError("writing the JSON lines failed");
  return absl::OkStatus();
}

absl::StatusOr<std::vector<v1::GenerateToolpathResponse>> ParseJsonl(absl::string_view text) {
  std::vector<v1::GenerateToolpathResponse> responses;
  int line_number = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == absl::string_view::npos) end = text.size();
    const absl::string_view line = absl::StripAsciiWhitespace(text.substr(begin, end - begin));
    begin = end + 1;
    ++line_number;
    if (line.empty()) continue;
    v1::GenerateToolpathResponse response;
    const auto status = google::protobuf::util::JsonStringToMessage(
        google::protobuf::StringPiece(line.data(), line.size()), &response);
    if (!status.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("JSON lines, line ", line_number, ": ", std::string(status.message())));
    }
    responses.push_back(std::move(response));
  }
  return responses;
}

}  // namespace pocketing::client
