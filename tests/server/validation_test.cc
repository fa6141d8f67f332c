// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The validation rules one by one through gRPC are in pocketing_service_test;
// here: the path mapping, the piece count, the bounded BadRequest and what
// ValidateRequest hands back.

#include "server/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "server/rpc_status.h"
#include "tests/server/server_test_util.h"

namespace pocketing::server {
namespace {

using testing::CircleProto;
using testing::RectangleRequest;

TEST(PocketDefectPathTest, NamesLoopSegmentAndField) {
  EXPECT_EQ(PocketDefectPath({-1, -1, "", ""}), "pocket");
  EXPECT_EQ(PocketDefectPath({0, -1, "", ""}), "pocket.boundary");
  EXPECT_EQ(PocketDefectPath({0, 4, "", ""}), "pocket.boundary.segments[4]");
  EXPECT_EQ(PocketDefectPath({3, 0, "arc.radius", ""}), "pocket.islands[2].segments[0].arc.radius");
  EXPECT_EQ(PocketDefectPath({1, 2, "polyline.bulges[3]", ""}),
            "pocket.islands[0].segments[2].polyline.bulges[3]");
}

TEST(CountSegmentPiecesTest, CountsPolylinePiecesAndNurbsSpans) {
  v1::Pocket pocket;
  *pocket.mutable_boundary() = testing::RectangleProto(0, 0, 10, 10);  // 4
  *pocket.add_islands() = CircleProto(5, 5, 1);                        // 1
  v1::Polyline* polyline = pocket.add_islands()->add_segments()->mutable_polyline();
  for (int i = 0; i < 6; ++i) polyline->add_points();  // 5 pieces
  v1::Nurbs* nurbs = pocket.add_islands()->add_segments()->mutable_nurbs();
  nurbs->set_degree(3);
  for (int i = 0; i < 7; ++i) nurbs->add_control_points();  // 4 spans
  EXPECT_EQ(CountSegmentPieces(pocket), 4u + 1u + 5u + 4u);
}

TEST(ValidateRequestTest, ValidRequestHandsBackTheConvertedPocket) {
  v1::GenerateToolpathRequest request = RectangleRequest(10, 8, 1, 1, 0.1);
  *request.mutable_pocket()->add_islands() = CircleProto(5, 4, 1);
  Pocket pocket;
  EXPECT_TRUE(ValidateRequest(request, RequestLimits(), &pocket).empty());
  ASSERT_EQ(pocket.boundary.segments.size(), 4u);
  ASSERT_EQ(pocket.islands.size(), 1u);
  const Line& first = std::get<Line>(pocket.boundary.segments[0]);
  EXPECT_EQ(first.start, (Vec2{0, 0}));
  EXPECT_EQ(first.end, (Vec2{10, 0}));
  const Arc& island = std::get<Arc>(pocket.islands[0].segments[0]);
  EXPECT_EQ(island.radius, 1.0);
}

TEST(ValidateRequestTest, ReportsEveryScalarViolationInFieldOrder) {
  v1::GenerateToolpathRequest request = RectangleRequest(10, 10, 0, -1, -1);
  request.set_boundary_sample_ratio(2);
  request.set_tolerance(-1);
  request.set_scheme(static_cast<v1::Scheme>(9));
  const std::vector<FieldViolation> v = ValidateRequest(request, RequestLimits());
  ASSERT_EQ(v.size(), 6u);
  EXPECT_EQ(v[0].field, "tool_radius");
  EXPECT_EQ(v[1].field, "stepover");
  EXPECT_EQ(v[2].field, "grid_resolution");
  EXPECT_EQ(v[3].field, "scheme");
  EXPECT_EQ(v[4].field, "boundary_sample_ratio");
  EXPECT_EQ(v[5].field, "tolerance");
}

TEST(ValidateRequestTest, DescriptionsSayWhatWasSentAndWhatIsAllowed) {
  const std::vector<FieldViolation> v =
      ValidateRequest(RectangleRequest(10, 10, 1, 2.5, 0.1), RequestLimits());
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "stepover");
  EXPECT_NE(v[0].description.find("2.5"), std::string::npos) << v[0].description;
  EXPECT_NE(v[0].description.find("diameter"), std::string::npos) << v[0].description;
}

TEST(ValidateRequestTest, GridResolutionIsAtMostThePocketsLargerSide) {
  // RectangleRequest(10, 8, ...)'s larger side is 10. Found by
  // request_fuzzer: 8.98847e307 overflowed the grid's origin to -inf.
  for (const double h : {10.5, 1e6, 8.98847e307}) {
    v1::GenerateToolpathRequest request = RectangleRequest(10, 8, 1, 1, h);
    const std::vector<FieldViolation> v = ValidateRequest(request, RequestLimits());
    ASSERT_EQ(v.size(), 1u) << h;
    EXPECT_EQ(v[0].field, "grid_resolution");
    EXPECT_NE(v[0].description.find("larger side 10"), std::string::npos) << v[0].description;
  }
  EXPECT_TRUE(ValidateRequest(RectangleRequest(10, 8, 1, 1, 10), RequestLimits()).empty());
}

TEST(ValidateRequestTest, NoGeometryCheckWithABadTolerance) {
  // The boundary is open, but with no usable tolerance only the tolerance is
  // reported (closure is judged against it).
  v1::GenerateToolpathRequest request = RectangleRequest(10, 10, 1, 1, 0.1);
  request.mutable_pocket()->mutable_boundary()->mutable_segments()->RemoveLast();
  request.set_tolerance(std::numeric_limits<double>::quiet_NaN());
  const std::vector<FieldViolation> v = ValidateRequest(request, RequestLimits());
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "tolerance");
}

