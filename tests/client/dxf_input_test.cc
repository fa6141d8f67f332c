// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/dxf_input.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "absl/strings/str_format.h"
#include "client/internal/curves.h"
#include "client/json_input.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

#ifdef POCKETING_HAVE_DIME
#include <dime/Input.h>
#include <dime/Model.h>
#include <dime/entities/Arc.h>
#include <dime/entities/LWPolyline.h>
#include <dime/entities/Line.h>
#include <dime/entities/Spline.h>
#include <dime/sections/EntitiesSection.h>
#endif

namespace pocketing::client {
namespace {

using internal::EndPoint;
using internal::StartPoint;
using internal::ToVec2;
using ::testing::HasSubstr;
using testing::SamplePoints;
constexpr double kPi = std::numbers::pi;

// Groups builds DXF text group by group.
class Groups {
 public:
  Groups& G(int code, const std::string& value) {
    text_ << code << "\n" << value << "\n";
    return *this;
  }
  Groups& G(int code, double value) { return G(code, absl::StrFormat("%.17g", value)); }
  Groups& Line(Vec2 a, Vec2 b) {
    return G(0, "LINE").G(8, "0").G(10, a.x).G(20, a.y).G(30, 0.0).G(11, b.x).G(21, b.y).G(31, 0.0);
  }
  Groups& Arc(Vec2 c, double r, double a0, double a1) {
    return G(0, "ARC").G(8, "0").G(10, c.x).G(20, c.y).G(40, r).G(50, a0).G(51, a1);
  }
  Groups& Circle(Vec2 c, double r) {
    return G(0, "CIRCLE").G(8, "0").G(10, c.x).G(20, c.y).G(40, r);
  }
  std::string str() const { return text_.str(); }

 private:
  std::ostringstream text_;
};

// Drawing wraps entities into a DXF with an optional $INSUNITS header.
std::string Drawing(const Groups& entities, int insunits = -1) {
  Groups g;
  if (insunits >= 0)
    g.G(0, "SECTION")
        .G(2, "HEADER")
        .G(9, "$INSUNITS")
        .G(70, std::to_string(insunits))
        .G(0, "ENDSEC");
  return g.str() + "0\nSECTION\n2\nENTITIES\n" + entities.str() + "0\nENDSEC\n0\nEOF\n";
}

// LineOf returns the 1-based line of the group code whose value line is the
// first line equal to `value`.
int LineOf(const std::string& text, const std::string& value) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line == value) return n - 1;
  }
  return -1;
}

absl::StatusOr<ImportedDrawing> Parse(const std::string& text, DrawingOptions options = {}) {
  return ParseDxf(text, options, "test.dxf");
}

std::string Message(const absl::StatusOr<ImportedDrawing>& r) {
  return std::string(r.status().message());
}

TEST(DxfInputTest, LineCoordinatesAreKeptToFullDoublePrecision) {
  // float (libdime's dxfdouble) would round 12345.678901234567 to 12345.6787109375.
  const Vec2 a{12345.678901234567, 0.1}, b{12399.5, 0.30000000000000004},
      c{12350.25, 77.123456789012345};
  const std::string text = Drawing(Groups().Line(a, b).Line(b, c).Line(c, a));
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  const v1::Loop& loop = r->pockets[0].boundary();
  ASSERT_EQ(loop.segments_size(), 3);
  EXPECT_EQ(loop.segments(0).line().start().x(), std::strtod("12345.678901234567", nullptr));
  EXPECT_EQ(loop.segments(0).line().start().y(), 0.1);
  EXPECT_EQ(loop.segments(2).line().start().y(), std::strtod("77.123456789012345", nullptr));
  EXPECT_EQ(r->unit, LengthUnit::kMillimetre);
  EXPECT_THAT(r->source_unit, HasSubstr("no $INSUNITS"));
}

