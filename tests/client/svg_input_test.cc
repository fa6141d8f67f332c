// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/svg_input.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "client/internal/curves.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using internal::EndPoint;
using internal::StartPoint;
using internal::ToVec2;
using ::testing::ElementsAre;
using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::SamplePoints;
constexpr double kPi = std::numbers::pi;

// kMm100 makes one user unit one millimetre on a 100 x 100 mm page: a user
// point (x, y) is (x, 100 - y) in the result.
constexpr const char* kMm100 = R"(width="100mm" height="100mm" viewBox="0 0 100 100")";

std::string Svg(const std::string& body, const std::string& root = kMm100) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" " + root + ">\n" + body + "\n</svg>\n";
}

absl::StatusOr<ImportedDrawing> Parse(const std::string& text) {
  return ParseSvg(text, DrawingOptions{}, "test.svg");
}

// Boundary parses and returns the only pocket's boundary.
v1::Loop Boundary(const std::string& text) {
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok() || r->pockets.empty()) return {};
  EXPECT_EQ(r->pockets.size(), 1u);
  return r->pockets[0].boundary();
}

// OnlyPiece reads the drawing's pieces (before they are resolved into
// pockets) and returns the only one as a loop: for paths whose outline
// touches itself, which the region resolution splits into several pockets.
v1::Loop OnlyPiece(const std::string& text) {
  absl::StatusOr<internal::SvgPieces> r = internal::ReadSvgPieces(text, {}, "test.svg");
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return {};
  EXPECT_EQ(r->pieces.size(), 1u);
  v1::Loop loop;
  if (r->pieces.empty()) return loop;
  for (const v1::Segment& s : r->pieces[0].segments) *loop.add_segments() = s;
  return loop;
}

std::string Message(const absl::StatusOr<ImportedDrawing>& r) {
  return std::string(r.status().message());
}

// Cad maps a user point of the kMm100 page to the result's coordinates.
Vec2 Cad(double x, double y) { return {x, 100 - y}; }

void ExpectSameLoops(const v1::Loop& a, const v1::Loop& b, double tol) {
  ASSERT_EQ(a.segments_size(), b.segments_size());
  for (int i = 0; i < a.segments_size(); ++i) {
    ASSERT_EQ(a.segments(i).curve_case(), b.segments(i).curve_case()) << i;
    const std::vector<Vec2> pa = SamplePoints(a.segments(i), 8),
                            pb = SamplePoints(b.segments(i), 8);
    for (size_t k = 0; k < pa.size(); ++k) EXPECT_VEC_NEAR(pa[k], pb[k], tol);
  }
}

TEST(SvgPathTest, LinesAbsoluteRelativeAndOrthogonalAgree) {
  const v1::Loop l = Boundary(Svg(R"(<path d="M10 10 L30 10 L30 40 Z"/>)"));
  ASSERT_EQ(l.segments_size(), 3);
  EXPECT_EQ(ToVec2(l.segments(0).line().start()), Cad(10, 10));
  EXPECT_EQ(ToVec2(l.segments(0).line().end()), Cad(30, 10));
  EXPECT_EQ(ToVec2(l.segments(1).line().end()), Cad(30, 40));
  EXPECT_EQ(ToVec2(l.segments(2).line().end()), Cad(10, 10));  // Z closes
  for (const char* d :
       {"m10 10 l20 0 l0 30 z", "M10 10 H30 V40 Z", "m10,10 h20 v30 z", "M10 10 30 10 30 40z"}) {
    SCOPED_TRACE(d);
    ExpectSameLoops(Boundary(Svg(std::string("<path d=\"") + d + "\"/>")), l, 0.0);
  }
}

TEST(SvgPathTest, CubicAndSmoothCubicReflectTheControlPoint) {
  // The outline passes through (20, 20) on its closing line (a figure 8):
  // read as a piece, not as a pocket.
  const v1::Loop l = OnlyPiece(Svg(R"(<path d="M0 0 C10 0 20 10 20 20 S30 40 40 40 Z"/>)"));
  ASSERT_EQ(l.segments_size(), 3);
  const v1::CubicBezier& c = l.segments(1).cubic();
  EXPECT_EQ(ToVec2(c.p0()), Cad(20, 20));
  EXPECT_EQ(ToVec2(c.p1()), Cad(20, 30));  // (20,10) reflected about (20,20)
  EXPECT_EQ(ToVec2(c.p2()), Cad(30, 40));
  EXPECT_EQ(ToVec2(c.p3()), Cad(40, 40));
  ExpectSameLoops(OnlyPiece(Svg(R"(<path d="m0 0 c10 0 20 10 20 20 s10 20 20 20 z"/>)")), l, 0.0);
  // S after a line: the first control point is the current point.
  const v1::Loop s = OnlyPiece(Svg(R"(<path d="M0 0 L10 0 S20 10 30 0 Z"/>)"));
  EXPECT_EQ(ToVec2(s.segments(1).cubic().p1()), Cad(10, 0));
}

TEST(SvgPathTest, QuadraticsBecomeTheSameCurveAsCubics) {
  // The outline touches its closing line at (20, 0): read as a piece.
  const v1::Loop l = OnlyPiece(Svg(R"(<path d="M0 0 Q10 20 20 0 T40 0 Z"/>)"));
  ASSERT_EQ(l.segments_size(), 3);
  const v1::CubicBezier& q1 = l.segments(0).cubic();
  EXPECT_VEC_NEAR(ToVec2(q1.p1()), Cad(20.0 / 3, 40.0 / 3), 1e-13);
  EXPECT_VEC_NEAR(ToVec2(q1.p2()), Cad(40.0 / 3, 40.0 / 3), 1e-13);
  // The quadratic's own points: B(t) = (1-t)²P0 + 2t(1-t)Q + t²P2.
  const std::vector<Vec2> pts = SamplePoints(l.segments(0), 10);
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0;
    const Vec2 quad = 2 * t * (1 - t) * Vec2{10, 20} + t * t * Vec2{20, 0};
    EXPECT_VEC_NEAR(pts[i], Cad(quad.x, quad.y), 1e-13);
  }
  // T reflects (10,20) about (20,0) to (30,-20).
  const v1::CubicBezier& q2 = l.segments(1).cubic();
  EXPECT_VEC_NEAR(ToVec2(q2.p1()), Cad(20 + 20.0 / 3, -40.0 / 3), 1e-13);
  EXPECT_VEC_NEAR(ToVec2(q2.p2()), Cad(40 - 20.0 / 3, -40.0 / 3), 1e-13);
  ExpectSameLoops(OnlyPiece(Svg(R"(<path d="m0 0 q10 20 20 0 t20 0 z"/>)")), l, 1e-13);
}

