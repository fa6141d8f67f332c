// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/log_format.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace pocketing::server {
namespace {

std::atomic<bool> json_logs{false};

// kStructured starts a LogEvent payload: the members of a JSON object, not
// a message (a record separator: no plain message holds it).
constexpr char kStructured = '\x1e';

// Utf8Length returns the length of the valid UTF-8 sequence at text[i], or
// 0 when there is none.
size_t Utf8Length(absl::string_view text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  size_t n = 0;
  uint32_t min = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2;
    min = 0x80;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3;
    min = 0x800;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4;
    min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  uint32_t code = c & (0xff >> (n + 1));
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xc0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3f);
  }
  if (code < min || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return 0;
  return n;
}

void AppendJsonString(std::string* out, absl::string_view text) {
  out->push_back('"');
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      const size_t n = Utf8Length(text, i);
      if (n == 0) {
        out->append("\\ufffd");
        ++i;
      } else {
        out->append(text.data() + i, n);
        i += n;
      }
      continue;
    }
    switch (c) {
      case '"':
        out->append("\\\"");
        break;
      case '\\':
        out->append("\\\\");
        break;
      case '\n':
        out->append("\\n");
        break;
      case '\r':
        out->append("\\r");
        break;
      case '\t':
        out->append("\\t");
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          absl::StrAppendFormat(out, "\\u%04x", c);
        } else {
          out->push_back(static_cast<char>(c));
        }
    }
    ++i;
  }
  out->push_back('"');
}

// JsonFormatter writes each spdlog message as one JSON object per line.
class JsonFormatter final : public spdlog::formatter {
 public:
  void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override {
    const auto since_epoch = msg.time.time_since_epoch();
    const std::time_t seconds =
        std::chrono::duration_cast<std::chrono::seconds>(since_epoch).count();
    const int64_t millis =
        std::chrono::duration_cast<std::chrono::milliseconds>(since_epoch).count() % 1000;
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    std::string line = absl::StrFormat(
        "{\"time\":\"%04d-%02d-%02dT%02d:%02d:%02d.%03dZ\",\"level\":", utc.tm_year + 1900,
        utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec, millis);
    const auto level = spdlog::level::to_string_view(msg.level);
    AppendJsonString(&line, absl::string_view(level.data(), level.size()));
    line.append(",\"logger\":");
    AppendJsonString(&line, absl::string_view(msg.logger_name.data(), msg.logger_name.size()));
    const absl::string_view payload(msg.payload.data(), msg.payload.size());
    if (!payload.empty() && payload.front() == kStructured) {
      if (payload.size() > 1) {
        line.push_back(',');
        line.append(payload.data() + 1, payload.size() - 1);
      }
    } else {
      line.append(",\"msg\":");
      AppendJsonString(&line, payload);
    }
    line.append("}\n");
    dest.append(line.data(), line.data() + line.size());
  }

  std::unique_ptr<spdlog::formatter> clone() const override {
    return std::make_unique<JsonFormatter>();
  }
};

}  // namespace

void SetLogFormat(LogFormat format) {
  json_logs.store(format == LogFormat::kJson);
  if (format == LogFormat::kJson) spdlog::set_formatter(MakeJsonFormatter());
}

bool JsonLogs() { return json_logs.load(); }

std::string JsonString(absl::string_view text) {
  std::string out;
  AppendJsonString(&out, text);
  return out;
}

void JsonFields::Key(absl::string_view key) {
  if (!members_.empty()) members_.push_back(',');
  AppendJsonString(&members_, key);
  members_.push_back(':');
}

JsonFields& JsonFields::Str(absl::string_view key, absl::string_view value) {
  Key(key);
  AppendJsonString(&members_, value);
  return *this;
}

JsonFields& JsonFields::Int(absl::string_view key, int64_t value) {
  Key(key);
  absl::StrAppend(&members_, value);
  return *this;
}

JsonFields& JsonFields::Uint(absl::string_view key, uint64_t value) {
  Key(key);
  absl::StrAppend(&members_, value);
  return *this;
}

JsonFields& JsonFields::Num(absl::string_view key, double value) {
  Key(key);
  if (std::isfinite(value)) {
    absl::StrAppendFormat(&members_, "%.9g", value);
  } else {
    members_.append("null");
  }
  return *this;
}

void LogEvent(spdlog::level::level_enum level, const JsonFields& fields) {
  if (!JsonLogs()) return;
  spdlog::log(level, "{}{}", kStructured, fields.members());
}

std::unique_ptr<spdlog::formatter> MakeJsonFormatter() { return std::make_unique<JsonFormatter>(); }

}  // namespace pocketing::server