TEST(DxfInputTest, ArcAnglesBecomeRadiansCounterClockwise) {
  // A half disk: the ARC from 0 to 180 degrees and its diameter.
  absl::StatusOr<ImportedDrawing> r =
      Parse(Drawing(Groups().Arc({0, 0}, 5, 0, 180).Line({-5, 0}, {5, 0})));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Arc& arc = r->pockets[0].boundary().segments(0).arc();
  EXPECT_EQ(arc.radius(), 5);
  EXPECT_EQ(arc.start_angle(), 0);
  EXPECT_NEAR(arc.sweep_angle(), kPi, 1e-15);
  // Through 0 degrees: 350 -> 10 is a 20 degree sweep.
  const Vec2 p350{5 * std::cos(350 * kPi / 180), 5 * std::sin(350 * kPi / 180)};
  const Vec2 p10{5 * std::cos(10 * kPi / 180), 5 * std::sin(10 * kPi / 180)};
  r = Parse(Drawing(Groups().Arc({0, 0}, 5, 350, 10).Line(p10, p350)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Arc& a2 = r->pockets[0].boundary().segments(0).arc();
  EXPECT_NEAR(a2.start_angle(), 350 * kPi / 180, 1e-15);
  EXPECT_NEAR(a2.sweep_angle(), 20 * kPi / 180, 1e-15);
}

TEST(DxfInputTest, CircleIsAFullTurn) {
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Groups().Circle({3, 4}, 2)));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  const v1::Arc& arc = r->pockets[0].boundary().segments(0).arc();
  EXPECT_EQ(ToVec2(arc.center()), (Vec2{3, 4}));
  EXPECT_EQ(arc.radius(), 2);
  EXPECT_NEAR(arc.sweep_angle(), 2 * kPi, 1e-15);
}

TEST(DxfInputTest, NegativeExtrusionMirrorsObjectCoordinates) {
  // ARC in an OCS with extrusion (0,0,-1): object x is world -x, so the
  // counter-clockwise object arc from 0 to 90 degrees runs clockwise in the
  // world from (-1, 0) to (0, 1).
  Groups g;
  g.G(0, "ARC").G(8, "0").G(10, 0.0).G(20, 0.0).G(40, 1.0).G(50, 0.0).G(51, 90.0);
  g.G(210, 0.0).G(220, 0.0).G(230, -1.0);
  g.Line({0, 1}, {-1, 0});
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& arc = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(arc.has_arc());
  EXPECT_VEC_NEAR(StartPoint(arc), (Vec2{-1, 0}), 1e-15);
  EXPECT_VEC_NEAR(EndPoint(arc), (Vec2{0, 1}), 1e-15);
  EXPECT_NEAR(arc.arc().sweep_angle(), -kPi / 2, 1e-15);
  // CIRCLE center in the mirrored OCS.
  Groups c;
  c.G(0, "CIRCLE").G(8, "0").G(10, 10.0).G(20, 5.0).G(40, 1.0).G(210, 0.0).G(220, 0.0).G(230, -1.0);
  r = Parse(Drawing(c));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_VEC_NEAR(ToVec2(r->pockets[0].boundary().segments(0).arc().center()), (Vec2{-10, 5}),
                  1e-15);
}

// Slot returns an LWPOLYLINE: straight sides from x 45 to 75 at y 50 and 70,
// half-circle ends of radius 10 (bulge 1).
Groups& Slot(Groups& g, double nz = 1.0) {
  g.G(0, "LWPOLYLINE").G(8, "0").G(90, "4").G(70, "1");
  if (nz != 1.0) g.G(210, 0.0).G(220, 0.0).G(230, nz);
  g.G(10, 45.0).G(20, 50.0).G(10, 75.0).G(20, 50.0).G(42, 1.0).G(10, 75.0).G(20, 70.0);
  g.G(10, 45.0).G(20, 70.0).G(42, 1.0);
  return g;
}

