// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/dxf_input.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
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
using ::testing::Not;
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

// Drawing wraps entities into a DXF with an optional $INSUNITS header and
// an optional BLOCKS section.
std::string Drawing(const Groups& entities, int insunits = -1, const Groups& blocks = Groups()) {
  Groups g;
  if (insunits >= 0)
    g.G(0, "SECTION")
        .G(2, "HEADER")
        .G(9, "$INSUNITS")
        .G(70, std::to_string(insunits))
        .G(0, "ENDSEC");
  std::string text = g.str();
  if (!blocks.str().empty()) text += "0\nSECTION\n2\nBLOCKS\n" + blocks.str() + "0\nENDSEC\n";
  return text + "0\nSECTION\n2\nENTITIES\n" + entities.str() + "0\nENDSEC\n0\nEOF\n";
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
  // Bulging outwards (counter-clockwise): a bulge that crossed the closing
  // diagonal would make the loop cross itself.
  g.G(0, "VERTEX").G(8, "0").G(10, 10.0).G(20, 0.0).G(42, 0.5);
  g.G(0, "VERTEX").G(8, "0").G(10, 10.0).G(20, 10.0);
  g.G(0, "SEQEND").G(8, "0");
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Polyline& p = r->pockets[0].boundary().segments(0).polyline();
  ASSERT_EQ(p.points_size(), 4);
  EXPECT_EQ(ToVec2(p.points(2)), (Vec2{10, 10}));
  ASSERT_EQ(p.bulges_size(), 3);
  EXPECT_EQ(p.bulges(1), 0.5);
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
  g.G(0, "TEXT").G(8, "B").G(1, "note");
  // The block's circle is on layer A: filtered out although the INSERT is
  // on layer B.
  g.G(0, "INSERT").G(8, "B").G(2, "BOLT").G(10, 20.0).G(20, 0.0);
  Groups blocks;
  blocks.G(0, "BLOCK").G(8, "0").G(2, "BOLT").G(70, "0").G(10, 0.0).G(20, 0.0);
  blocks.G(0, "CIRCLE").G(8, "A").G(10, 0.0).G(20, 0.0).G(40, 1.0);
  blocks.G(0, "ENDBLK");
  DrawingOptions options;
  options.layers = {"B"};
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks), options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 2);
  ASSERT_EQ(r->warnings.size(), 2u);
  EXPECT_THAT(r->warnings[0], HasSubstr("1 TEXT"));
  EXPECT_THAT(r->warnings[1], HasSubstr("1 paper-space"));
  // Without the filter: the circles on A and B and the block's at (20, 0).
  r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets.size(), 3u);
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

  // Binary DXF is read (see BinaryDxfReadsLikeAscii); a damaged sentinel is
  // refused.
  r = Parse(std::string("AutoCAD Binary DXF\n\x1a\0", 21));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("binary DXF with a damaged sentinel"));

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

// ---- Blocks (INSERT, MINSERT) ----

// Block appends "0 BLOCK" ... to g; EndBlock closes it.
Groups& Block(Groups& g, const std::string& name, Vec2 base = {0, 0}) {
  return g.G(0, "BLOCK").G(8, "0").G(2, name).G(70, "0").G(10, base.x).G(20, base.y).G(30, 0.0);
}
Groups& EndBlock(Groups& g) { return g.G(0, "ENDBLK").G(8, "0"); }

// InsertOptions are an INSERT's optional groups.
struct InsertOptions {
  Vec2 scale{1, 1};
  double rotation = 0;
  std::string layer = "0";
  std::string handle;
  int columns = 0, rows = 0;  // 0: not written
  double column_spacing = 0, row_spacing = 0;

  InsertOptions& Scale(Vec2 s) { return scale = s, *this; }
  InsertOptions& Rotation(double r) { return rotation = r, *this; }
  InsertOptions& Layer(const std::string& l) { return layer = l, *this; }
  InsertOptions& Handle(const std::string& h) { return handle = h, *this; }
  InsertOptions& Grid(int c, int r, double dc, double dr) {
    columns = c, rows = r, column_spacing = dc, row_spacing = dr;
    return *this;
  }
};