// --- Machining options: one bad value each, named by its path, the message
// stating the allowed range (tool_radius 1 in the base request).

struct MachiningCase {
  const char* name;
  std::function<void(v1::MachiningOptions*)> mutate;
  const char* field;
  const char* range;  // a substring of the description
};

std::vector<MachiningCase> MachiningCases() {
  using M = v1::MachiningOptions;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  return {
      {"order_unknown", [](M* m) { m->set_order(static_cast<M::Order>(3)); }, "machining.order",
       "ORDER_OUTSIDE_IN"},
      {"cut_direction_unknown",
       [](M* m) { m->set_cut_direction(static_cast<v1::CutDirection>(-1)); },
       "machining.cut_direction", "CUT_DIRECTION_CONVENTIONAL"},
      {"stock_negative", [](M* m) { m->set_stock_to_leave(-0.1); }, "machining.stock_to_leave",
       ">= 0"},
      {"stock_nan", [nan](M* m) { m->set_stock_to_leave(nan); }, "machining.stock_to_leave",
       "finite"},
      {"entry_none", [](M* m) { m->set_entry(v1::ENTRY_KIND_NONE); }, "machining.entry",
       "ENTRY_KIND_HELIX"},
      {"entry_unknown", [](M* m) { m->set_entry(static_cast<v1::EntryKind>(9)); },
       "machining.entry", "ENTRY_KIND_RAMP"},
      {"entry_angle_negative", [](M* m) { m->set_entry_angle(-0.1); }, "machining.entry_angle",
       "(0, pi/2)"},
      {"entry_angle_right", [](M* m) { m->set_entry_angle(std::numbers::pi / 2); },
       "machining.entry_angle", "(0, pi/2)"},
      {"entry_angle_inf", [inf](M* m) { m->set_entry_angle(inf); }, "machining.entry_angle",
       "finite"},
      {"helix_radius_beyond_tool", [](M* m) { m->set_helix_radius(1.5); }, "machining.helix_radius",
       "[0, 1]"},
      {"helix_radius_negative", [](M* m) { m->set_helix_radius(-0.5); }, "machining.helix_radius",
       "[0, 1]"},
      {"entry_depth_negative", [](M* m) { m->set_entry_depth(-2); }, "machining.entry_depth",
       ">= 0"},
      {"lead_in_beyond_diameter", [](M* m) { m->set_lead_in(2.5); }, "machining.lead_in", "[0, 2]"},
      {"lead_in_negative", [](M* m) { m->set_lead_in(-1); }, "machining.lead_in", "[0, 2]"},
      {"coverage_resolution_negative", [](M* m) { m->set_coverage_resolution(-0.01); },
       "machining.coverage_resolution", ">= 0"},
      {"coverage_resolution_beyond_the_pocket", [](M* m) { m->set_coverage_resolution(10.5); },
       "machining.coverage_resolution", "larger side 10"},
      {"coverage_resolution_near_the_largest_double",
       [](M* m) { m->set_coverage_resolution(8.98847e307); }, "machining.coverage_resolution",
       "larger side 10"},
      {"engagement_limit_beyond_pi", [](M* m) { m->set_engagement_limit(3.5); },
       "machining.engagement_limit", "[0, pi]"},
      {"engagement_limit_negative", [](M* m) { m->set_engagement_limit(-0.1); },
       "machining.engagement_limit", "[0, pi]"},
      {"engagement_limit_nan", [nan](M* m) { m->set_engagement_limit(nan); },
       "machining.engagement_limit", "[0, pi]"},
      {"engagement_resolution_negative", [](M* m) { m->set_engagement_resolution(-1); },
       "machining.engagement_resolution", ">= 0"},
  };
}