TEST(DxfInputTest, LwPolylineBulgesFollowTheirVertices) {
  Groups g;
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Slot(g)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(s.has_polyline());
  const v1::Polyline& p = s.polyline();
  ASSERT_EQ(p.points_size(), 5);  // the closing vertex is appended
  EXPECT_EQ(ToVec2(p.points(4)), (Vec2{45, 50}));
  ASSERT_EQ(p.bulges_size(), 4);
  EXPECT_EQ(p.bulges(0), 0);
  EXPECT_EQ(p.bulges(1), 1);
  EXPECT_EQ(p.bulges(2), 0);
  EXPECT_EQ(p.bulges(3), 1);
  // The ends bulge outwards: the curve reaches x = 85 and x = 35.
  std::vector<Vec2> pts{StartPoint(s)};
  internal::AppendFlattened(s, 1e-6, &pts);
  const Box box = internal::PolygonBox(pts);
  EXPECT_NEAR(box.max.x, 85, 1e-6);
  EXPECT_NEAR(box.min.x, 35, 1e-6);
  EXPECT_NEAR(box.min.y, 50, 1e-12);
  EXPECT_NEAR(box.max.y, 70, 1e-12);
}

TEST(DxfInputTest, MirroredLwPolylineNegatesXAndBulges) {
  Groups g;
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Slot(g, -1.0)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(s.has_polyline());
  EXPECT_EQ(ToVec2(s.polyline().points(1)), (Vec2{-75, 50}));
  EXPECT_EQ(s.polyline().bulges(1), -1);
  std::vector<Vec2> pts{StartPoint(s)};
  internal::AppendFlattened(s, 1e-6, &pts);
  const Box box = internal::PolygonBox(pts);
  EXPECT_NEAR(box.min.x, -85, 1e-6);
  EXPECT_NEAR(box.max.x, -35, 1e-6);
}

TEST(DxfInputTest, OldStylePolylineWithVertices) {
  Groups g;
  g.G(0, "POLYLINE").G(8, "0").G(66, "1").G(70, "1").G(10, 0.0).G(20, 0.0).G(30, 0.0);
  g.G(0, "VERTEX").G(8, "0").G(10, 0.0).G(20, 0.0);
  g.G(0, "VERTEX").G(8, "0").G(10, 10.0).G(20, 0.0).G(42, -0.5);
  g.G(0, "VERTEX").G(8, "0").G(10, 10.0).G(20, 10.0);
  g.G(0, "SEQEND").G(8, "0");
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Polyline& p = r->pockets[0].boundary().segments(0).polyline();
  ASSERT_EQ(p.points_size(), 4);
  EXPECT_EQ(ToVec2(p.points(2)), (Vec2{10, 10}));
  ASSERT_EQ(p.bulges_size(), 3);
  EXPECT_EQ(p.bulges(1), -0.5);
}

TEST(DxfInputTest, PolylineWithoutSeqendIsTruncated) {
  Groups g;
  g.G(0, "POLYLINE").G(8, "0").G(70, "1");
  g.G(0, "VERTEX").G(8, "0").G(10, 0.0).G(20, 0.0);
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("POLYLINE has no SEQEND"));
}

TEST(DxfInputTest, RationalSplineKeepsKnotsWeightsAndControlPoints) {
  // The full circle of radius 2 about (1, 1) as a rational quadratic spline:
  // nine control points on the square, corner weights sqrt(1/2).
  const double w = std::sqrt(0.5);
  const Vec2 cps[9] = {{3, 1},   {3, 3},  {1, 3},  {-1, 3}, {-1, 1},
                       {-1, -1}, {1, -1}, {3, -1}, {3, 1}};
  const double knots[12] = {0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4};
  Groups g;
  g.G(0, "SPLINE").G(8, "0").G(70, "13").G(71, "2").G(72, "12").G(73, "9").G(74, "0");
  for (double k : knots) g.G(40, k);
  for (int i = 0; i < 9; ++i) g.G(10, cps[i].x).G(20, cps[i].y).G(30, 0.0).G(41, i % 2 ? w : 1.0);
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(s.has_nurbs());
  const v1::Nurbs& n = s.nurbs();
  EXPECT_EQ(n.degree(), 2u);
  ASSERT_EQ(n.knots_size(), 12);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(n.knots(i), knots[i]);
  ASSERT_EQ(n.control_points_size(), 9);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(ToVec2(n.control_points(i)), cps[i]);
  ASSERT_EQ(n.weights_size(), 9);
  EXPECT_EQ(n.weights(1), w);
  for (Vec2 p : SamplePoints(s, 97)) EXPECT_NEAR(Distance(p, {1, 1}), 2.0, 1e-13);
}