Groups& Insert(Groups& g, const std::string& block, Vec2 at,
               const InsertOptions& o = InsertOptions()) {
  g.G(0, "INSERT");
  if (!o.handle.empty()) g.G(5, o.handle);
  g.G(8, o.layer).G(2, block).G(10, at.x).G(20, at.y).G(30, 0.0);
  if (o.scale.x != 1) g.G(41, o.scale.x);
  if (o.scale.y != 1) g.G(42, o.scale.y);
  if (o.rotation != 0) g.G(50, o.rotation);
  if (o.columns > 0) g.G(70, std::to_string(o.columns)).G(44, o.column_spacing);
  if (o.rows > 0) g.G(71, std::to_string(o.rows)).G(45, o.row_spacing);
  return g;
}

// Plate appends the rectangle (0, 0)..(w, h) as four LINEs.
Groups& Plate(Groups& g, double w = 100, double h = 60) {
  return g.Line({0, 0}, {w, 0}).Line({w, 0}, {w, h}).Line({w, h}, {0, h}).Line({0, h}, {0, 0});
}

// Extent is a loop's bounding box as centre and half sizes: for a circle its
// centre and (radius, radius), for an ellipse with axes along x and y its
// centre and semi-axes.
struct Extent {
  Vec2 centre;
  Vec2 half;
};

std::vector<Extent> IslandExtents(const ImportedDrawing& d, size_t pocket = 0) {
  std::vector<Extent> out;
  if (pocket >= d.pockets.size()) return out;
  for (const v1::Loop& loop : d.pockets[pocket].islands()) {
    const Box b = internal::PolygonBox(internal::FlattenLoop(loop, 1e-7));
    out.push_back({(b.min + b.max) / 2.0, (b.max - b.min) / 2.0});
  }
  return out;
}

// CountNear counts the extents within 1e-5 of centre c and half sizes h.
int CountNear(const std::vector<Extent>& extents, Vec2 c, Vec2 h) {
  int n = 0;
  for (const Extent& e : extents) n += Distance(e.centre, c) < 1e-5 && Distance(e.half, h) < 1e-5;
  return n;
}

// SourceOfIsland returns the source of the first segment of island i.
std::string SourceOfIsland(const ImportedDrawing& d, int i) {
  return d.segment_sources.at(0).at(1 + i).at(0);
}

TEST(DxfInputTest, InsertedCircleIsAnIslandAtTheInsertionPoint) {
  Groups blocks;
  Block(blocks, "HOLE").G(0, "CIRCLE").G(5, "2A").G(8, "0").G(10, 0.0).G(20, 0.0).G(40, 3.0);
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "HOLE", {20, 30}, InsertOptions().Layer("HOLES").Handle("3F"));
  const std::string text = Drawing(g, -1, blocks);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  ASSERT_EQ(r->pockets[0].islands_size(), 1);
  const v1::Segment& s = r->pockets[0].islands(0).segments(0);
  ASSERT_TRUE(s.has_arc());
  EXPECT_EQ(ToVec2(s.arc().center()), (Vec2{20, 30}));
  EXPECT_EQ(s.arc().radius(), 3);
  EXPECT_EQ(SourceOfIsland(*r, 0),
            absl::StrFormat("CIRCLE at line %d (handle 2A, layer 0) of block \"HOLE\", placed by "
                            "INSERT at line %d (handle 3F, layer HOLES)",
                            LineOf(text, "CIRCLE"), LineOf(text, "INSERT")));
  // The INSERT is expanded, not listed as ignored.
  for (const std::string& w : r->warnings) EXPECT_THAT(w, Not(HasSubstr("INSERT")));
}

