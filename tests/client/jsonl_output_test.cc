// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/jsonl_output.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "absl/strings/str_split.h"
#include "gmock/gmock.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/unknown_field_set.h"
#include "google/protobuf/util/json_util.h"
#include "google/protobuf/util/message_differencer.h"
#include "gtest/gtest.h"
#include "tests/client/synthetic_job.h"

namespace pocketing::client {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using ::testing::HasSubstr;

// ProtobufLine is the line protobuf's own printer gives: what `pocket` wrote
// before ResponseToJsonLine had a printer of its own.
std::string ProtobufLine(const v1::GenerateToolpathResponse& r) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string line;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(r, &line, options).ok());
  return line;
}

// Filler sets random values in every kind of field of a message, to `depth`
// levels of nesting. With `plain`, only values AppendResponseJson prints
// itself (finite doubles, known enum values, plain strings); otherwise also
// the ones it leaves to protobuf.
class Filler {
 public:
  Filler(uint32_t seed, bool plain) : rng_(seed), plain_(plain) {}

  void Fill(Message* m, int depth) {
    const google::protobuf::Descriptor* d = m->GetDescriptor();
    const google::protobuf::Reflection* r = m->GetReflection();
    for (int i = 0; i < d->field_count(); ++i) {
      const FieldDescriptor* f = d->field(i);
      if (f->containing_oneof() != nullptr && !f->containing_oneof()->is_synthetic()) {
        continue;  // below: one member per oneof
      }
      if (f->is_repeated()) {
        const int n = Pick(4);
        for (int k = 0; k < n; ++k) Add(m, r, f, depth);
      } else if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE || (depth > 0 && Pick(4) > 0)) {
        if (!f->has_presence() || Pick(2) == 0 ||
            f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
          Set(m, r, f, depth);
        }
      }
    }
    for (int o = 0; o < d->real_oneof_decl_count(); ++o) {
      const google::protobuf::OneofDescriptor* oneof = d->oneof_decl(o);
      const int pick = Pick(oneof->field_count() + 1);
      if (pick < oneof->field_count()) Set(m, r, oneof->field(pick), depth);
    }
  }

 private:
  int Pick(int n) { return static_cast<int>(rng_() % static_cast<uint32_t>(n)); }

  double Double() {
    static const double kValues[] = {0.0,
                                     1.0,
                                     -1.0,
                                     0.1,
                                     1.0 / 3.0,
                                     2.0 / 3.0,
                                     -0.0,
                                     1e-5,
                                     1.5e-7,
                                     123456.789,
                                     1e15,
                                     1e16,
                                     1e17,
                                     1e21,
                                     123456789012345678.0,
                                     5e-324,
                                     2.2250738585072014e-308,
                                     1.7976931348623157e308,
                                     0.30000000000000004,
                                     4.714e-05,
                                     2.75,
                                     -1.5};
    const int n = static_cast<int>(std::size(kValues));
    const int pick = Pick(n + 3);
    if (pick < n) return kValues[pick];
    if (!plain_ && pick == n) {
      const double special[] = {std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::quiet_NaN()};
      return special[Pick(3)];
    }
    // Random bits, finite: any exponent and mantissa.
    for (int tries = 0; tries < 16; ++tries) {
      uint64_t bits = (uint64_t{rng_()} << 32) | rng_();
      double v;
      std::memcpy(&v, &bits, sizeof v);
      if (std::isfinite(v)) return v;
    }
    return 0.5;
  }

  std::string String() {
    static const char* const kPlain[] = {
        "", "square", "h = 0.75 (chosen: min(R, S)/4 = 0.75); level's loops", "a#1 [x] {y} ~ ?%"};
    static const char* const kEscaped[] = {
        "quote \" here", "back\\slash", "<b>",          "a & b", "line\nbreak",
        "tab\t",         "caf\xc3\xa9", "\xe2\x80\xa8", "\x7f",  "\x01"};
    if (!plain_ && Pick(3) == 0) return kEscaped[Pick(static_cast<int>(std::size(kEscaped)))];
    return kPlain[Pick(static_cast<int>(std::size(kPlain)))];
  }

  int Enum(const FieldDescriptor* f) {
    if (!plain_ && Pick(4) == 0) return 99;  // no name
    return f->enum_type()->value(Pick(f->enum_type()->value_count()))->number();
  }

  void Set(Message* m, const google::protobuf::Reflection* r, const FieldDescriptor* f, int depth) {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        return r->SetDouble(m, f, Double());
      case FieldDescriptor::CPPTYPE_FLOAT:
        return r->SetFloat(m, f, 0.5f);
      case FieldDescriptor::CPPTYPE_INT32:
        return r->SetInt32(m, f, Pick(2) ? -1 : std::numeric_limits<int32_t>::min());
      case FieldDescriptor::CPPTYPE_UINT32:
        return r->SetUInt32(m, f, Pick(2) ? 7u : std::numeric_limits<uint32_t>::max());
      case FieldDescriptor::CPPTYPE_INT64:
        return r->SetInt64(m, f, Pick(2) ? -3 : std::numeric_limits<int64_t>::min());
      case FieldDescriptor::CPPTYPE_UINT64:
        return r->SetUInt64(m, f, Pick(2) ? 251001u : std::numeric_limits<uint64_t>::max());
      case FieldDescriptor::CPPTYPE_BOOL:
        return r->SetBool(m, f, Pick(2) == 1);
      case FieldDescriptor::CPPTYPE_ENUM:
        return r->SetEnumValue(m, f, Enum(f));
      case FieldDescriptor::CPPTYPE_STRING:
        return r->SetString(m, f, String());
      case FieldDescriptor::CPPTYPE_MESSAGE:
        return Fill(r->MutableMessage(m, f), depth - 1);
    }
  }

  void Add(Message* m, const google::protobuf::Reflection* r, const FieldDescriptor* f, int depth) {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        return r->AddDouble(m, f, Double());
      case FieldDescriptor::CPPTYPE_FLOAT:
        return r->AddFloat(m, f, 0.5f);
      case FieldDescriptor::CPPTYPE_INT32:
        return r->AddInt32(m, f, -2);
      case FieldDescriptor::CPPTYPE_UINT32:
        return r->AddUInt32(m, f, 3);
      case FieldDescriptor::CPPTYPE_INT64:
        return r->AddInt64(m, f, -4);
      case FieldDescriptor::CPPTYPE_UINT64:
        return r->AddUInt64(m, f, 5);
      case FieldDescriptor::CPPTYPE_BOOL:
        return r->AddBool(m, f, true);
      case FieldDescriptor::CPPTYPE_ENUM:
        return r->AddEnumValue(m, f, Enum(f));
      case FieldDescriptor::CPPTYPE_STRING:
        return r->AddString(m, f, String());
      case FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth > 0) Fill(r->AddMessage(m, f), depth - 1);
        return;
    }
  }

  std::mt19937 rng_;
  bool plain_;
};

