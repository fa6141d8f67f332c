// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/jsonl_output.h"

#include <sstream>

#include "absl/strings/str_split.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/message_differencer.h"
#include "gtest/gtest.h"
#include "tests/client/synthetic_job.h"

namespace pocketing::client {
namespace {

using ::testing::HasSubstr;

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
