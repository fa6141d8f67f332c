// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/jsonl_output.h"

#include <charconv>
#include <cmath>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/message.h"
#include "google/protobuf/util/json_util.h"

namespace pocketing::client {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// JsonPrinter appends a message in the proto3 JSON mapping exactly as
// protobuf's MessageToJsonString prints it with ResponseToJsonLine's options
// (no whitespace, every field without presence printed, lowerCamelCase
// names, fields in declaration order, 64-bit integers quoted, doubles as
// protobuf's SimpleDtoa writes them), but straight from reflection: protobuf
// serializes the message to binary and re-parses it through a type
// resolver, 13 times slower on the many-islands job (bench/jsonl_bench).
// Unknown fields are skipped, as protobuf skips them. What this printer does not
// write byte for byte the same (a string with a character protobuf escapes,
// a double that is not finite, an enum value without a name, a map or a
// well-known type) makes Print return false, and the caller uses protobuf's
// printer for the whole line.
class JsonPrinter {
 public:
  explicit JsonPrinter(std::string* out) : out_(out) {}

  // Print appends `m`; false when it has something only protobuf's printer
  // writes right (out is then partly written).
  bool Print(const Message& m) {
    const Descriptor* d = m.GetDescriptor();
    const Reflection* r = m.GetReflection();
    out_->push_back('{');
    bool first = true;
    for (int i = 0; i < d->field_count(); ++i) {
      const FieldDescriptor* f = d->field(i);
      if (f->is_map()) return false;
      // Singular fields with presence (messages, oneof members, proto3
      // optional) only when set; the others always.
      if (!f->is_repeated() && f->has_presence() && !r->HasField(m, f)) continue;
      if (!first) out_->push_back(',');
      first = false;
      out_->push_back('"');
      out_->append(f->json_name());
      out_->append("\":");
      if (f->is_repeated()) {
        const int n = r->FieldSize(m, f);
        out_->push_back('[');
        for (int k = 0; k < n; ++k) {
          if (k > 0) out_->push_back(',');
          if (!Value(m, r, f, k)) return false;
        }
        out_->push_back(']');
      } else if (!Value(m, r, f, -1)) {
        return false;
      }
    }
    out_->push_back('}');
    return true;
  }

 private:
  // Value appends field f of m (element k of a repeated field, or the
  // singular value when k < 0).
  bool Value(const Message& m, const Reflection* r, const FieldDescriptor* f, int k) {
    const bool rep = k >= 0;
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        return Double(rep ? r->GetRepeatedDouble(m, f, k) : r->GetDouble(m, f));
      case FieldDescriptor::CPPTYPE_INT32:
        Integer(rep ? r->GetRepeatedInt32(m, f, k) : r->GetInt32(m, f), false);
        return true;
      case FieldDescriptor::CPPTYPE_UINT32:
        Integer(rep ? r->GetRepeatedUInt32(m, f, k) : r->GetUInt32(m, f), false);
        return true;
      case FieldDescriptor::CPPTYPE_INT64:
        Integer(rep ? r->GetRepeatedInt64(m, f, k) : r->GetInt64(m, f), true);
        return true;
      case FieldDescriptor::CPPTYPE_UINT64:
        Integer(rep ? r->GetRepeatedUInt64(m, f, k) : r->GetUInt64(m, f), true);
        return true;
      case FieldDescriptor::CPPTYPE_BOOL:
        out_->append((rep ? r->GetRepeatedBool(m, f, k) : r->GetBool(m, f)) ? "true" : "false");
        return true;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const int v = rep ? r->GetRepeatedEnumValue(m, f, k) : r->GetEnumValue(m, f);
        const google::protobuf::EnumValueDescriptor* e = f->enum_type()->FindValueByNumber(v);
        if (e == nullptr) return false;
        return String(e->name());
      }
      case FieldDescriptor::CPPTYPE_STRING: {
        if (f->type() == FieldDescriptor::TYPE_BYTES) return false;  // base64
        std::string scratch;
        return String(rep ? r->GetRepeatedStringReference(m, f, k, &scratch)
                          : r->GetStringReference(m, f, &scratch));
      }
      case FieldDescriptor::CPPTYPE_MESSAGE: {
        if (f->message_type()->file()->package() == "google.protobuf") return false;
        return Print(rep ? r->GetRepeatedMessage(m, f, k) : r->GetMessage(m, f));
      }
      default:
        return false;  // float: not in the protocol
    }
  }

  template <typename T>
  void Integer(T v, bool quoted) {
    char buf[24];
    const std::to_chars_result end = std::to_chars(buf, buf + sizeof buf, v);
    if (quoted) out_->push_back('"');
    out_->append(buf, end.ptr);
    if (quoted) out_->push_back('"');
  }

  // Double writes v as protobuf's SimpleDtoa does: printf's %.15g when that
  // reads back as v, else %.17g (std::to_chars with a precision is printf's
  // %g, without the locale).
  bool Double(double v) {
    if (!std::isfinite(v)) return false;  // "Infinity", "NaN": quoted by protobuf
    char buf[40];
    std::to_chars_result end =
        std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 15);
    double back = 0.0;
    const std::from_chars_result read = std::from_chars(buf, end.ptr, back);
    if (read.ec != std::errc() || back != v) {
      end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
    }
    out_->append(buf, end.ptr);
    return true;
  }

  // String writes s quoted when protobuf writes it unescaped: printable
  // ASCII without '"', '\\', '<', '>' and '&'.
  bool String(const std::string& s) {
    for (const char c : s) {
      const unsigned char u = static_cast<unsigned char>(c);
      if (u < 0x20 || u > 0x7e || c == '"' || c == '\\' || c == '<' || c == '>' || c == '&') {
        return false;
      }
    }
    out_->push_back('"');
    out_->append(s);
    out_->push_back('"');
    return true;
  }

  std::string* out_;
};

}  // namespace

bool AppendResponseJson(const v1::GenerateToolpathResponse& response, std::string* out) {
  return JsonPrinter(out).Print(response);
}

absl::StatusOr<std::string> ResponseToJsonLine(const v1::GenerateToolpathResponse& response) {
  std::string line;
  if (AppendResponseJson(response, &line)) return line;
  line.clear();
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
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