TEST(JsonlOutputTest, SameBytesAsProtobufOnASyntheticJob) {
  for (const auto& r : testing::Fig10Responses(4)) {
    std::string fast;
    ASSERT_TRUE(AppendResponseJson(r, &fast)) << r.ShortDebugString().substr(0, 200);
    EXPECT_EQ(fast, ProtobufLine(r));
    absl::StatusOr<std::string> line = ResponseToJsonLine(r);
    ASSERT_TRUE(line.ok());
    EXPECT_EQ(*line, fast);
  }
}

TEST(JsonlOutputTest, SameBytesAsProtobufOnEveryKindOfField) {
  // Random responses reaching every message, field and oneof member of the
  // protocol, with values at the edges of their formats (doubles of every
  // exponent, -0, subnormals, 15-, 16- and 17-digit values; integer limits).
  // Printed by the fast path itself: it may not fall back.
  int fields_seen = 0;
  for (uint32_t seed = 1; seed <= 3000; ++seed) {
    v1::GenerateToolpathResponse r;
    Filler(seed, /*plain=*/true).Fill(&r, 6);
    std::string fast;
    ASSERT_TRUE(AppendResponseJson(r, &fast)) << "seed " << seed;
    ASSERT_EQ(fast, ProtobufLine(r)) << "seed " << seed;
    fields_seen += r.ByteSizeLong() > 0;
  }
  EXPECT_GT(fields_seen, 2000);  // most responses have an event set
}