TEST(DxfInputTest, SplineWithAllUnitWeightsHasNone) {
  Groups g;
  g.G(0, "SPLINE").G(8, "0").G(71, "1").G(72, "6").G(73, "4");
  for (double k : {0, 0, 1, 2, 3, 3}) g.G(40, k);
  for (Vec2 p : {Vec2{0, 0}, Vec2{4, 0}, Vec2{4, 4}, Vec2{0, 0}})
    g.G(10, p.x).G(20, p.y).G(41, 1.0);
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].boundary().segments(0).nurbs().weights_size(), 0);
}

TEST(DxfInputTest, SplineKnotCountMismatchNamesTheLine) {
  Groups lines;
  lines.Line({0, 0}, {4, 0});
  Groups g = std::move(lines);
  g.G(0, "SPLINE").G(8, "0").G(71, "3").G(73, "4");
  for (double k : {0, 0, 0, 1, 1, 1}) g.G(40, k);  // degree 3 needs 8
  for (Vec2 p : {Vec2{4, 0}, Vec2{4, 2}, Vec2{2, 4}, Vec2{0, 0}}) g.G(10, p.x).G(20, p.y);
  const std::string text = Drawing(g);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr(absl::StrFormat("line %d", LineOf(text, "SPLINE"))));
  EXPECT_THAT(Message(r), HasSubstr("6 knots"));
}

TEST(DxfInputTest, SplineWithOnlyFitPointsIsExplained) {
  Groups g;
  g.G(0, "SPLINE").G(8, "0").G(71, "3").G(74, "3");
  for (Vec2 p : {Vec2{0, 0}, Vec2{1, 1}, Vec2{2, 0}}) g.G(11, p.x).G(21, p.y);
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("fit points but no control points"));
}

Groups Ellipse(Vec2 c, Vec2 major, double ratio, double t0, double t1, double nz = 1.0) {
  Groups g;
  g.G(0, "ELLIPSE")
      .G(8, "0")
      .G(10, c.x)
      .G(20, c.y)
      .G(30, 0.0)
      .G(11, major.x)
      .G(21, major.y)
      .G(31, 0.0);
  g.G(210, 0.0).G(220, 0.0).G(230, nz).G(40, ratio).G(41, t0).G(42, t1);
  return g;
}

TEST(DxfInputTest, EllipseIsAnExactRationalNurbs) {
  // Major axis (3, 4) (length 5) rotated, minor 2: points satisfy the
  // ellipse's equation in its own frame.
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Ellipse({1, 2}, {3, 4}, 0.4, 0, 2 * kPi)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(s.has_nurbs());
  EXPECT_EQ(s.nurbs().degree(), 2u);
  EXPECT_EQ(s.nurbs().control_points_size(), 9);  // four quarter spans
  const Vec2 axis = Vec2{3, 4} / 5.0;
  for (Vec2 p : SamplePoints(s, 200)) {
    const Vec2 d = p - Vec2{1, 2};
    const double a = Dot(d, axis), b = Cross(axis, d);
    EXPECT_NEAR(a * a / 25 + b * b / 4, 1.0, 1e-13);
  }
  EXPECT_VEC_NEAR(StartPoint(s), (Vec2{4, 6}), 1e-13);
}

TEST(DxfInputTest, PartialEllipseRunsFromStartToEndParameter) {
  // Upper half (t from 0 to pi) closed by the major axis.
  absl::StatusOr<ImportedDrawing> r =
      Parse(Drawing(Ellipse({0, 0}, {10, 0}, 0.5, 0, kPi).Line({-10, 0}, {10, 0})));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  EXPECT_VEC_NEAR(StartPoint(s), (Vec2{10, 0}), 1e-13);
  EXPECT_VEC_NEAR(EndPoint(s), (Vec2{-10, 0}), 1e-13);
  for (Vec2 p : SamplePoints(s, 50)) EXPECT_GE(p.y, -1e-12);
  // With extrusion (0,0,-1) the same parameters run clockwise: lower half.
  r = Parse(Drawing(Ellipse({0, 0}, {10, 0}, 0.5, 0, kPi, -1.0).Line({-10, 0}, {10, 0})));
  ASSERT_TRUE(r.ok()) << r.status();
  for (Vec2 p : SamplePoints(r->pockets[0].boundary().segments(0), 50)) EXPECT_LE(p.y, 1e-12);
}