TEST(SvgPathTest, CircularArcIsAnArcInTheFlippedFrame) {
  // sweep-flag 1 turns in SVG's positive direction (clockwise on screen, y
  // down): from (10,50) to (90,50) over the top of the screen.
  const v1::Loop l = Boundary(Svg(R"(<path d="M10 50 A40 40 0 0 1 90 50 Z"/>)"));
  ASSERT_EQ(l.segments_size(), 2);
  ASSERT_TRUE(l.segments(0).has_arc());
  const v1::Arc& a = l.segments(0).arc();
  EXPECT_VEC_NEAR(ToVec2(a.center()), Cad(50, 50), 1e-12);
  EXPECT_NEAR(a.radius(), 40, 1e-12);
  EXPECT_NEAR(a.sweep_angle(), -kPi, 1e-12);  // clockwise with y up
  EXPECT_VEC_NEAR(SamplePoints(l.segments(0), 2)[1], Cad(50, 10), 1e-12);
  ExpectSameLoops(Boundary(Svg(R"(<path d="m10 50 a40 40 0 0 1 80 0 z"/>)")), l, 1e-12);
}

TEST(SvgPathTest, ArcFlagsPickTheCenterAndTheSense) {
  // r = 50 from (20,50) to (80,50): centers at (50, 50 ± 40), small arcs of
  // 2·asin(30/50) and large ones of 2pi minus that.
  const double small = 2 * std::asin(0.6);
  struct Case {
    int large, sweep;
    double center_y;  // user y
    double sweep_angle;
  } cases[] = {{0, 1, 90, -small},
               {0, 0, 10, small},
               {1, 1, 10, -(2 * kPi - small)},
               {1, 0, 90, 2 * kPi - small}};
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message() << "large " << c.large << " sweep " << c.sweep);
    const v1::Loop l = Boundary(Svg("<path d=\"M20 50 A50 50 0 " + std::to_string(c.large) + " " +
                                    std::to_string(c.sweep) + " 80 50 Z\"/>"));
    ASSERT_TRUE(l.segments(0).has_arc());
    EXPECT_VEC_NEAR(ToVec2(l.segments(0).arc().center()), Cad(50, c.center_y), 1e-12);
    EXPECT_NEAR(l.segments(0).arc().sweep_angle(), c.sweep_angle, 1e-12);
    EXPECT_VEC_NEAR(EndPoint(l.segments(0)), Cad(80, 50), 1e-12);
  }
}

TEST(SvgPathTest, EllipticalArcIsAnExactNurbs) {
  // Half of the ellipse rx 40, ry 20 rotated by 30 degrees about (50,50): from
  // c - rx·u to c + rx·u.
  const double cs = std::cos(kPi / 6), sn = std::sin(kPi / 6);
  const Vec2 u{cs, sn};
  const Vec2 p0 = Vec2{50, 50} - 40 * u, p1 = Vec2{50, 50} + 40 * u;
  char d[200];
  std::snprintf(d, sizeof d, "<path d=\"M%.17g %.17g A40 20 30 0 1 %.17g %.17g Z\"/>", p0.x, p0.y,
                p1.x, p1.y);
  const v1::Loop l = Boundary(Svg(d));
  ASSERT_TRUE(l.segments(0).has_nurbs());
  // In the flipped frame the major axis is at -30 degrees.
  const Vec2 axis{cs, -sn};
  for (Vec2 p : SamplePoints(l.segments(0), 100)) {
    const Vec2 q = p - Cad(50, 50);
    const double a = Dot(q, axis), b = Cross(axis, q);
    EXPECT_NEAR(a * a / 1600 + b * b / 400, 1.0, 1e-12);
  }
  EXPECT_VEC_NEAR(StartPoint(l.segments(0)), Cad(p0.x, p0.y), 1e-12);
  EXPECT_VEC_NEAR(EndPoint(l.segments(0)), Cad(p1.x, p1.y), 1e-12);
}

TEST(SvgPathTest, ArcRadiiTooSmallAreScaledUpAndZeroRadiiAreLines) {
  const v1::Loop l = Boundary(Svg(R"(<path d="M0 50 A10 10 0 0 1 100 50 Z"/>)"));
  ASSERT_TRUE(l.segments(0).has_arc());
  EXPECT_NEAR(l.segments(0).arc().radius(), 50, 1e-12);
  const v1::Loop z = Boundary(Svg(R"(<path d="M0 0 A0 10 0 0 1 50 0 L50 50 Z"/>)"));
  EXPECT_TRUE(z.segments(0).has_line());
}