TEST(JsonlOutputTest, UnknownFieldsAreSkippedAsProtobufSkipsThem) {
  // A response from a newer server: fields this client does not know.
  v1::GenerateToolpathResponse r = testing::Fig10Responses(1)[1];
  r.mutable_level()->GetReflection()->MutableUnknownFields(r.mutable_level())->AddVarint(999, 7);
  r.GetReflection()->MutableUnknownFields(&r)->AddLengthDelimited(998, "new");
  std::string fast;
  ASSERT_TRUE(AppendResponseJson(r, &fast));
  EXPECT_EQ(fast, ProtobufLine(r));
  EXPECT_THAT(fast, ::testing::Not(HasSubstr("999")));
}

TEST(JsonlOutputTest, WhatOnlyProtobufWritesRightFallsBackToIt) {
  // Escaped strings, infinities and NaN, enum values without a name: the
  // line is protobuf's, and the fast path says it cannot print it.
  int fell_back = 0;
  for (uint32_t seed = 1; seed <= 3000; ++seed) {
    v1::GenerateToolpathResponse r;
    Filler(seed, /*plain=*/false).Fill(&r, 6);
    std::string fast;
    const bool printed = AppendResponseJson(r, &fast);
    const std::string expected = ProtobufLine(r);
    if (printed) {
      ASSERT_EQ(fast, expected) << "seed " << seed;
    } else {
      ++fell_back;
    }
    absl::StatusOr<std::string> line = ResponseToJsonLine(r);
    ASSERT_TRUE(line.ok()) << "seed " << seed;
    ASSERT_EQ(*line, expected) << "seed " << seed;
  }
  EXPECT_GT(fell_back, 100);
  v1::GenerateToolpathResponse label;
  label.mutable_summary()->set_label("a\"b");
  std::string fast;
  EXPECT_FALSE(AppendResponseJson(label, &fast));
  EXPECT_THAT(*ResponseToJsonLine(label), HasSubstr("\"label\":\"a\\\"b\""));
  v1::GenerateToolpathResponse infinite;
  infinite.mutable_level()->set_offset(std::numeric_limits<double>::infinity());
  fast.clear();
  EXPECT_FALSE(AppendResponseJson(infinite, &fast));
  EXPECT_THAT(*ResponseToJsonLine(infinite), HasSubstr("\"offset\":\"Infinity\""));
}

TEST(JsonlOutputTest, EveryResponseOnOneLineAndBackAgain) {
  const auto responses = testing::Fig10Responses(4);
  std::ostringstream out;
  JsonlWriter writer(&out);
  for (const auto& r : responses) ASSERT_TRUE(writer.Write(r).ok());
  const std::string text = out.str();
  const std::vector<std::string> lines = absl::StrSplit(text, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), responses.size());
  EXPECT_THAT(lines[0], ::testing::StartsWith("{\"accepted\":{"));
  EXPECT_THAT(lines[1], ::testing::StartsWith("{\"level\":{"));
  EXPECT_THAT(lines.back(), ::testing::StartsWith("{\"summary\":{"));
  // Defaults are printed: level 0's index, the first level's parent -1.
  EXPECT_THAT(lines[1], HasSubstr("\"index\":0"));
  EXPECT_THAT(lines[1], HasSubstr("\"parent\":-1"));
  EXPECT_THAT(lines[0], HasSubstr("\"scheme\":\"SCHEME_EXACT\""));
  EXPECT_THAT(lines.back(), HasSubstr("\"gridNodes\":\"251001\""));  // uint64 as a string
  absl::StatusOr<std::vector<v1::GenerateToolpathResponse>> back = ParseJsonl(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), responses.size());
  for (size_t i = 0; i < responses.size(); ++i) {
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals((*back)[i], responses[i])) << i;
  }
}

TEST(JsonlOutputTest, BadLineIsNamed) {
  absl::StatusOr<std::vector<v1::GenerateToolpathResponse>> r =
      ParseJsonl("{\"level\":{}}\n\n{\"nope\":1}\n");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("line 3"));
}

TEST(JsonlOutputTest, FailedStreamIsDataLoss) {
  std::ostringstream out;
  out.setstate(std::ios::badbit);
  JsonlWriter writer(&out);
  EXPECT_EQ(writer.Write(testing::Fig10Responses(1)[0]).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace pocketing::client
