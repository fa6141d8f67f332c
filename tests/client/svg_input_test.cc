// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/svg_input.h"

#include <cmath>
#include <numbers>

#include "client/internal/curves.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using internal::EndPoint;
using internal::StartPoint;
using internal::ToVec2;
using ::testing::HasSubstr;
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
  const v1::Loop l = Boundary(Svg(R"(<path d="M0 0 C10 0 20 10 20 20 S30 40 40 40 Z"/>)"));
  ASSERT_EQ(l.segments_size(), 3);
  const v1::CubicBezier& c = l.segments(1).cubic();
  EXPECT_EQ(ToVec2(c.p0()), Cad(20, 20));
  EXPECT_EQ(ToVec2(c.p1()), Cad(20, 30));  // (20,10) reflected about (20,20)
  EXPECT_EQ(ToVec2(c.p2()), Cad(30, 40));
  EXPECT_EQ(ToVec2(c.p3()), Cad(40, 40));
  ExpectSameLoops(Boundary(Svg(R"(<path d="m0 0 c10 0 20 10 20 20 s10 20 20 20 z"/>)")), l, 0.0);
  // S after a line: the first control point is the current point.
  const v1::Loop s = Boundary(Svg(R"(<path d="M0 0 L10 0 S20 10 30 0 Z"/>)"));
  EXPECT_EQ(ToVec2(s.segments(1).cubic().p1()), Cad(10, 0));
}

TEST(SvgPathTest, QuadraticsBecomeTheSameCurveAsCubics) {
  const v1::Loop l = Boundary(Svg(R"(<path d="M0 0 Q10 20 20 0 T40 0 Z"/>)"));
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
  ExpectSameLoops(Boundary(Svg(R"(<path d="m0 0 q10 20 20 0 t20 0 z"/>)")), l, 1e-13);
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
  absl::StatusOr<ImportedDrawing> r = Parse(Svg(R"(
    <defs><circle id="c" cx="5" cy="5" r="50"/></defs>
    <circle cx="50" cy="50" r="40"/>
    <circle cx="50" cy="50" r="30" display="none"/>
    <circle cx="50" cy="50" r="20" style="fill: red; display: none"/>
    <use href="#c"/>
    <text x="0" y="0">label</text>)"));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  EXPECT_EQ(r->pockets[0].islands_size(), 0);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_THAT(r->warnings[0], HasSubstr("1 <use>"));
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

}  // namespace
}  // namespace pocketing::client
