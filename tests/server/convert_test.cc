// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/convert.h"

#include <gtest/gtest.h>

#include <variant>

#include "google/protobuf/util/message_differencer.h"

namespace pocketing::server {
namespace {

using google::protobuf::util::MessageDifferencer;

v1::Point P(double x, double y) {
  v1::Point p;
  p.set_x(x);
  p.set_y(y);
  return p;
}

// Every curve survives proto -> core -> proto unchanged.
TEST(ConvertTest, SegmentsRoundTripExactly) {
  std::vector<v1::Segment> segments(5);
  *segments[0].mutable_line()->mutable_start() = P(0.1, -2.5);
  *segments[0].mutable_line()->mutable_end() = P(1e-300, 7e300);
  v1::Arc* arc = segments[1].mutable_arc();
  *arc->mutable_center() = P(3, 4);
  arc->set_radius(2.25);
  arc->set_start_angle(-0.5);
  arc->set_sweep_angle(-1.75);
  v1::CubicBezier* cubic = segments[2].mutable_cubic();
  *cubic->mutable_p0() = P(0, 0);
  *cubic->mutable_p1() = P(1, 2);
  *cubic->mutable_p2() = P(3, 2);
  *cubic->mutable_p3() = P(4, 0);
  v1::Nurbs* nurbs = segments[3].mutable_nurbs();
  nurbs->set_degree(2);
  for (double k : {0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0}) nurbs->add_knots(k);
  for (int i = 0; i < 4; ++i) *nurbs->add_control_points() = P(i, i * i);
  for (double w : {1.0, 0.5, 2.0, 1.0}) nurbs->add_weights(w);
  v1::Polyline* polyline = segments[4].mutable_polyline();
  for (int i = 0; i < 3; ++i) *polyline->add_points() = P(i, -i);
  polyline->add_bulges(0.25);

  for (const v1::Segment& s : segments) {
    const std::optional<Segment> core = ToCoreSegment(s);
    ASSERT_TRUE(core.has_value());
    v1::Segment back;
    ToProtoSegment(*core, &back);
    std::string diff;
    MessageDifferencer differencer;
    differencer.ReportDifferencesToString(&diff);
    EXPECT_TRUE(differencer.Compare(s, back)) << diff;
  }
  const std::optional<Segment> nurbs_segment = ToCoreSegment(segments[3]);
  const Nurbs& n = std::get<Nurbs>(*nurbs_segment);
  EXPECT_EQ(n.degree, 2);
  EXPECT_EQ(n.knots.size(), 7u);
  EXPECT_EQ(n.weights[2], 2.0);
  EXPECT_EQ(n.control_points[3], (Vec2{3, 9}));
}

TEST(ConvertTest, UnsetCurveAndHugeDegree) {
  EXPECT_FALSE(ToCoreSegment(v1::Segment()).has_value());
  v1::Segment s;
  s.mutable_nurbs()->set_degree(4000000000u);
  EXPECT_EQ(std::get<Nurbs>(*ToCoreSegment(s)).degree, INT_MAX);
}

TEST(ConvertTest, PocketKeepsLoopOrder) {
  v1::Pocket pocket;
  pocket.mutable_boundary()->add_segments()->mutable_line();
  for (int i = 0; i < 3; ++i) {
    v1::Arc* arc = pocket.add_islands()->add_segments()->mutable_arc();
    arc->set_radius(i + 1);
  }
  const Pocket core = ToCorePocket(pocket);
  ASSERT_EQ(core.islands.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(std::get<Arc>(core.islands[i].segments[0]).radius, i + 1);
}

TEST(ConvertTest, OptionsDefaults) {
  v1::GenerateToolpathRequest request;
  request.set_tool_radius(2);
  request.set_stepover(1.5);
  request.set_max_levels(7);
  ToolpathOptions o = ToCoreOptions(request);
  EXPECT_EQ(o.tool_radius, 2.0);
  EXPECT_EQ(o.stepover, 1.5);
  EXPECT_EQ(o.grid_resolution, 0.0);
  EXPECT_EQ(o.scheme, kDefaultScheme);
  EXPECT_EQ(o.tolerance, kDefaultTolerance);
  EXPECT_EQ(o.boundary_sample_ratio, 1.0);
  EXPECT_EQ(o.max_levels, 7u);
  request.set_scheme(v1::SCHEME_AXIS);
  request.set_tolerance(0.01);
  request.set_boundary_sample_ratio(0.5);
  request.set_grid_resolution(0.2);
  o = ToCoreOptions(request);
  EXPECT_EQ(o.scheme, Scheme::kAxis);
  EXPECT_EQ(o.tolerance, 0.01);
  EXPECT_EQ(o.boundary_sample_ratio, 0.5);
  EXPECT_EQ(o.grid_resolution, 0.2);
}

TEST(ConvertTest, SchemesMapBothWays) {
  for (Scheme s : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    EXPECT_EQ(ToCoreScheme(ToProtoScheme(s)), s);
  }
  EXPECT_FALSE(ToCoreScheme(v1::SCHEME_UNSPECIFIED).has_value());
  EXPECT_FALSE(ToCoreScheme(static_cast<v1::Scheme>(42)).has_value());
}

TEST(ConvertTest, LevelCarriesEveryField) {
  OffsetLevel level;
  level.index = 3;
  level.offset = 4.5;
  level.topology_unresolved = true;
  level.topology_note = "near (1, 2)";
  Contour outer;
  outer.points = {{0, 0}, {1, 0}, {1, 1}};
  outer.parent = 2;
  Contour hole;
  hole.points = {{0.2, 0.2}, {0.2, 0.4}, {0.4, 0.2}};
  hole.is_hole = true;
  hole.segments.push_back(Line{{0, 0}, {1, 1}});
  level.contours = {outer, hole};
  v1::OffsetLevel out;
  ToProtoLevel(std::move(level), &out);
  EXPECT_EQ(out.index(), 3u);
  EXPECT_EQ(out.offset(), 4.5);
  EXPECT_TRUE(out.topology_unresolved());
  EXPECT_EQ(out.topology_note(), "near (1, 2)");
  ASSERT_EQ(out.contours_size(), 2);
  EXPECT_EQ(out.contours(0).points_size(), 3);
  EXPECT_EQ(out.contours(0).points(2).y(), 1.0);
  EXPECT_EQ(out.contours(0).parent(), 2);
  EXPECT_FALSE(out.contours(0).is_hole());
  EXPECT_TRUE(out.contours(1).is_hole());
  EXPECT_EQ(out.contours(1).parent(), -1);
  ASSERT_EQ(out.contours(1).segments_size(), 1);
  EXPECT_EQ(out.contours(1).segments(0).line().end().x(), 1.0);
}

}  // namespace
}  // namespace pocketing::server