TEST(DxfInputTest, InsertAppliesBasePointScaleAndRotation) {
  // Circle at (5, 0) radius 1 in a block with base point (1, 0); inserted
  // at (50, 30), scale 2, rotation 90: centre (50, 30) + R90 (2 (4, 0)) =
  // (50, 38), radius 2 (exact: a quarter turn is exact).
  Groups blocks;
  Block(blocks, "H", {1, 0}).Circle({5, 0}, 1);
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "H", {50, 30}, InsertOptions().Scale(Vec2{2, 2}).Rotation(90));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets[0].islands_size(), 1);
  const v1::Arc& a = r->pockets[0].islands(0).segments(0).arc();
  EXPECT_EQ(ToVec2(a.center()), (Vec2{50, 38}));
  EXPECT_EQ(a.radius(), 2);
  // Rotation 30 degrees: centre (50, 30) + 2·4·(cos 30, sin 30).
  Groups g30;
  Plate(g30);
  Insert(g30, "H", {50, 30}, InsertOptions().Scale(Vec2{2, 2}).Rotation(30));
  r = Parse(Drawing(g30, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Arc& a30 = r->pockets[0].islands(0).segments(0).arc();
  EXPECT_VEC_NEAR(ToVec2(a30.center()), (Vec2{50 + 8 * std::cos(kPi / 6), 30 + 4}), 1e-12);
  EXPECT_NEAR(a30.radius(), 2, 1e-15);
}

// QuarterDisk is a block "Q": the quarter disk of radius 5 in the first
// quadrant (ARC 0..90 and two LINEs), which no axis mirror maps to itself.
Groups QuarterDisk() {
  Groups blocks;
  Block(blocks, "Q").Arc({0, 0}, 5, 0, 90).Line({0, 5}, {0, 0}).Line({0, 0}, {5, 0});
  EndBlock(blocks);
  return blocks;
}

TEST(DxfInputTest, NegativeScaleMirrorsTheBlock) {
  const Groups blocks = QuarterDisk();
  Groups g;
  Plate(g);
  Insert(g, "Q", {50, 30}, InsertOptions().Scale(Vec2{-1, 1}));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<Extent> e = IslandExtents(*r);
  ASSERT_EQ(e.size(), 1u);
  // Mirrored into the second quadrant of (50, 30): x 45..50, y 30..35.
  EXPECT_EQ(CountNear(e, {47.5, 32.5}, {2.5, 2.5}), 1);
  // The arc stays a circular arc of radius 5 about the corner.
  bool found = false;
  for (const v1::Segment& s : r->pockets[0].islands(0).segments()) {
    if (!s.has_arc()) continue;
    found = true;
    EXPECT_VEC_NEAR(ToVec2(s.arc().center()), (Vec2{50, 30}), 1e-12);
    for (Vec2 p : SamplePoints(s, 20)) EXPECT_LE(p.x, 50 + 1e-12);
  }
  EXPECT_TRUE(found);
  // An INSERT with extrusion (0, 0, -1) mirrors x as well.
  Groups ocs;
  Plate(ocs);
  Insert(ocs, "Q", {-50, 30}).G(210, 0.0).G(220, 0.0).G(230, -1.0);
  r = Parse(Drawing(ocs, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  e = IslandExtents(*r);
  EXPECT_EQ(CountNear(e, {47.5, 32.5}, {2.5, 2.5}), 1);
}

TEST(DxfInputTest, NonUniformScaleMakesCirclesExactEllipses) {
  Groups blocks;
  Block(blocks, "H").Circle({0, 0}, 1);
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "H", {50, 30}, InsertOptions().Scale(Vec2{3, 2}));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets[0].islands_size(), 1);
  int samples = 0;
  for (const v1::Segment& s : r->pockets[0].islands(0).segments()) {
    EXPECT_TRUE(s.has_nurbs());
    for (Vec2 p : SamplePoints(s, 50)) {
      const double x = (p.x - 50) / 3, y = (p.y - 30) / 2;
      EXPECT_NEAR(x * x + y * y, 1.0, 1e-13);
      ++samples;
    }
  }
  EXPECT_GT(samples, 0);
  EXPECT_EQ(CountNear(IslandExtents(*r), {50, 30}, {3, 2}), 1);
}

TEST(DxfInputTest, MinsertGridPlacesOneCopyPerCell) {
  Groups blocks;
  Block(blocks, "H").Circle({0, 0}, 1);
  EndBlock(blocks);
  // 3 columns x 2 rows, spacing 10 and 15, from (20, 10).
  Groups g;
  Plate(g);
  Insert(g, "H", {20, 10}, InsertOptions().Grid(3, 2, 10, 15));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<Extent> e = IslandExtents(*r);
  ASSERT_EQ(e.size(), 6u);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) EXPECT_EQ(CountNear(e, {20.0 + 10 * i, 10.0 + 15 * j}, {1, 1}), 1);
  }
  // Rotated 90 degrees and scaled 2: the grid turns with the block but its
  // spacing is not scaled; centres (50 - 15 j, 10 + 10 i), radius 2.
  Groups rg;
  Plate(rg);
  Insert(rg, "H", {50, 10}, InsertOptions().Scale(Vec2{2, 2}).Rotation(90).Grid(3, 2, 10, 15));
  r = Parse(Drawing(rg, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  e = IslandExtents(*r);
  ASSERT_EQ(e.size(), 6u);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) EXPECT_EQ(CountNear(e, {50.0 - 15 * j, 10.0 + 10 * i}, {2, 2}), 1);
  }
  EXPECT_THAT(SourceOfIsland(*r, 0), HasSubstr("[column "));
  // A zero spacing would stack copies: one is placed.
  Groups zero;
  Plate(zero);
  Insert(zero, "H", {20, 10}, InsertOptions().Grid(4, 1, 0, 0));
  r = Parse(Drawing(zero, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].islands_size(), 1);
}