TEST(DxfInputTest, CircularEllipseIsAnArc) {
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Ellipse({5, 5}, {0, 2}, 1.0, 0, 2 * kPi)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(s.has_arc());
  EXPECT_NEAR(s.arc().radius(), 2, 1e-15);
  EXPECT_NEAR(s.arc().start_angle(), kPi / 2, 1e-15);
}

TEST(DxfInputTest, BracketExampleChainsReversedEntitiesAndNestsIslands) {
  absl::StatusOr<ImportedDrawing> r = ReadDxfFile(testing::ExamplePath("bracket.dxf"), {});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  const v1::Pocket& p = r->pockets[0];
  ASSERT_EQ(p.boundary().segments_size(), 8);
  int lines = 0, arcs = 0;
  for (int i = 0; i < 8; ++i) {
    const v1::Segment& s = p.boundary().segments(i);
    lines += s.has_line();
    arcs += s.has_arc();
    EXPECT_LE(Distance(EndPoint(s), StartPoint(p.boundary().segments((i + 1) % 8))), 1e-12);
  }
  EXPECT_EQ(lines, 4);
  EXPECT_EQ(arcs, 4);
  ASSERT_EQ(p.islands_size(), 2);
  EXPECT_TRUE(p.islands(0).segments(0).has_polyline());
  EXPECT_TRUE(p.islands(1).segments(0).has_nurbs());
  EXPECT_THAT(r->source_unit, HasSubstr("$INSUNITS 4"));
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_THAT(r->warnings[0], HasSubstr("1 TEXT"));
}

TEST(DxfInputTest, DisjointOuterLoopsAreSeveralPockets) {
  absl::StatusOr<ImportedDrawing> r =
      Parse(Drawing(Groups().Circle({0, 0}, 5).Circle({20, 0}, 5).Circle({20, 0}, 1)));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 2u);
  EXPECT_EQ(r->pockets[0].islands_size(), 0);
  ASSERT_EQ(r->pockets[1].islands_size(), 1);
  EXPECT_EQ(r->pockets[1].islands(0).segments(0).arc().radius(), 1);
}

TEST(DxfInputTest, InsunitsScalesToMillimetresOrKeepsInches) {
  const Groups circle = std::move(Groups().Circle({1, 2}, 0.5));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(circle, 1));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->unit, LengthUnit::kMillimetre);
  EXPECT_EQ(r->scale, 25.4);
  const v1::Arc& a = r->pockets[0].boundary().segments(0).arc();
  EXPECT_NEAR(a.radius(), 12.7, 1e-12);
  EXPECT_VEC_NEAR(ToVec2(a.center()), (Vec2{25.4, 50.8}), 1e-12);
  EXPECT_THAT(r->source_unit, HasSubstr("inches"));

  DrawingOptions keep;
  keep.keep_inches = true;
  r = Parse(Drawing(circle, 1), keep);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->unit, LengthUnit::kInch);
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 0.5);

  r = Parse(Drawing(circle, 6));  // metres
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->pockets[0].boundary().segments(0).arc().radius(), 500, 1e-12);
  r = Parse(Drawing(circle, 6), keep);  // keep_inches does not keep metres
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->unit, LengthUnit::kMillimetre);

  r = Parse(Drawing(circle, 0));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 0.5);
  EXPECT_THAT(r->source_unit, HasSubstr("unitless"));

  r = Parse(Drawing(circle, 99));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("$INSUNITS 99"));
}

