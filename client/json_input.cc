// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/json_input.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "google/protobuf/util/json_util.h"

namespace pocketing::client {

absl::StatusOr<v1::GenerateToolpathRequest> ParseJsonRequest(absl::string_view json,
                                                             absl::string_view source) {
  v1::GenerateToolpathRequest request;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &request, options);
  if (!status.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": not a GenerateToolpathRequest in the proto3 JSON mapping: ",
                     std::string(status.message())));
  }
  return request;
}

absl::StatusOr<std::string> ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read ", path));
  return contents.str();
}

absl::StatusOr<v1::GenerateToolpathRequest> ReadJsonRequestFile(const std::string& path) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseJsonRequest(*text, path);
}

}  // namespace pocketing::client