TEST(SvgUnitsTest, InchesViewBoxAndPixels) {
  // 4in x 2in with a 4 x 2 viewBox: one user unit is 25.4 mm.
  absl::StatusOr<ImportedDrawing> r = Parse(
      Svg(R"(<circle cx="1" cy="1" r="0.5"/>)", R"(width="4in" height="2in" viewBox="0 0 4 2")"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->unit, LengthUnit::kMillimetre);
  const v1::Arc& a = r->pockets[0].boundary().segments(0).arc();
  EXPECT_NEAR(a.radius(), 12.7, 1e-12);
  EXPECT_VEC_NEAR(ToVec2(a.center()), (Vec2{25.4, 50.8 - 25.4}), 1e-12);
  EXPECT_NEAR(r->scale, 25.4, 1e-12);

  // No viewBox: user units are px at 96 per inch.
  r = Parse(Svg(R"(<circle cx="96" cy="96" r="48"/>)", R"(width="192px" height="192px")"));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Arc& px = r->pockets[0].boundary().segments(0).arc();
  EXPECT_NEAR(px.radius(), 12.7, 1e-12);
  EXPECT_VEC_NEAR(ToVec2(px.center()), (Vec2{25.4, 25.4}), 1e-12);

  // A length with a unit inside user space.
  r = Parse(Svg(R"(<circle cx="0" cy="0" r="10mm"/>)", R"(width="200mm" height="200mm")"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->pockets[0].boundary().segments(0).arc().radius(), 10, 1e-12);
}

TEST(SvgUnitsTest, PreserveAspectRatio) {
  // 200 x 100 mm viewport, 100 x 100 viewBox: "meet" scales by 1 and centers
  // (x shifted by 50); "none" stretches x by 2 (the circle becomes an
  // ellipse).
  const std::string body = R"(<circle cx="50" cy="50" r="10"/>)";
  absl::StatusOr<ImportedDrawing> r =
      Parse(Svg(body, R"(width="200mm" height="100mm" viewBox="0 0 100 100")"));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->pockets[0].boundary().segments(0).has_arc());
  EXPECT_VEC_NEAR(ToVec2(r->pockets[0].boundary().segments(0).arc().center()), (Vec2{100, 50}),
                  1e-12);
  r = Parse(Svg(
      body,
      R"(width="200mm" height="100mm" viewBox="0 0 100 100" preserveAspectRatio="xMinYMin meet")"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_VEC_NEAR(ToVec2(r->pockets[0].boundary().segments(0).arc().center()), (Vec2{50, 50}),
                  1e-12);
  r = Parse(Svg(
      body, R"(width="200mm" height="100mm" viewBox="0 0 100 100" preserveAspectRatio="none")"));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& e = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(e.has_nurbs());
  for (Vec2 p : SamplePoints(e, 50)) {
    EXPECT_NEAR((p.x - 100) * (p.x - 100) / 400 + (p.y - 50) * (p.y - 50) / 100, 1.0, 1e-12);
  }
}

TEST(SvgUnitsTest, YAxisIsFlippedAboutTheViewport) {
  // viewBox origin (-50, 10): user (-50, 10) is the top-left corner, which is
  // (0, 100) with y up.
  const v1::Loop l = Boundary(Svg(R"(<path d="M-50 10 L-40 10 L-40 20 Z"/>)",
                                  R"(width="100mm" height="100mm" viewBox="-50 10 100 100")"));
  EXPECT_EQ(ToVec2(l.segments(0).line().start()), (Vec2{0, 100}));
  EXPECT_EQ(ToVec2(l.segments(1).line().end()), (Vec2{10, 90}));
}

TEST(SvgShapeTest, RectPlainAndRounded) {
  v1::Loop l = Boundary(Svg(R"(<rect x="10" y="20" width="30" height="40"/>)"));
  ASSERT_EQ(l.segments_size(), 4);
  const Box box = internal::PolygonBox(internal::FlattenLoop(l, 1e-3));
  EXPECT_EQ(box.min, (Vec2{10, 40}));
  EXPECT_EQ(box.max, (Vec2{40, 80}));
  l = Boundary(Svg(R"(<rect x="10" y="20" width="30" height="40" rx="5"/>)"));
  ASSERT_EQ(l.segments_size(), 8);
  int arcs = 0;
  for (const v1::Segment& s : l.segments()) {
    if (!s.has_arc()) continue;
    ++arcs;
    EXPECT_NEAR(s.arc().radius(), 5, 1e-12);
    EXPECT_NEAR(std::abs(s.arc().sweep_angle()), kPi / 2, 1e-12);
  }
  EXPECT_EQ(arcs, 4);
  l = Boundary(Svg(R"(<rect x="10" y="20" width="30" height="40" rx="5" ry="10"/>)"));
  int ellipses = 0;
  for (const v1::Segment& s : l.segments()) ellipses += s.has_nurbs();
  EXPECT_EQ(ellipses, 4);
}

TEST(SvgShapeTest, CircleEllipsePolygonAndChainedOpenShapes) {
  v1::Loop l = Boundary(Svg(R"(<circle cx="50" cy="40" r="10"/>)"));
  ASSERT_EQ(l.segments_size(), 1);
  EXPECT_NEAR(std::abs(l.segments(0).arc().sweep_angle()), 2 * kPi, 1e-15);
  EXPECT_VEC_NEAR(ToVec2(l.segments(0).arc().center()), Cad(50, 40), 1e-15);

  l = Boundary(Svg(R"(<ellipse cx="50" cy="40" rx="20" ry="10"/>)"));
  ASSERT_TRUE(l.segments(0).has_nurbs());
  for (Vec2 p : SamplePoints(l.segments(0), 60)) {
    const Vec2 q = p - Cad(50, 40);
    EXPECT_NEAR(q.x * q.x / 400 + q.y * q.y / 100, 1.0, 1e-13);
  }

  l = Boundary(Svg(R"(<polygon points="0,0 10,0 10,10 0,10"/>)"));
  EXPECT_EQ(l.segments_size(), 4);

  // An open polyline and a line join into one loop.
  l = Boundary(Svg(R"(<polyline points="0 0 10 0 10 10"/><line x1="0" y1="0" x2="10" y2="10"/>)"));
  EXPECT_EQ(l.segments_size(), 3);
}

TEST(SvgTransformTest, TransformsComposeInListOrder) {
  // translate(10,0) scale(2): (x, y) -> (2x + 10, 2y).
  absl::StatusOr<ImportedDrawing> r = Parse(
      Svg(R"svg(<g transform="translate(10,0) scale(2)"><circle cx="5" cy="5" r="5"/></g>)svg"));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Arc& a = r->pockets[0].boundary().segments(0).arc();
  EXPECT_VEC_NEAR(ToVec2(a.center()), Cad(20, 10), 1e-12);
  EXPECT_NEAR(a.radius(), 10, 1e-12);
  // Nested groups and rotate about a point: (60,50) -> (50,60).
  const v1::Loop l = Boundary(Svg(
      R"svg(<g transform="rotate(90 50 50)"><g><path d="M60 50 L70 50 L70 60 Z"/></g></g>)svg"));
  EXPECT_VEC_NEAR(ToVec2(l.segments(0).line().start()), Cad(50, 60), 1e-12);
  // A non-uniform scale turns a circle into an exact ellipse.
  r = Parse(Svg(R"svg(<circle transform="scale(2 1)" cx="10" cy="50" r="5"/>)svg"));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Segment& e = r->pockets[0].boundary().segments(0);
  ASSERT_TRUE(e.has_nurbs());
  for (Vec2 p : SamplePoints(e, 60)) {
    const Vec2 q = p - Cad(20, 50);
    EXPECT_NEAR(q.x * q.x / 100 + q.y * q.y / 25, 1.0, 1e-12);
  }
}

TEST(SvgNestingTest, PlateExampleHasOnePocketAndTwoIslands) {
  absl::StatusOr<ImportedDrawing> r = ReadSvgFile(testing::ExamplePath("plate.svg"), {});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  const v1::Pocket& p = r->pockets[0];
  EXPECT_EQ(p.boundary().segments_size(), 8);
  ASSERT_EQ(p.islands_size(), 2);
  ASSERT_TRUE(p.islands(0).segments(0).has_arc());
  EXPECT_NEAR(p.islands(0).segments(0).arc().radius(), 12, 1e-12);
  EXPECT_EQ(p.islands(1).segments_size(), 4);  // Q, T, C, S; Z adds nothing
  const Box box = internal::PolygonBox(internal::FlattenLoop(p.boundary(), 1e-4));
  EXPECT_NEAR(box.min.x, 5, 1e-9);
  EXPECT_NEAR(box.max.x, 115, 1e-9);
  EXPECT_NEAR(box.min.y, 5, 1e-9);
  EXPECT_NEAR(box.max.y, 75, 1e-9);
}

TEST(SvgSkipTest, HiddenDefinitionsAndUnsupportedElements) {
  // <defs> is not drawn, but a <use> of what it holds is (this test used to
  // assert that the <use> was skipped with a warning: the wrong pocket).
  const std::string text = Svg(R"(
    <defs><circle id="c" cx="50" cy="50" r="10"/></defs>
    <circle cx="50" cy="50" r="40"/>
    <circle cx="50" cy="50" r="30" display="none"/>
    <circle cx="50" cy="50" r="20" style="fill: red; display: none"/>
    <use href="#c"/>
    <text x="0" y="0">label</text>)");
  absl::StatusOr<internal::SvgPieces> r = internal::ReadSvgPieces(text, {}, "test.svg");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pieces.size(), 2u);
  EXPECT_NEAR(r->pieces[0].segments[0].arc().radius(), 40, 1e-12);
  EXPECT_NEAR(r->pieces[1].segments[0].arc().radius(), 10, 1e-12);
  EXPECT_THAT(r->pieces[1].source,
              HasSubstr("<circle id=\"c\"> at line 3, cloned by <use> at line 7"));
  EXPECT_TRUE(r->drawing.warnings.empty()) << r->drawing.warnings[0];
  absl::StatusOr<ImportedDrawing> d = Parse(text);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].islands_size(), 1);  // the clone
}

