// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// log_format.h: pocketd's log lines as text or as JSON (--log-format).
//
// In JSON every line spdlog writes is one JSON object: {"time", "level",
// "logger"} and then either "msg" (a plain message, escaped) or the fields
// of a structured event (LogEvent: the job start and end lines). Strings are
// escaped per RFC 8259; bytes that are not UTF-8 become U+FFFD.

#ifndef POCKETING_SERVER_LOG_FORMAT_H_
#define POCKETING_SERVER_LOG_FORMAT_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/strings/string_view.h"
#include "spdlog/formatter.h"
#include "spdlog/spdlog.h"

namespace pocketing::server {

// LogFormat is the shape of pocketd's log lines.
enum class LogFormat { kText, kJson };

// SetLogFormat chooses the format of later LogEvent lines (process-wide).
// For kJson it also gives spdlog's default logger the JSON formatter, so
// plain messages are JSON lines too.
void SetLogFormat(LogFormat format);

// JsonLogs reports whether the log format is kJson.
bool JsonLogs();

// JsonString returns `text` as a JSON string literal (quoted, escaped).
std::string JsonString(absl::string_view text);

// JsonFields builds the members of one JSON object, in the order added.
class JsonFields {
 public:
  // Str adds a string member.
  JsonFields& Str(absl::string_view key, absl::string_view value);
  // Int and Uint add an integer member.
  JsonFields& Int(absl::string_view key, int64_t value);
  JsonFields& Uint(absl::string_view key, uint64_t value);
  // Num adds a number member (a non-finite value is written as null).
  JsonFields& Num(absl::string_view key, double value);

  // members returns `"key":value,...` without the braces.
  const std::string& members() const { return members_; }

 private:
  void Key(absl::string_view key);
  std::string members_;
};

// LogEvent logs `fields` as one structured JSON line at `level` (with
// kJson; a no-op with kText, whose callers write their own text line).
void LogEvent(spdlog::level::level_enum level, const JsonFields& fields);

// MakeJsonFormatter returns the spdlog formatter of kJson.
std::unique_ptr<spdlog::formatter> MakeJsonFormatter();

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_LOG_FORMAT_H_
