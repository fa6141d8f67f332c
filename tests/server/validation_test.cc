// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The validation rules one by one through gRPC are in pocketing_service_test;
// here: the path mapping, the piece count, the bounded BadRequest and what
// ValidateRequest hands back.

#include "server/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <variant>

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
