// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/json_input.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using ::testing::HasSubstr;

TEST(JsonInputTest, ReadsTheFig10Example) {
  absl::StatusOr<v1::GenerateToolpathRequest> r =
      ReadJsonRequestFile(testing::ExamplePath("fig10_two_islands.json"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->tool_radius(), 11);
  EXPECT_EQ(r->stepover(), 22);
  EXPECT_EQ(r->scheme(), v1::SCHEME_EXACT);
  EXPECT_EQ(r->pocket().boundary().segments_size(), 4);
  ASSERT_EQ(r->pocket().islands_size(), 2);
  EXPECT_EQ(r->pocket().islands(1).segments(0).line().start().x(), 300);
  EXPECT_EQ(r->label(), "fig10-two-islands");
}

TEST(JsonInputTest, AcceptsCamelCaseAndProtoNamesAndEnumNames) {
  absl::StatusOr<v1::GenerateToolpathRequest> r = ParseJsonRequest(R"({
    "tool_radius": 2.5, "stepover": 1, "scheme": "SCHEME_MULTI_STENCIL", "maxLevels": 3,
    "pocket": {"boundary": {"segments": [{"arc": {"center": {"x": 1, "y": 2}, "radius": 10,
                                                   "sweepAngle": 6.283185307179586}}]}}})");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->tool_radius(), 2.5);
  EXPECT_EQ(r->max_levels(), 3u);
  EXPECT_EQ(r->scheme(), v1::SCHEME_MULTI_STENCIL);
  EXPECT_EQ(r->pocket().boundary().segments(0).arc().sweep_angle(), 6.283185307179586);
}

TEST(JsonInputTest, CarriesMachiningOptions) {
  absl::StatusOr<v1::GenerateToolpathRequest> r = ParseJsonRequest(R"({
    "toolRadius": 2, "stepover": 3,
    "machining": {"order": "ORDER_OUTSIDE_IN", "cutDirection": "CUT_DIRECTION_CONVENTIONAL",
                  "entry": "ENTRY_KIND_RAMP", "clear_residuals": true, "leadIn": 0}})");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_machining());
  EXPECT_EQ(r->machining().order(), v1::MachiningOptions::ORDER_OUTSIDE_IN);
  EXPECT_EQ(r->machining().cut_direction(), v1::CUT_DIRECTION_CONVENTIONAL);
  EXPECT_EQ(r->machining().entry(), v1::ENTRY_KIND_RAMP);
  EXPECT_TRUE(r->machining().clear_residuals());
  // lead_in 0 is present (forces retracts), not the default.
  ASSERT_TRUE(r->machining().has_lead_in());
  EXPECT_EQ(r->machining().lead_in(), 0.0);
  // No machining: levels only.
  absl::StatusOr<v1::GenerateToolpathRequest> plain =
      ParseJsonRequest(R"({"toolRadius": 2, "stepover": 3})");
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_FALSE(plain->has_machining());
}

TEST(JsonInputTest, UnknownFieldIsAnErrorNamingIt) {
  absl::StatusOr<v1::GenerateToolpathRequest> r =
      ParseJsonRequest(R"({"toolRadius": 1, "stepOver": 2})", "job.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("job.json"));
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("stepOver"));
}

TEST(JsonInputTest, MalformedJsonAndWrongTypesAreErrors) {
  EXPECT_FALSE(ParseJsonRequest(R"({"toolRadius": 1,)").ok());
  EXPECT_FALSE(ParseJsonRequest(R"({"toolRadius": "wide"})").ok());
  EXPECT_FALSE(ParseJsonRequest(R"({"scheme": "SCHEME_FASTEST"})").ok());
}

TEST(JsonInputTest, MissingFileIsNotFound) {
  absl::StatusOr<v1::GenerateToolpathRequest> r = ReadJsonRequestFile("/nonexistent/job.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("/nonexistent/job.json"));
}

}  // namespace
}  // namespace pocketing::client