TEST(DxfInputTest, NestedBlocksCompose) {
  // ROW: three HOLEs 10 apart; placed twice, the second rotated 180.
  Groups blocks;
  Block(blocks, "HOLE").Circle({0, 0}, 1.5);
  EndBlock(blocks);
  Block(blocks, "ROW");
  for (int i = 0; i < 3; ++i) {
    Insert(blocks, "hole", {10.0 * i, 0},
           InsertOptions().Handle(absl::StrCat("A", i)));  // any case
  }
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "ROW", {20, 15}, InsertOptions().Handle("B1"));
  Insert(g, "ROW", {80, 45}, InsertOptions().Rotation(180).Handle("B2"));
  const std::string text = Drawing(g, -1, blocks);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<Extent> e = IslandExtents(*r);
  ASSERT_EQ(e.size(), 6u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(CountNear(e, {20.0 + 10 * i, 15}, {1.5, 1.5}), 1);
    EXPECT_EQ(CountNear(e, {80.0 - 10 * i, 45}, {1.5, 1.5}), 1);
  }
  bool chain = false;
  for (int i = 0; i < 6; ++i) {
    chain = chain ||
            absl::StrContains(SourceOfIsland(*r, i), "of block \"HOLE\", placed by INSERT at line");
    if (absl::StrContains(SourceOfIsland(*r, i), "handle B2")) {
      EXPECT_THAT(SourceOfIsland(*r, i),
                  ::testing::MatchesRegex("CIRCLE at line [0-9]+ \\(layer 0\\) of block "
                                          "\"HOLE\", placed by INSERT at line [0-9]+ \\(handle "
                                          "A[0-2], layer 0\\) of block \"ROW\", placed by "
                                          "INSERT at line [0-9]+ \\(handle B2, layer 0\\)"));
    }
  }
  EXPECT_TRUE(chain);
}

TEST(DxfInputTest, LayerZeroInBlocksTakesTheInsertsLayer) {
  Groups blocks;
  Block(blocks, "H");
  blocks.G(0, "CIRCLE").G(8, "0").G(10, -10.0).G(20, 0.0).G(40, 1.0);
  blocks.G(0, "CIRCLE").G(8, "OTHER").G(10, 10.0).G(20, 0.0).G(40, 1.0);
  EndBlock(blocks);
  Groups g;
  g.G(0, "LWPOLYLINE").G(8, "HOLES").G(90, "4").G(70, "1");
  g.G(10, 0.0).G(20, 0.0).G(10, 100.0).G(20, 0.0).G(10, 100.0).G(20, 60.0).G(10, 0.0).G(20, 60.0);
  Insert(g, "H", {50, 30}, InsertOptions().Layer("HOLES"));
  DrawingOptions options;
  options.layers = {"HOLES"};
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks), options);
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<Extent> e = IslandExtents(*r);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(CountNear(e, {40, 30}, {1, 1}), 1);
  options.layers = {"HOLES", "OTHER"};
  r = Parse(Drawing(g, -1, blocks), options);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].islands_size(), 2);
}

