// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// json_input.h: a GenerateToolpathRequest written in the proto3 JSON mapping
// (field names in lowerCamelCase or as in the .proto, enums by name, e.g.
// {"toolRadius": 11, "pocket": {"boundary": {"segments": [{"arc": {...}}]}}}).

#ifndef POCKETING_CLIENT_JSON_INPUT_H_
#define POCKETING_CLIENT_JSON_INPUT_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// ParseJsonRequest parses a request. Unknown fields are errors (a misspelt
// field would otherwise be silently dropped). Errors are INVALID_ARGUMENT and
// name `source` (a file name, for messages) and what the JSON parser said.
absl::StatusOr<v1::GenerateToolpathRequest> ParseJsonRequest(absl::string_view json,
                                                             absl::string_view source = "JSON");

// ReadJsonRequestFile reads and parses a request file. A file that cannot be
// read is NOT_FOUND (or the error the system gave).
absl::StatusOr<v1::GenerateToolpathRequest> ReadJsonRequestFile(const std::string& path);

// ReadFileToString returns a whole file's bytes; NOT_FOUND when it cannot be
// opened, DATA_LOSS when reading fails.
absl::StatusOr<std::string> ReadFileToString(const std::string& path);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_JSON_INPUT_H_