class MachiningValidationTest : public ::testing::TestWithParam<MachiningCase> {};

TEST_P(MachiningValidationTest, NamesTheOptionAndItsRange) {
  v1::GenerateToolpathRequest request = RectangleRequest(10, 8, 1, 1, 0.1);
  request.mutable_machining();
  ASSERT_TRUE(ValidateRequest(request, RequestLimits()).empty()) << "the base is valid";
  GetParam().mutate(request.mutable_machining());
  const std::vector<FieldViolation> v = ValidateRequest(request, RequestLimits());
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, GetParam().field);
  EXPECT_NE(v[0].description.find(GetParam().range), std::string::npos) << v[0].description;
}

INSTANTIATE_TEST_SUITE_P(EveryOption, MachiningValidationTest,
                         ::testing::ValuesIn(MachiningCases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ValidateRequestTest, MachiningBoundariesAreAccepted) {
  v1::GenerateToolpathRequest request = RectangleRequest(10, 8, 1, 1, 0.1);
  v1::MachiningOptions* m = request.mutable_machining();
  m->set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
  m->set_cut_direction(v1::CUT_DIRECTION_CONVENTIONAL);
  m->set_entry(v1::ENTRY_KIND_PLUNGE);
  m->set_helix_radius(1.0);  // = tool_radius
  m->set_lead_in(2.0);       // = 2 * tool_radius
  m->set_lead_in(0.0);
  m->set_entry_angle(1.5);
  EXPECT_TRUE(ValidateRequest(request, RequestLimits()).empty());
}

TEST(ValidateRequestTest, AdaptStepoverCountsLevelsAtAnEighthOfTheStepover) {
  // 200 x 200 at R 1, S 1: about 151 levels; adapt_stepover may need 8 times
  // as many, beyond a limit of 1000.
  v1::GenerateToolpathRequest request = RectangleRequest(200, 200, 1, 1, 0.0);
  RequestLimits limits;
  limits.max_levels = 1000;
  EXPECT_TRUE(ValidateRequest(request, limits).empty());
  request.mutable_machining()->set_adapt_stepover(true);
  const std::vector<FieldViolation> v = ValidateRequest(request, limits);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "stepover");
}

TEST(BadRequestStatusTest, CarriesEveryViolationUpToTheCap) {
  std::vector<FieldViolation> violations = {{"tool_radius", "must be > 0"},
                                            {"stepover", "must be > 0"}};
  const grpc::Status status = BadRequestStatus(violations);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("tool_radius"), std::string::npos);
  const std::optional<google::rpc::Status> rpc = ParseRpcStatus(status);
  ASSERT_TRUE(rpc.has_value());
  EXPECT_EQ(rpc->code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(rpc->message(), status.error_message());
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(status);
  ASSERT_TRUE(bad.has_value());
  ASSERT_EQ(bad->field_violations_size(), 2);
  EXPECT_EQ(bad->field_violations(1).field(), "stepover");
  EXPECT_EQ(bad->field_violations(1).description(), "must be > 0");
}

TEST(BadRequestStatusTest, ManyViolationsAreBoundedToFitATrailer) {
  std::vector<FieldViolation> violations;
  for (int i = 0; i < 500; ++i) {
    violations.push_back(
        {"pocket.boundary.segments[" + std::to_string(i) + "].line.end.x", std::string(1000, 'x')});
  }
  const grpc::Status status = BadRequestStatus(violations);
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(status);
  ASSERT_TRUE(bad.has_value());
  ASSERT_EQ(bad->field_violations_size(), static_cast<int>(kMaxFieldViolations));
  for (const auto& v : bad->field_violations()) {
    EXPECT_LE(v.description().size(), kMaxDescriptionBytes);
  }
  EXPECT_NE(bad->field_violations(kMaxFieldViolations - 1).description().find("493 more"),
            std::string::npos);
  // gRPC refuses trailers beyond 8 KiB by default; stay well under.
  EXPECT_LT(status.error_details().size() + status.error_message().size(), 4096u);
}

TEST(ErrorInfoStatusTest, CarriesReasonDomainAndMetadata) {
  const grpc::Status status = ErrorInfoStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "busy",
                                              "QUEUE_FULL", {{"workers", "2"}});
  const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "QUEUE_FULL");
  EXPECT_EQ(info->domain(), "pocketing.v1");
  EXPECT_EQ(info->metadata().at("workers"), "2");
  EXPECT_FALSE(FindBadRequest(status).has_value());
  EXPECT_FALSE(FindErrorInfo(grpc::Status::OK).has_value());
}

}  // namespace
}  // namespace pocketing::server