TEST(DxfInputTest, RecursiveBlockIsRefusedNamingTheChain) {
  Groups blocks;
  Block(blocks, "A").Circle({0, 0}, 1);
  Insert(blocks, "B", {5, 0}, InsertOptions().Handle("AB"));
  EndBlock(blocks);
  Block(blocks, "B");
  Insert(blocks, "A", {5, 0}, InsertOptions().Handle("BA"));
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "A", {10, 10}, InsertOptions().Handle("TOP"));
  const std::string text = Drawing(g, -1, blocks);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_FALSE(r.ok());
  const std::string m = Message(r);
  EXPECT_THAT(m, HasSubstr("contains itself"));
  EXPECT_THAT(m, HasSubstr("block chain \"A\" -> \"B\" -> \"A\""));
  EXPECT_THAT(m, HasSubstr("(handle BA, layer 0) of block \"B\", placed by INSERT"));
  EXPECT_THAT(m,
              HasSubstr(absl::StrFormat("INSERT at line %d (handle TOP", LineOf(text, "TOP") - 2)));

  // A chain of 40 distinct blocks is refused at depth 32.
  Groups deep;
  for (int i = 0; i < 40; ++i) {
    Block(deep, absl::StrCat("L", i)).Circle({0, 0}, 0.5);
    if (i + 1 < 40) Insert(deep, absl::StrCat("L", i + 1), {1, 0});
    EndBlock(deep);
  }
  Groups top;
  Plate(top);
  Insert(top, "L0", {1, 1});
  r = Parse(Drawing(top, -1, deep));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("nested deeper than 32 blocks"));
}

TEST(DxfInputTest, InsertOfAMissingBlockIsAnError) {
  Groups blocks;
  Block(blocks, "HOLE").Circle({0, 0}, 1);
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "BOLT", {10, 10}, InsertOptions().Handle("7C"));
  const std::string text = Drawing(g, -1, blocks);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r),
              HasSubstr(absl::StrFormat("INSERT at line %d (handle 7C, layer 0) places block "
                                        "\"BOLT\", which the BLOCKS section does not define",
                                        LineOf(text, "INSERT"))));
}

TEST(DxfInputTest, ExpansionIsBounded) {
  // A 1000 x 1000 grid of a block holding only TEXT: 10^6 placements.
  Groups blocks;
  Block(blocks, "T").G(0, "TEXT").G(8, "0").G(1, "x");
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "T", {1, 1}, InsertOptions().Grid(1000, 1000, 1, 1));
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("refusing to expand it"));
}

TEST(DxfInputTest, AttributesOfInsertsAreSkipped) {
  Groups blocks;
  Block(blocks, "H").Circle({0, 0}, 1);
  blocks.G(0, "ATTDEF").G(8, "0").G(10, 0.0).G(20, 0.0).G(40, 1.0).G(1, "").G(2, "TAG");
  EndBlock(blocks);
  Groups g;
  Plate(g);
  Insert(g, "H", {20, 20}).G(66, "1");
  g.G(0, "ATTRIB").G(8, "0").G(10, 20.0).G(20, 20.0).G(40, 1.0).G(1, "M3").G(2, "TAG");
  g.G(0, "SEQEND").G(8, "0");
  g.Circle({60, 30}, 2);
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g, -1, blocks));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].islands_size(), 2);
  EXPECT_TRUE(r->warnings.empty()) << r->warnings[0];
}

// ---- Damaged and variant files ----

TEST(DxfInputTest, StrayEndsecInsideHeaderIsTolerated) {
  // As dxflib-based CAD programs write part library files: an ENDSEC after
  // $HANDSEED, then more header variables ($INSUNITS among them).
  const std::string text =
      "999\ndxflib 2.2.0.0\n  0\nSECTION\n  2\nHEADER\n  9\n$ACADVER\n  1\nAC1015\n"
      "  9\n$HANDSEED\n  5\nFFFF\n  0\nENDSEC\n  9\n$DIMASZ\n 40\n2.5\n  9\n$INSUNITS\n 70\n1\n"
      "  0\nENDSEC\n  0\nSECTION\n  2\nENTITIES\n  0\nCIRCLE\n  8\n0\n 10\n1\n 20\n1\n 40\n0.5\n"
      "  0\nENDSEC\n  0\nEOF\n";
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->scale, 25.4);  // the $INSUNITS after the stray ENDSEC is read
  EXPECT_NEAR(r->pockets[0].boundary().segments(0).arc().radius(), 12.7, 1e-12);
  ASSERT_FALSE(r->warnings.empty());
  EXPECT_THAT(r->warnings[0], HasSubstr("line 17: groups after the HEADER section's ENDSEC"));
  // Stray groups after any other section are still an error.
  const std::string bad =
      "0\nSECTION\n2\nENTITIES\n0\nCIRCLE\n10\n0\n20\n0\n40\n1\n0\nENDSEC\n"
      "9\n$X\n0\nEOF\n";
  r = Parse(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("line 15: expected \"0 SECTION\" or \"0 EOF\""));
}