TEST(DxfInputTest, ToleranceIsInOutputUnits) {
  // A 0.0005 in gap is 0.0127 mm: open at tolerance 0.01 mm, closed at 0.02.
  const std::string text =
      Drawing(Groups().Line({0, 0}, {1, 0}).Line({1, 0}, {1, 1}).Line({1, 1}, {0, 0.0005}), 1);
  DrawingOptions options;
  options.tolerance = 0.01;
  EXPECT_FALSE(Parse(text, options).ok());
  options.tolerance = 0.02;
  EXPECT_TRUE(Parse(text, options).ok());
}

TEST(DxfInputTest, LayerFilterAndPaperSpaceAndIgnoredEntities) {
  Groups g;
  g.G(0, "CIRCLE").G(8, "A").G(10, 0.0).G(20, 0.0).G(40, 1.0);
  g.G(0, "CIRCLE").G(8, "B").G(10, 5.0).G(20, 0.0).G(40, 2.0);
  g.G(0, "CIRCLE").G(8, "B").G(67, "1").G(10, 9.0).G(20, 0.0).G(40, 3.0);
  g.G(0, "INSERT").G(8, "B").G(2, "BOLT").G(10, 0.0).G(20, 0.0);
  DrawingOptions options;
  options.layers = {"B"};
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g), options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 2);
  ASSERT_EQ(r->warnings.size(), 2u);
  EXPECT_THAT(r->warnings[0], HasSubstr("1 INSERT"));
  EXPECT_THAT(r->warnings[1], HasSubstr("1 paper-space"));
}

TEST(DxfInputTest, TruncatedFileIsReported) {
  absl::StatusOr<std::string> text = ReadFileToString(testing::ExamplePath("bracket.dxf"));
  ASSERT_TRUE(text.ok());
  // Cut inside the ENTITIES section, at a line boundary.
  std::string cut = text->substr(0, text->size() * 6 / 10);
  cut = cut.substr(0, cut.rfind('\n') + 1);
  if (std::count(cut.begin(), cut.end(), '\n') % 2 == 1) {
    cut = cut.substr(0, cut.rfind('\n', cut.size() - 2) + 1);
  }
  absl::StatusOr<ImportedDrawing> r = Parse(cut);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(r), HasSubstr("truncated"));
  EXPECT_THAT(Message(r), HasSubstr("ENTITIES section"));
  // Cut between a group code and its value.
  r = Parse("0\nSECTION\n2\nENTITIES\n0\nCIRCLE\n10\n");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("line 7: the file ends after group code 10 without its value"));
}

TEST(DxfInputTest, OpenChainSaysWhereTheGapIs) {
  const std::string text =
      Drawing(Groups().Line({0, 0}, {10, 0}).Line({10, 0}, {10, 10}).Line({10, 10.5}, {0, 0}));
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_FALSE(r.ok());
  const std::string m = Message(r);
  EXPECT_THAT(m, HasSubstr("open chain"));
  EXPECT_THAT(m, HasSubstr("(10, 10) of LINE at line"));
  EXPECT_THAT(m, HasSubstr("0.5 away"));
}

TEST(DxfInputTest, NoClosedLoopAndOtherErrors) {
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Groups().Line({0, 0}, {10, 0})));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no closed loop"));

  r = Parse(Drawing(Groups().G(0, "TEXT").G(1, "hello")));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no curves"));

  r = Parse(std::string("AutoCAD Binary DXF\r\n\x1a", 22));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("binary DXF"));

  const std::string bad = Drawing(Groups().G(0, "CIRCLE").G(10, "abc").G(20, 0.0).G(40, 1.0));
  r = Parse(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr(absl::StrFormat("line %d: group code 10 expects a number",
                                                    LineOf(bad, "abc") + 1)));

  r = Parse(
      Drawing(Groups().G(0, "CIRCLE").G(10, 0.0).G(20, 0.0).G(40, 1.0).G(210, 1.0).G(230, 0.0)));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("not in the XY plane"));

  r = Parse(Drawing(Groups().G(0, "CIRCLE").G(10, 0.0).G(20, 0.0).G(40, -1.0)));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("radius -1"));

  r = Parse("0\nSECTION\n2\nHEADER\n0\nENDSEC\n0\nEOF\n");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no ENTITIES section"));

  r = Parse("hello\nworld\n");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("line 1: expected a group code"));
}