TEST(SvgErrorTest, NoClosedPath) {
  absl::StatusOr<ImportedDrawing> r = Parse(Svg(R"(<path id="edge" d="M0 0 L10 10 L20 0"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(r), HasSubstr("no closed path"));
  EXPECT_THAT(Message(r), HasSubstr("<path id=\"edge\"> at line 2"));
  r = Parse(Svg("<g/>"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no closed path"));
}

TEST(SvgErrorTest, MalformedInputsSayWhere) {
  absl::StatusOr<ImportedDrawing> r = Parse(Svg(R"(<path d="M0 0 L10 10 L 5 x"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("line 2: <path> has malformed path data at character 12"));

  r = Parse("<svg xmlns=\"http://www.w3.org/2000/svg\">\n<path d=\"M0 0\"/>\n<g></svg>\n");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("not well-formed XML"));
  EXPECT_THAT(Message(r), HasSubstr("line 3"));

  r = Parse("<html/>");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("not <svg>"));

  r = Parse(Svg("<circle r=\"1\"/>", R"(viewBox="0 0 100")"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("malformed viewBox"));

  r = Parse(Svg(R"(<circle cx="5" cy="5" r="10%"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("is relative"));

  r = Parse(Svg(R"(<g transform="rotate(45"><circle r="1"/></g>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("malformed transform"));

  r = Parse(Svg(R"(<polygon points="0 0 10 0 10"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("odd number of coordinates"));
}

// --- <use>, <symbol>, fill rules, places -----------------------------------

using internal::Affine;
using internal::Compose;
using internal::SvgPieces;

// kInkscape is an Inkscape-style root: a 100 x 100 mm page of 1 mm user
// units with the xlink, inkscape and sodipodi namespaces declared.
constexpr const char* kInkscape =
    R"(width="100mm" height="100mm" viewBox="0 0 100 100" version="1.1" )"
    R"(xmlns:xlink="http://www.w3.org/1999/xlink" )"
    R"(xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" )"
    R"(xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd")";

std::string InkSvg(const std::string& body) { return Svg(body, kInkscape); }

std::string DataPath(const std::string& name) {
  return std::string(POCKETING_SOURCE_DIR) + "/tests/client/data/svg/" + name;
}

std::string ReadData(const std::string& name) {
  std::ifstream in(DataPath(name));
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_FALSE(ss.str().empty()) << DataPath(name);
  return ss.str();
}

// LineOf returns the 1-based line of the first occurrence of `needle`.
int LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

absl::StatusOr<SvgPieces> Pieces(const std::string& text, DrawingOptions options = {}) {
  return internal::ReadSvgPieces(text, options, "test.svg");
}

// PieceBox returns the box of a piece's points (sampled).
Box PieceBox(const internal::Piece& piece) {
  std::vector<Vec2> points;
  for (const v1::Segment& s : piece.segments) {
    for (Vec2 p : SamplePoints(s, 16)) points.push_back(p);
  }
  return internal::PolygonBox(points);
}

// Matrix is an independent 2x3 affine map for checking compositions:
// (x, y) -> (a x + c y + e, b x + d y + f).
struct Matrix {
  double m[6];
  Matrix operator*(const Matrix& o) const {  // this after o
    return {{m[0] * o.m[0] + m[2] * o.m[1], m[1] * o.m[0] + m[3] * o.m[1],
             m[0] * o.m[2] + m[2] * o.m[3], m[1] * o.m[2] + m[3] * o.m[3],
             m[0] * o.m[4] + m[2] * o.m[5] + m[4], m[1] * o.m[4] + m[3] * o.m[5] + m[5]}};
  }
  Vec2 operator()(Vec2 p) const {
    return {m[0] * p.x + m[2] * p.y + m[4], m[1] * p.x + m[3] * p.y + m[5]};
  }
  Matrix Inverse() const {
    const double det = m[0] * m[3] - m[1] * m[2];
    const double a = m[3] / det, b = -m[1] / det, c = -m[2] / det, d = m[0] / det;
    return {{a, b, c, d, -(a * m[4] + c * m[5]), -(b * m[4] + d * m[5])}};
  }
};
Matrix Translate(double x, double y) { return {{1, 0, 0, 1, x, y}}; }
Matrix Scale(double x, double y) { return {{x, 0, 0, y, 0, 0}}; }
Matrix Rotate(double deg) {
  const double a = deg * kPi / 180;
  return {{std::cos(a), std::sin(a), -std::sin(a), std::cos(a), 0, 0}};
}
Matrix SkewX(double deg) { return {{1, 0, std::tan(deg * kPi / 180), 1, 0, 0}}; }
Matrix SkewY(double deg) { return {{1, std::tan(deg * kPi / 180), 0, 1, 0, 0}}; }
// kPage100 is the kMm100 / kInkscape root map: y flipped on a 100 mm page.
const Matrix kPage100 = {{1, 0, 0, -1, 0, 100}};

TEST(SvgUseTest, ClonedCircleHoleIsDrawnAtItsPlace) {
  const std::string text = ReadData("inkscape_use_holes.svg");
  absl::StatusOr<ImportedDrawing> r = ParseSvg(text, {}, "holes.svg");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  const Box box = internal::PolygonBox(internal::FlattenLoop(r->pockets[0].boundary(), 1e-3));
  EXPECT_VEC_NEAR(box.min, (Vec2{10, 10}), 1e-12);
  EXPECT_VEC_NEAR(box.max, (Vec2{110, 70}), 1e-12);
  // The drawn hole at x 30 and its clones at 60 (translate(30)) and 90 (a
  // clone of the clone, translated again); page height 80: y 80 - 40. They
  // are islands (elements combine even-odd).
  const double xs[] = {30, 60, 90};
  const v1::Pocket& p = r->pockets[0];
  ASSERT_EQ(p.islands_size(), 3);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    ASSERT_TRUE(p.islands(i).segments(0).has_arc());
    EXPECT_VEC_NEAR(ToVec2(p.islands(i).segments(0).arc().center()), (Vec2{xs[i], 40}), 1e-12);
    EXPECT_NEAR(p.islands(i).segments(0).arc().radius(), 5, 1e-12);
  }
  EXPECT_TRUE(r->warnings.empty()) << r->warnings[0];

  absl::StatusOr<SvgPieces> pieces = internal::ReadSvgPieces(text, {}, "holes.svg");
  ASSERT_TRUE(pieces.ok()) << pieces.status();
  ASSERT_EQ(pieces->pieces.size(), 4u);
  const std::string hole =
      "<circle id=\"hole\"> at line " + std::to_string(LineOf(text, "id=\"hole\""));
  const std::string use101 =
      "<use id=\"use101\"> at line " + std::to_string(LineOf(text, "id=\"use101\""));
  const std::string use102 =
      "<use id=\"use102\"> at line " + std::to_string(LineOf(text, "id=\"use102\""));
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const v1::Segment& c = pieces->pieces[1 + i].segments[0];
    ASSERT_TRUE(c.has_arc());
    EXPECT_VEC_NEAR(ToVec2(c.arc().center()), (Vec2{xs[i], 40}), 1e-12);
    EXPECT_NEAR(c.arc().radius(), 5, 1e-12);
  }
  EXPECT_EQ(pieces->pieces[1].source, hole);
  EXPECT_EQ(pieces->pieces[2].source, hole + ", cloned by " + use101);
  EXPECT_EQ(pieces->pieces[3].source, hole + ", cloned by " + use101 + ", cloned by " + use102);
  // One group per drawn element (each clone is one), with its rule: the
  // plate's style says evenodd, the hole says nothing (nonzero).
  for (uint32_t g = 0; g < 4; ++g) EXPECT_EQ(pieces->pieces[g].group, g);
  EXPECT_THAT(pieces->group_rules, ElementsAre(FillRule::kEvenOdd, FillRule::kNonZero,
                                               FillRule::kNonZero, FillRule::kNonZero));
}

TEST(SvgUseTest, GroupTransformsComposeNumerically) {
  // The clone's map: page ∘ use transform ∘ translate(x, y) ∘ the group's
  // transform ∘ the path's own.
  absl::StatusOr<SvgPieces> r = Pieces(InkSvg(R"svg(
    <defs><g id="part" transform="rotate(30) skewX(20)">
      <path id="tri" transform="scale(2,1)" d="M0 0 L10 0 L10 5 Z"/>
      <circle id="c" cx="3" cy="1" r="2"/>
    </g></defs>
    <use xlink:href="#part" x="5" y="7" transform="translate(40,20) scale(1.5) skewY(-10)"/>
    <use xlink:href="#c" transform="translate(50 50) rotate(-45) scale(3)"/>)svg"));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pieces.size(), 3u);
  const Matrix group = kPage100 * Translate(40, 20) * Scale(1.5, 1.5) * SkewY(-10) *
                       Translate(5, 7) * Rotate(30) * SkewX(20);
  const Matrix tri = group * Scale(2, 1);
  const internal::Piece& t = r->pieces[0];
  ASSERT_EQ(t.segments.size(), 3u);
  const Vec2 corners[] = {{0, 0}, {10, 0}, {10, 5}};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(t.segments[i].has_line());
    EXPECT_VEC_NEAR(ToVec2(t.segments[i].line().start()), tri(corners[i]), 1e-12);
  }
  // The circle under a skew is an exact ellipse: every point maps back onto
  // the circle.
  const v1::Segment& e = r->pieces[1].segments[0];
  ASSERT_TRUE(e.has_nurbs());
  const Matrix back = group.Inverse();
  for (Vec2 p : SamplePoints(e, 64)) EXPECT_NEAR(Distance(back(p), Vec2{3, 1}), 2, 1e-12);
  // Under a similarity (rotate, uniform scale) a circle stays an Arc.
  const v1::Segment& a = r->pieces[2].segments[0];
  ASSERT_TRUE(a.has_arc());
  EXPECT_NEAR(a.arc().radius(), 6, 1e-12);
  EXPECT_VEC_NEAR(ToVec2(a.arc().center()),
                  (kPage100 * Translate(50, 50) * Rotate(-45) * Scale(3, 3))(Vec2{3, 1}), 1e-12);
}

TEST(SvgUseTest, SymbolViewBoxFitsTheUseWidthAndHeight) {
  const std::string text = ReadData("inkscape_symbol_bolts.svg");
  absl::StatusOr<ImportedDrawing> r = ParseSvg(text, {}, "bolts.svg");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].islands_size(), 2);
  // viewBox 10 x 10 met into 40 x 20 at (20, 30): scale 2, centred in x
  // (x 30..50): the bolt at user (40, 40), radius 2; into 20 x 20 at
  // (60, 60): (70, 70).
  // The symbol's evenodd is inherited by its bolt in both clones, also where
  // the <use> says nonzero (the symbol is the nearer ancestor).
  absl::StatusOr<SvgPieces> pieces = internal::ReadSvgPieces(text, {}, "bolts.svg");
  ASSERT_TRUE(pieces.ok()) << pieces.status();
  ASSERT_EQ(pieces->pieces.size(), 3u);  // the outline and two clones
  const Vec2 centres[] = {Cad(40, 40), Cad(70, 70)};
  for (int i = 0; i < 2; ++i) {
    const v1::Segment& c = pieces->pieces[1 + i].segments[0];
    ASSERT_TRUE(c.has_arc());
    EXPECT_VEC_NEAR(ToVec2(c.arc().center()), centres[i], 1e-12);
    EXPECT_NEAR(c.arc().radius(), 2, 1e-12);
  }
  EXPECT_THAT(pieces->group_rules,
              ElementsAre(FillRule::kNonZero, FillRule::kEvenOdd, FillRule::kEvenOdd));
  EXPECT_THAT(pieces->pieces[2].source, EndsWith("cloned by <use id=\"place2\"> at line " +
                                                 std::to_string(LineOf(text, "id=\"place2\""))));

  // preserveAspectRatio and the width/height defaults, on the box of the
  // symbol's 10 x 10 rect.
  struct Case {
    std::string par, size;
    Box user;  // expected box in user units
  } cases[] = {
      {"", R"(width="40" height="20")", {{30, 30}, {50, 50}}},
      {R"(preserveAspectRatio="xMinYMax slice")",
       R"(width="40" height="20")",
       {{20, 10}, {60, 50}}},
      {R"(preserveAspectRatio="none")", R"(width="40" height="20")", {{20, 30}, {60, 50}}},
      {R"(preserveAspectRatio="xMaxYMin meet")", R"(width="40" height="20")", {{40, 30}, {60, 50}}},
      // Absent: 100% of the root viewport (100 x 100).
      {"", "", {{20, 30}, {120, 130}}},
      {"", R"(width="50%" height="50%")", {{20, 30}, {70, 80}}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.par + " " + c.size);
    absl::StatusOr<SvgPieces> s =
        Pieces(InkSvg(R"(<defs><symbol id="s" viewBox="0 0 10 10" )" + c.par +
                      R"(><rect width="10" height="10"/>)" +
                      R"(</symbol></defs><use href="#s" x="20" y="30" )" + c.size + "/>"));
    ASSERT_TRUE(s.ok()) << s.status();
    ASSERT_EQ(s->pieces.size(), 1u);
    const Box box = PieceBox(s->pieces[0]);
    EXPECT_VEC_NEAR(box.min, Cad(c.user.min.x, c.user.max.y), 1e-12);
    EXPECT_VEC_NEAR(box.max, Cad(c.user.max.x, c.user.min.y), 1e-12);
  }
}

TEST(SvgUseTest, DefsAndSymbolsAreNotDrawnThemselves) {
  absl::StatusOr<SvgPieces> r = Pieces(InkSvg(R"(
    <defs><rect id="r" width="5" height="5"/><g id="g"><circle r="3"/></g></defs>
    <symbol id="s"><circle cx="50" cy="50" r="8"/></symbol>
    <rect id="shown" x="1" y="1" width="90" height="90"/>)"));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pieces.size(), 1u);
  EXPECT_THAT(r->pieces[0].source, HasSubstr("<rect id=\"shown\">"));
  EXPECT_TRUE(r->drawing.warnings.empty()) << r->drawing.warnings[0];
}

TEST(SvgUseTest, HrefAndXlinkHrefBothCloneAndHrefWins) {
  const std::string defs =
      R"(<defs><circle id="a" cx="50" cy="50" r="3"/><circle id="b" cx="50" cy="50" r="4"/>)"
      "</defs>";
  for (const char* use : {R"(<use href="#a"/>)", R"(<use xlink:href="#a"/>)",
                          R"(<use href="#a" xlink:href="#b"/>)", R"(<use href=" #a "/>)"}) {
    SCOPED_TRACE(use);
    absl::StatusOr<SvgPieces> r = Pieces(InkSvg(defs + use));
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->pieces.size(), 1u);
    EXPECT_NEAR(r->pieces[0].segments[0].arc().radius(), 3, 1e-12);
  }
  // A prefix other than "xlink" bound to the XLink namespace works too.
  absl::StatusOr<SvgPieces> r = Pieces(
      Svg(R"(<defs><circle id="a" r="3"/></defs><use xmlns:l="http://www.w3.org/1999/xlink" )"
          R"(l:href="#a"/>)"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pieces.size(), 1u);
}

TEST(SvgUseErrorTest, CyclesAreErrorsNamingTheUse) {
  // The <use> inside the group it clones.
  absl::StatusOr<ImportedDrawing> r =
      Parse(InkSvg(R"(<g id="loop"><circle r="1"/><use id="back" xlink:href="#loop"/></g>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(r), HasSubstr("line 2: <use id=\"back\"> refers to #loop"));
  EXPECT_THAT(Message(r), HasSubstr("cycle"));
  // Itself.
  r = Parse(InkSvg(R"(<circle r="1"/><use id="me" href="#me"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("<use id=\"me\"> refers to #me"));
  EXPECT_THAT(Message(r), HasSubstr("cycle"));
  // Through two groups in <defs>: start -> a -> ua -> b -> ub -> a.
  const std::string text = InkSvg(R"(<defs>
    <g id="a"><use id="ua" href="#b"/></g>
    <g id="b"><use id="ub" href="#a"/></g></defs>
    <use id="start" href="#a"/>)");
  r = Parse(text);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r),
              HasSubstr("line " + std::to_string(LineOf(text, "id=\"ub\"")) + ": <use id=\"ub\">"));
  EXPECT_THAT(Message(r), HasSubstr("cycle"));
  EXPECT_THAT(Message(r), HasSubstr("cloned by <use id=\"ua\">"));
  EXPECT_THAT(Message(r), HasSubstr("cloned by <use id=\"start\">"));
}

TEST(SvgUseErrorTest, DeepAndExplosiveCloningIsRefused) {
  // 40 <use>s each cloning the previous: the deepest clone goes through 40.
  std::string body = R"(<defs><circle id="u0" r="1"/>)";
  for (int i = 1; i <= 40; ++i) {
    body += "<use id=\"u" + std::to_string(i) + "\" href=\"#u" + std::to_string(i - 1) + "\"/>";
  }
  body += "</defs><use id=\"top\" href=\"#u40\"/>";
  absl::StatusOr<ImportedDrawing> r = Parse(Svg(body));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("nested <use> elements"));

  // Ten clones of ten clones of ...: 10^8 circles, refused at the limit in
  // bounded time.
  body = R"(<defs><g id="g0"><circle r="1"/></g>)";
  for (int i = 1; i <= 8; ++i) {
    body += "<g id=\"g" + std::to_string(i) + "\">";
    for (int k = 0; k < 10; ++k) body += "<use href=\"#g" + std::to_string(i - 1) + "\"/>";
    body += "</g>";
  }
  body += "</defs><use href=\"#g8\"/>";
  const auto start = std::chrono::steady_clock::now();
  r = Parse(Svg(body));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("beyond the limit"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
}

TEST(SvgUseErrorTest, MissingAndExternalReferences) {
  absl::StatusOr<ImportedDrawing> r = Parse(InkSvg(R"(<rect width="90" height="90"/>
<use id="u" href="#nothere" x="10" y="20"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("line 3: <use id=\"u\"> at (10, 80) mm refers to #nothere, "
                                    "which no element of the drawing has"));
  // Another file: not read, with a warning naming the <use>; strict refuses.
  const std::string text = InkSvg(R"(<rect width="90" height="90"/>
<use id="ext" xlink:href="parts.svg#hole"/>)");
  r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_THAT(r->warnings[0], HasSubstr("<use id=\"ext\"> at line 3"));
  EXPECT_THAT(r->warnings[0], HasSubstr("parts.svg#hole"));
  EXPECT_EQ(r->pockets[0].islands_size(), 0);
  DrawingOptions strict;
  strict.strict = true;
  r = ParseSvg(text, strict, "test.svg");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("<use id=\"ext\"> at line 3"));
  // No href at all.
  r = Parse(InkSvg(R"(<rect width="90" height="90"/><use id="empty"/>)"));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_THAT(r->warnings[0], HasSubstr("<use id=\"empty\"> at line 2: no href"));
}

TEST(SvgFillRuleTest, AttributeStyleAndInheritanceGiveEachElementItsRule) {
  constexpr const char* kSquare = R"( d="M0 0 L10 0 L10 10 Z")";
  auto path = [&](const std::string& attrs) { return "<path " + attrs + kSquare + "/>"; };
  const std::string text = InkSvg(
      path(R"(id="p0")") + path(R"(id="p1" fill-rule="evenodd")") +
      path(R"(id="p2" style="fill:#000000;fill-rule:evenodd;stroke:none")") +
      path(R"(id="p3" fill-rule="evenodd" style="fill-rule: nonzero")") +
      "<g fill-rule=\"evenodd\">" + path(R"(id="p4")") + "<g style=\"fill-rule:nonzero\">" +
      path(R"(id="p5")") + "</g></g>" + "<g style=\"fill-rule:evenodd\">" +
      path(R"(id="p6" fill-rule="inherit")") + "</g>" + "<defs>" + path(R"(id="t")") +
      path(R"(id="tn" fill-rule="nonzero")") + "</defs>" +
      R"(<use id="u1" href="#t" style="fill-rule:evenodd"/>)" +
      R"(<use id="u2" href="#tn" fill-rule="evenodd"/>)" +
      R"(<path id="two" fill-rule="evenodd" d="M0 0 L10 0 L10 10 Z M20 20 L30 20 L30 30 Z"/>)");
  absl::StatusOr<SvgPieces> r = Pieces(text);
  ASSERT_TRUE(r.ok()) << r.status();
  using enum FillRule;
  EXPECT_THAT(r->group_rules, ElementsAre(kNonZero, kEvenOdd, kEvenOdd, kNonZero, kEvenOdd,
                                          kNonZero, kEvenOdd, kEvenOdd, kNonZero, kEvenOdd));
  ASSERT_EQ(r->pieces.size(), 11u);
  for (uint32_t i = 0; i < 10; ++i) EXPECT_EQ(r->pieces[i].group, i) << r->pieces[i].source;
  // Both subpaths of one element are one group; sources count subpaths.
  EXPECT_EQ(r->pieces[10].group, 9u);
  EXPECT_THAT(r->pieces[9].source, HasSubstr("<path id=\"two\"> at line 2, subpath 1"));
  EXPECT_THAT(r->pieces[10].source, HasSubstr("<path id=\"two\"> at line 2, subpath 2"));
  EXPECT_TRUE(r->drawing.warnings.empty()) << r->drawing.warnings[0];
  // An unknown value: warned, the inherited rule used.
  r = Pieces(InkSvg("<g fill-rule=\"evenodd\">" + path(R"(id="odd" fill-rule="bogus")") + "</g>"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_THAT(r->group_rules, ElementsAre(kEvenOdd));
  ASSERT_EQ(r->drawing.warnings.size(), 1u);
  EXPECT_THAT(r->drawing.warnings[0],
              HasSubstr("<path id=\"odd\"> at line 2: fill-rule \"bogus\""));
}

TEST(SvgDegenerateTest, ZeroSizeShapesWarnOrAreRefusedWhenStrict) {
  const std::string text = InkSvg(R"(<rect width="90" height="90"/>
<circle id="dot" cx="50" cy="40" r="0"/>
<defs><rect id="flat" x="5" y="5" width="10" height="0"/></defs>
<use id="u" href="#flat" x="1"/>)");
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->warnings.size(), 2u);
  EXPECT_EQ(r->warnings[0],
            "skipped <circle id=\"dot\"> at line 3, at (50, 60) mm: radius must be > 0");
  EXPECT_EQ(r->warnings[1],
            "skipped <rect id=\"flat\"> at line 4, cloned by <use id=\"u\"> at line 5, at (6, 95) "
            "mm: width and height must be > 0");
  DrawingOptions strict;
  strict.strict = true;
  r = ParseSvg(text, strict, "test.svg");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(r), HasSubstr("<circle id=\"dot\"> at line 3, at (50, 60) mm: radius must "
                                    "be > 0 (refused: strict)"));
}

TEST(SvgDegenerateTest, MultiLineTagsAreNamedByTheLineTheyBeginOn) {
  // Inkscape writes one attribute a line; libxml2 knows only where a start
  // tag ends.
  const std::string text = InkSvg(R"(<rect width="90" height="90"/>
  <circle
     style="fill:#ffffff;stroke:#000000"
     id="dot"
     cx="10"
     cy="20"
     r="0" /><rect id="after" width="1" height="0"/>
  <g
     inkscape:label="Layer 1"
     inkscape:groupmode="layer"><rect
       id="inner"
       height="0"
       width="3" /></g>)");
  absl::StatusOr<ImportedDrawing> r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->warnings.size(), 3u);
  EXPECT_THAT(r->warnings[0], HasSubstr("<circle id=\"dot\"> at line 3, at (10, 80) mm"));
  // A tag that begins on the end line of the previous one.
  EXPECT_THAT(r->warnings[1], HasSubstr("<rect id=\"after\"> at line 8,"));
  // A tag that begins after another tag on its first line.
  EXPECT_THAT(r->warnings[2], HasSubstr("<rect id=\"inner\"> at line 11,"));
}

TEST(SvgErrorTest, ErrorsKeepTheWarnings) {
  absl::StatusOr<ImportedDrawing> r = Parse(InkSvg(R"(<circle id="dot" cx="5" cy="5" r="0"/>
<text>label</text><path id="edge" d="M0 0 L10 10 L20 0"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), HasSubstr("no closed path"));
  EXPECT_THAT(Message(r), HasSubstr("[while reading, 1 warning: skipped <circle id=\"dot\"> at "
                                    "line 2, at (5, 95) mm: radius must be > 0]"));
  // Without warnings the message is unchanged.
  r = Parse(InkSvg(R"(<path id="edge" d="M0 0 L10 10 L20 0"/>)"));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(Message(r), Not(HasSubstr("while reading")));
}

}  // namespace
}  // namespace pocketing::client