TEST(DxfInputTest, MissingOptionalSectionsAndEofAreTolerated) {
  // Only ENTITIES, no EOF.
  absl::StatusOr<ImportedDrawing> r =
      Parse("0\nSECTION\n2\nENTITIES\n0\nCIRCLE\n8\n0\n10\n0\n20\n0\n40\n2\n0\nENDSEC\n");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 2);
  EXPECT_TRUE(r->warnings.empty());
}

TEST(DxfInputTest, EllipseWithRatioAboveOneSwapsItsAxes) {
  // "Major" axis (0, 2), ratio 2.5: the minor vector 2.5 (N x major) =
  // (-5, 0) is the longer one: semi-axes 5 along x and 2 along y.
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(Ellipse({0, 0}, {0, 2}, 2.5, 0, 2 * kPi)));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& s = r->pockets[0].boundary().segments(0);
  for (Vec2 p : SamplePoints(s, 100)) EXPECT_NEAR(p.x * p.x / 25 + p.y * p.y / 4, 1.0, 1e-13);
  const Box b = internal::PolygonBox(internal::FlattenLoop(r->pockets[0].boundary(), 1e-7));
  EXPECT_NEAR(b.max.x, 5, 1e-6);
  EXPECT_NEAR(b.max.y, 2, 1e-6);
}

TEST(DxfInputTest, CrlfLoneCrAndBlanksReadTheSame) {
  Groups g;
  Plate(g);
  g.Circle({30, 20}, 4);
  const std::string lf = Drawing(g);
  std::string crlf, cr, padded;
  std::istringstream in(lf);
  for (std::string line; std::getline(in, line);) {
    crlf += line + "\r\n";
    cr += line + "\r";
    padded += "  " + line + " \t\r\n";
  }
  absl::StatusOr<ImportedDrawing> base = Parse(lf);
  ASSERT_TRUE(base.ok()) << base.status();
  for (const std::string& text : {crlf, cr, padded}) {
    absl::StatusOr<ImportedDrawing> r = Parse(text);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->pockets.size(), 1u);
    EXPECT_EQ(r->pockets[0].SerializeAsString(), base->pockets[0].SerializeAsString());
  }
}

TEST(DxfInputTest, CodePageNamesAreDecodedAndNeverBreakMessages) {
  // Layer "L\xF6cher" in ANSI_1252 is "Löcher"; --layers in UTF-8 matches it.
  Groups g;
  g.G(0, "CIRCLE")
      .G(5, "1F")
      .G(8,
         "L\xF6"
         "cher")
      .G(10, 0.0)
      .G(20, 0.0)
      .G(40, 2.0);
  g.G(0, "CIRCLE").G(8, "other").G(10, 10.0).G(20, 0.0).G(40, 1.0);
  const std::string text =
      "0\nSECTION\n2\nHEADER\n9\n$ACADVER\n1\nAC1015\n9\n$DWGCODEPAGE\n3\n"
      "ANSI_1252\n0\nENDSEC\n" +
      Drawing(g);
  DrawingOptions options;
  options.layers = {
      "L\xC3\xB6"
      "cher"};
  absl::StatusOr<ImportedDrawing> r = Parse(text, options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].boundary().segments(0).arc().radius(), 2);
  EXPECT_THAT(r->segment_sources[0][0][0], HasSubstr("layer L\xC3\xB6"
                                                     "cher)"));
  // A byte no code page defines, in a block name, is shown escaped.
  Groups blocks;
  Block(blocks, "B\x81").G(0, "TEXT").G(8, "0").G(1, "x");
  EndBlock(blocks);
  Groups i;
  Insert(i, "B\x81", {0, 0});
  r = Parse(Drawing(i, -1, blocks));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("1 INSERT placements of 1 blocks expanded"));
  EXPECT_THAT(Message(r), HasSubstr("1 TEXT ignored"));
  r = Parse(Drawing(i));  // no BLOCKS: the message names the block escaped
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("block \"B\\x81\""));
}

// ---- Degenerate curves and messages ----