#ifdef POCKETING_HAVE_DIME
// libdime, an independent reader, sees the same entities in the bundled
// example (to its float precision).
TEST(DxfInputTest, AgreesWithLibdimeOnTheBracketExample) {
  const std::string path = testing::ExamplePath("bracket.dxf");
  dimeInput in;
  ASSERT_TRUE(in.setFile(path.c_str()));
  dimeModel model;
  ASSERT_TRUE(model.read(&in));
  auto* section = static_cast<dimeEntitiesSection*>(model.findSection("ENTITIES"));
  ASSERT_NE(section, nullptr);
  absl::StatusOr<ImportedDrawing> r = ReadDxfFile(path, {});
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Pocket& p = r->pockets[0];
  std::vector<Vec2> our_ends;
  for (const v1::Segment& s : p.boundary().segments()) {
    our_ends.push_back(StartPoint(s));
    our_ends.push_back(EndPoint(s));
  }
  auto near_any = [&our_ends](Vec2 q) {
    for (Vec2 e : our_ends) {
      if (Distance(e, q) < 1e-4) return true;
    }
    return false;
  };
  int lines = 0, arcs = 0, polylines = 0, splines = 0;
  for (int i = 0; i < section->getNumEntities(); ++i) {
    dimeEntity* e = section->getEntity(i);
    if (e->typeId() == dimeBase::dimeLineType) {
      ++lines;
      auto* l = static_cast<dimeLine*>(e);
      EXPECT_TRUE(near_any({l->getCoords(0).x, l->getCoords(0).y}));
      EXPECT_TRUE(near_any({l->getCoords(1).x, l->getCoords(1).y}));
    } else if (e->typeId() == dimeBase::dimeArcType) {
      ++arcs;
      auto* a = static_cast<dimeArc*>(e);
      dimeVec3f c;
      a->getCenter(c);
      bool found = false;
      for (const v1::Segment& s : p.boundary().segments()) {
        if (s.has_arc() && Distance(ToVec2(s.arc().center()), {c.x, c.y}) < 1e-4) {
          found = true;
          EXPECT_NEAR(s.arc().radius(), a->getRadius(), 1e-4);
        }
      }
      EXPECT_TRUE(found);
    } else if (e->typeId() == dimeBase::dimeLWPolylineType) {
      ++polylines;
      auto* l = static_cast<dimeLWPolyline*>(e);
      const v1::Polyline& ours = p.islands(0).segments(0).polyline();
      ASSERT_EQ(ours.points_size(), l->getNumVertices() + 1);
      for (int k = 0; k < l->getNumVertices(); ++k) {
        EXPECT_NEAR(ours.points(k).x(), l->getXCoords()[k], 1e-4);
        EXPECT_NEAR(ours.points(k).y(), l->getYCoords()[k], 1e-4);
        EXPECT_NEAR(ours.bulges(k), l->getBulges()[k], 1e-6);
      }
    } else if (e->typeId() == dimeBase::dimeSplineType) {
      ++splines;
      auto* sp = static_cast<dimeSpline*>(e);
      const v1::Nurbs& ours = p.islands(1).segments(0).nurbs();
      EXPECT_EQ(static_cast<int>(ours.degree()), sp->getDegree());
      ASSERT_EQ(ours.knots_size(), sp->getNumKnots());
      for (int k = 0; k < sp->getNumKnots(); ++k)
        EXPECT_NEAR(ours.knots(k), sp->getKnotValue(k), 1e-6);
      ASSERT_EQ(ours.control_points_size(), sp->getNumControlPoints());
      for (int k = 0; k < sp->getNumControlPoints(); ++k) {
        EXPECT_NEAR(ours.control_points(k).x(), sp->getControlPoint(k).x, 1e-4);
        EXPECT_NEAR(ours.control_points(k).y(), sp->getControlPoint(k).y, 1e-4);
      }
    }
  }
  EXPECT_EQ(lines, 4);
  EXPECT_EQ(arcs, 4);
  EXPECT_EQ(polylines, 1);
  EXPECT_EQ(splines, 1);
}
#endif

}  // namespace
}  // namespace pocketing::client