TEST(DxfInputTest, ZeroRadiusArcIsSkippedWithAWarningOrRefusedWhenStrict) {
  Groups g;
  Plate(g);
  g.G(0, "ARC").G(5, "2B").G(8, "MARKS").G(10, 1.0).G(20, 2.0).G(40, 0.0).G(50, 0.0).G(51, 90.0);
  const std::string text = Drawing(g, 1);  // inches, converted to mm
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].islands_size(), 0);
  const std::string expected = absl::StrFormat(
      "ARC at line %d (handle 2B, layer MARKS): radius 0 at (25.4, 50.8) mm", LineOf(text, "ARC"));
  bool warned = false;
  for (const std::string& w : r->warnings) warned = warned || absl::StrContains(w, expected);
  EXPECT_TRUE(warned) << absl::StrJoin(r->warnings, "\n");
  DrawingOptions strict;
  strict.strict = true;
  r = Parse(text, strict);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr(expected));
  EXPECT_THAT(Message(r), HasSubstr("strict"));
  // A zero-length LINE too, in the block that placed it.
  Groups blocks;
  Block(blocks, "Z").Line({1, 1}, {1, 1});
  EndBlock(blocks);
  Groups z;
  Plate(z);
  Insert(z, "Z", {10, 20}, InsertOptions().Handle("9"));
  r = Parse(Drawing(z, -1, blocks), strict);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("of block \"Z\", placed by INSERT"));
  EXPECT_THAT(Message(r), HasSubstr("zero length at (11, 21) mm"));
  // An INSERT with scale 0 flattens its block: skipped with a warning.
  Groups blocks2;
  Block(blocks2, "H").Circle({0, 0}, 1);
  EndBlock(blocks2);
  Groups flat;
  Plate(flat);
  Insert(flat, "H", {10, 20}, InsertOptions().Scale(Vec2{0, 1}));
  r = Parse(Drawing(flat, -1, blocks2));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pockets[0].islands_size(), 0);
  ASSERT_FALSE(r->warnings.empty());
  EXPECT_THAT(r->warnings.back(), HasSubstr("flattens block \"H\"; placed at (10, 20) mm"));
}

TEST(DxfInputTest, ErrorsSummariseWhatWasSkipped) {
  Groups g;
  g.Line({0, 0}, {10, 0});
  g.G(0, "TEXT").G(8, "0").G(1, "a").G(0, "TEXT").G(8, "0").G(1, "b");
  g.G(0, "HATCH").G(8, "0");
  absl::StatusOr<ImportedDrawing> r = Parse(Drawing(g));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no closed loop"));
  EXPECT_THAT(Message(r), HasSubstr("1 HATCH, 2 TEXT ignored"));
  // Layer filter: the summary says which layers were left out.
  Groups c;
  c.G(0, "CIRCLE").G(8, "DIMS").G(10, 0.0).G(20, 0.0).G(40, 1.0);
  DrawingOptions options;
  options.layers = {"CUT"};
  r = Parse(Drawing(c), options);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no curves"));
  EXPECT_THAT(Message(r), HasSubstr("1 entities on other layers (DIMS)"));
}

// ---- Files written by another program (ezdxf; see data/dxf/make_fixtures.py) ----

std::string FixturePath(const std::string& name) {
  return std::string(POCKETING_SOURCE_DIR) + "/tests/client/data/dxf/" + name;
}

// ExpectPlateBlocks checks the islands make_fixtures.py placed.
void ExpectPlateBlocks(const ImportedDrawing& d, bool all_layers) {
  ASSERT_EQ(d.pockets.size(), 1u);
  const std::vector<Extent> e = IslandExtents(d);
  ASSERT_EQ(e.size(), all_layers ? 15u : 13u);
  EXPECT_EQ(CountNear(e, {20, 20}, {3, 3}), 1);
  EXPECT_EQ(CountNear(e, {140, 20}, {4.5, 4.5}), 1);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 2; ++j)
      EXPECT_EQ(CountNear(e, {40.0 + 15 * i, 60.0 + 12 * j}, {1.5, 1.5}), 1);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(CountNear(e, {130, 45.0 + 10 * i}, {3, 3}), 1);
  if (all_layers) {
    EXPECT_EQ(CountNear(e, {77.5, 27.5}, {2.5, 2.5}), 1);  // the mirrored quarter disk
    EXPECT_EQ(CountNear(e, {30, 85}, {6, 3}), 1);          // the stretched circle
  }
}

TEST(DxfInputTest, EzdxfPlateWithBlockPlacedHoles) {
  absl::StatusOr<ImportedDrawing> r = ReadDxfFile(FixturePath("plate_blocks.dxf"), {});
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectPlateBlocks(*r, true);
  EXPECT_TRUE(r->warnings.empty()) << absl::StrJoin(r->warnings, "\n");
  // HOLE's circle is on layer 0: it takes the INSERTs' layer HOLES; the
  // quarter disk and the stretched circle are inserted on layer 0.
  DrawingOptions options;
  options.layers = {"PLATE", "HOLES"};
  r = ReadDxfFile(FixturePath("plate_blocks.dxf"), options);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectPlateBlocks(*r, false);
}

TEST(DxfInputTest, BinaryDxfReadsLikeAscii) {
  absl::StatusOr<ImportedDrawing> bin = ReadDxfFile(FixturePath("plate_blocks_binary.dxf"), {});
  ASSERT_TRUE(bin.ok()) << bin.status();
  ExpectPlateBlocks(*bin, true);
  absl::StatusOr<ImportedDrawing> ascii = ReadDxfFile(FixturePath("plate_blocks.dxf"), {});
  ASSERT_TRUE(ascii.ok()) << ascii.status();
  ASSERT_EQ(bin->pockets.size(), ascii->pockets.size());
  EXPECT_EQ(bin->pockets[0].SerializeAsString(), ascii->pockets[0].SerializeAsString());
  EXPECT_THAT(bin->segment_sources[0][1][0], HasSubstr(" at byte "));
  // Truncated inside a group: an error naming the byte offset.
  absl::StatusOr<std::string> data = ReadFileToString(FixturePath("plate_blocks_binary.dxf"));
  ASSERT_TRUE(data.ok());
  absl::StatusOr<ImportedDrawing> cut = Parse(data->substr(0, data->size() / 2 + 3));
  ASSERT_FALSE(cut.ok());
  EXPECT_THAT(Message(cut), HasSubstr("byte "));
  // Any prefix or damaged byte gives a result or INVALID_ARGUMENT, never a
  // crash (the sanitizer builds check the reads stay in bounds).
  for (size_t n = 22; n < data->size(); n += 499) {
    const absl::StatusOr<ImportedDrawing> p = Parse(data->substr(0, n));
    EXPECT_TRUE(p.ok() || p.status().code() == absl::StatusCode::kInvalidArgument) << n;
  }
  for (size_t k = 0; k < 100; ++k) {
    std::string damaged = *data;
    damaged[22 + (k * 7919) % (damaged.size() - 22)] = static_cast<char>(0xFF - k);
    const absl::StatusOr<ImportedDrawing> p = Parse(damaged);
    EXPECT_TRUE(p.ok() || p.status().code() == absl::StatusCode::kInvalidArgument) << k;
  }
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

TEST(DxfInputTest, StrayCentreLineIsSkippedOrRefusedByStrictNamingIt) {
  // A square of four LINEs with a centre line across it: the square is the
  // pocket and the centre line a stray (warned); --strict refuses it by name,
  // without calling the drawing loop-less (the square does close).
  Groups g;
  g.Line({0, 0}, {10, 0}).Line({10, 0}, {10, 10}).Line({10, 10}, {0, 10}).Line({0, 10}, {0, 0});
  g.Line({-2, 5}, {12, 5});
  const std::string text = Drawing(g);
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].boundary().segments_size(), 4);
  EXPECT_TRUE(r->pockets[0].islands().empty());
  bool warned = false;
  for (const std::string& w : r->warnings) {
    warned = warned || (w.find("LINE at line") != std::string::npos &&
                        w.find("(-2, 5)") != std::string::npos);
  }
  EXPECT_TRUE(warned) << absl::StrJoin(r->warnings, "\n");
  DrawingOptions strict;
  strict.strict = true;
  r = Parse(text, strict);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("LINE at line"));
  EXPECT_THAT(Message(r), HasSubstr("(-2, 5)"));
  EXPECT_THAT(Message(r), Not(HasSubstr("no closed loop")));
}

}  // namespace
}  // namespace pocketing::client
