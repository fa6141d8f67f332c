// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/curves.h"

#include <cmath>
#include <numbers>

#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client::internal {
namespace {

using testing::SamplePoints;
constexpr double kPi = std::numbers::pi;

TEST(NurbsPointAtTest, RationalQuarterCircleLiesOnTheCircle) {
  v1::Segment s;
  v1::Nurbs* n = s.mutable_nurbs();
  n->set_degree(2);
  for (double k : {0, 0, 0, 1, 1, 1}) n->add_knots(k);
  for (Vec2 p : {Vec2{1, 0}, Vec2{1, 1}, Vec2{0, 1}}) SetPoint(p, n->add_control_points());
  for (double w : {1.0, std::sqrt(0.5), 1.0}) n->add_weights(w);
  ASSERT_TRUE(IsWellFormed(*n));
  for (Vec2 p : SamplePoints(s, 50)) EXPECT_NEAR(Norm(p), 1.0, 1e-14);
  EXPECT_VEC_NEAR(NurbsPointAt(*n, 0.5), (Vec2{std::sqrt(0.5), std::sqrt(0.5)}), 1e-14);
}

TEST(NurbsPointAtTest, ClampedCubicEqualsTheBezierWithTheSameControlPoints) {
  const Vec2 p[4] = {{0, 0}, {1, 3}, {4, -2}, {5, 1}};
  v1::Nurbs n;
  n.set_degree(3);
  for (double k : {0, 0, 0, 0, 2, 2, 2, 2}) n.add_knots(k);  // domain [0, 2]
  for (Vec2 q : p) SetPoint(q, n.add_control_points());
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0, u = 1 - t;
    const Vec2 bezier =
        u * u * u * p[0] + 3 * u * u * t * p[1] + 3 * u * t * t * p[2] + t * t * t * p[3];
    EXPECT_VEC_NEAR(NurbsPointAt(n, 2 * t), bezier, 1e-13);
  }
}

TEST(NurbsPointAtTest, InteriorKnotsSplitTheCurveIntoItsSpans) {
  // Degree 1 with interior knots is the control polygon itself.
  v1::Nurbs n;
  n.set_degree(1);
  for (double k : {0, 0, 1, 3, 3}) n.add_knots(k);
  for (Vec2 q : {Vec2{0, 0}, Vec2{2, 0}, Vec2{2, 4}}) SetPoint(q, n.add_control_points());
  EXPECT_VEC_NEAR(NurbsPointAt(n, 0.5), (Vec2{1, 0}), 1e-15);
  EXPECT_VEC_NEAR(NurbsPointAt(n, 1.0), (Vec2{2, 0}), 1e-15);
  EXPECT_VEC_NEAR(NurbsPointAt(n, 2.0), (Vec2{2, 2}), 1e-15);
  EXPECT_VEC_NEAR(NurbsPointAt(n, 3.0), (Vec2{2, 4}), 1e-15);
}

TEST(IsWellFormedTest, RejectsBadKnotsAndWeights) {
  v1::Nurbs n;
  n.set_degree(2);
  for (double k : {0, 0, 0, 1, 1, 1}) n.add_knots(k);
  for (int i = 0; i < 3; ++i) SetPoint({double(i), 0}, n.add_control_points());
  EXPECT_TRUE(IsWellFormed(n));
  v1::Nurbs bad = n;
  bad.set_knots(3, -1);  // decreasing
  EXPECT_FALSE(IsWellFormed(bad));
  bad = n;
  bad.add_knots(2);  // one too many
  EXPECT_FALSE(IsWellFormed(bad));
  bad = n;
  bad.add_weights(1);  // one weight for three points
  EXPECT_FALSE(IsWellFormed(bad));
  bad = n;
  for (double w : {1.0, 0.0, 1.0}) bad.add_weights(w);
  EXPECT_FALSE(IsWellFormed(bad));
}

TEST(ArcFromBulgeTest, FollowsTheDxfConvention) {
  // +1: a counter-clockwise half circle; from (0,0) to (2,0) it passes below.
  BulgeArc a = ArcFromBulge({0, 0}, {2, 0}, 1.0);
  EXPECT_VEC_NEAR(a.center, (Vec2{1, 0}), 1e-15);
  EXPECT_NEAR(a.radius, 1.0, 1e-15);
  EXPECT_NEAR(a.sweep_angle, kPi, 1e-15);
  const double mid = a.start_angle + a.sweep_angle / 2;
  EXPECT_VEC_NEAR(a.center + a.radius * Vec2{std::cos(mid), std::sin(mid)}, (Vec2{1, -1}), 1e-15);
  // -1: clockwise, passes above.
  a = ArcFromBulge({0, 0}, {2, 0}, -1.0);
  EXPECT_NEAR(a.sweep_angle, -kPi, 1e-15);
  const double mid2 = a.start_angle + a.sweep_angle / 2;
  EXPECT_VEC_NEAR(a.center + a.radius * Vec2{std::cos(mid2), std::sin(mid2)}, (Vec2{1, 1}), 1e-15);
  // tan(pi/8): a quarter circle about the origin from (1,0) to (0,1).
  a = ArcFromBulge({1, 0}, {0, 1}, std::tan(kPi / 8));
  EXPECT_VEC_NEAR(a.center, (Vec2{0, 0}), 1e-15);
  EXPECT_NEAR(a.radius, 1.0, 1e-15);
  EXPECT_NEAR(a.start_angle, 0.0, 1e-15);
  EXPECT_NEAR(a.sweep_angle, kPi / 2, 1e-15);
  // A bulge of 3 (more than a half turn, 4·atan(3) ≈ 1.59 pi): the arc end is b.
  a = ArcFromBulge({0, 0}, {2, 0}, 3.0);
  const double end = a.start_angle + a.sweep_angle;
  EXPECT_VEC_NEAR(a.center + a.radius * Vec2{std::cos(end), std::sin(end)}, (Vec2{2, 0}), 1e-14);
  EXPECT_GT(a.sweep_angle, kPi);
}

TEST(ReversedTest, EveryCurveRunsBackwardsOverTheSamePoints) {
  std::vector<v1::Segment> segments = {MakeLine({0, 0}, {3, 1}), MakeArc({1, 1}, 2, 0.3, 2.0),
                                       MakeCubic({0, 0}, {1, 2}, {3, 2}, {4, 0})};
  v1::Segment nurbs;
  {
    v1::Nurbs* n = nurbs.mutable_nurbs();
    n->set_degree(2);
    for (double k : {0, 0, 0, 1, 3, 3, 3}) n->add_knots(k);
    for (Vec2 p : {Vec2{0, 0}, Vec2{1, 2}, Vec2{3, 3}, Vec2{5, 0}})
      SetPoint(p, n->add_control_points());
    for (double w : {1.0, 2.0, 0.5, 1.0}) n->add_weights(w);
  }
  segments.push_back(nurbs);
  for (const v1::Segment& s : segments) {
    const v1::Segment r = Reversed(s);
    EXPECT_VEC_NEAR(StartPoint(r), EndPoint(s), 1e-14);
    EXPECT_VEC_NEAR(EndPoint(r), StartPoint(s), 1e-14);
    const std::vector<Vec2> forward = SamplePoints(s, 40);
    const std::vector<Vec2> backward = SamplePoints(r, 40);
    // Each reversal maps the parameter linearly (NURBS: mirrored knots), so
    // equally spaced samples match one for one.
    for (size_t i = 0; i < forward.size(); ++i) {
      EXPECT_VEC_NEAR(backward[forward.size() - 1 - i], forward[i], 1e-12);
    }
  }
}

TEST(ReversedTest, PolylineBulgesMoveAndFlipSign) {
  v1::Segment s;
  v1::Polyline* p = s.mutable_polyline();
  for (Vec2 q : {Vec2{0, 0}, Vec2{2, 0}, Vec2{2, 2}, Vec2{0, 3}}) SetPoint(q, p->add_points());
  for (double b : {0.5, 0.0, -0.25}) p->add_bulges(b);
  const v1::Segment r = Reversed(s);
  ASSERT_EQ(r.polyline().points_size(), 4);
  ASSERT_EQ(r.polyline().bulges_size(), 3);
  EXPECT_EQ(r.polyline().bulges(0), 0.25);
  EXPECT_EQ(r.polyline().bulges(1), -0.0);
  EXPECT_EQ(r.polyline().bulges(2), -0.5);
  // The same curve: the flattened polygons are each other's reverse.
  std::vector<Vec2> f{StartPoint(s)}, b{StartPoint(r)};
  AppendFlattened(s, 1e-4, &f);
  AppendFlattened(r, 1e-4, &b);
  ASSERT_EQ(f.size(), b.size());
  for (size_t i = 0; i < f.size(); ++i) EXPECT_VEC_NEAR(b[f.size() - 1 - i], f[i], 1e-12);
}

TEST(EllipticalArcTest, CircularArcBecomesAnArc) {
  const EllipticalArc e{{5, -1}, {0, 2}, {-2, 0}, 0.25, -1.5};  // u rotated: still a circle
  const v1::Segment s = ToSegment(e);
  ASSERT_TRUE(s.has_arc());
  EXPECT_VEC_NEAR(ToVec2(s.arc().center()), (Vec2{5, -1}), 1e-15);
  EXPECT_NEAR(s.arc().radius(), 2.0, 1e-15);
  EXPECT_NEAR(s.arc().sweep_angle(), -1.5, 1e-15);  // cross(u, v) > 0: same sense
  EXPECT_VEC_NEAR(StartPoint(s), PointAt(e, 0.25), 1e-14);
  EXPECT_VEC_NEAR(EndPoint(s), PointAt(e, -1.25), 1e-14);
  // A mirrored basis turns the other way.
  const EllipticalArc m{{0, 0}, {1, 0}, {0, -1}, 0.0, 1.0};
  const v1::Segment sm = ToSegment(m);
  ASSERT_TRUE(sm.has_arc());
  EXPECT_NEAR(sm.arc().sweep_angle(), -1.0, 1e-15);
  EXPECT_VEC_NEAR(EndPoint(sm), PointAt(m, 1.0), 1e-14);
}

TEST(EllipticalArcTest, EllipseBecomesAnExactRationalQuadratic) {
  // A sheared ellipse: u and v conjugate but not orthogonal.
  const EllipticalArc e{{1, 2}, {3, 1}, {0.5, 1.5}, 0.4, 4.0};
  const v1::Segment s = ToSegment(e);
  ASSERT_TRUE(s.has_nurbs());
  const v1::Nurbs& n = s.nurbs();
  EXPECT_EQ(n.degree(), 2u);
  ASSERT_TRUE(IsWellFormed(n));
  EXPECT_EQ(n.control_points_size(), 2 * 3 + 1);  // 4.0 rad needs three spans of <= pi/2
  EXPECT_VEC_NEAR(StartPoint(s), PointAt(e, 0.4), 1e-13);
  EXPECT_VEC_NEAR(EndPoint(s), PointAt(e, 4.4), 1e-13);
  // Every point solves p - c = alpha·u + beta·v with alpha² + beta² = 1, and
  // the angle atan2(beta, alpha) increases through [0.4, 4.4].
  const double det = Cross(e.u, e.v);
  double previous = 0.4 - 1e-12;
  for (Vec2 p : SamplePoints(s, 200)) {
    const Vec2 d = p - e.center;
    const double alpha = Cross(d, e.v) / det, beta = Cross(e.u, d) / det;
    EXPECT_NEAR(alpha * alpha + beta * beta, 1.0, 1e-13);
    double angle = std::atan2(beta, alpha);
    while (angle < previous - 1e-9) angle += 2 * kPi;
    EXPECT_GE(angle, previous - 1e-12);
    EXPECT_LE(angle, 4.4 + 1e-12);
    previous = angle;
  }
}

TEST(TransformedTest, MirrorKeepsArcsArcsWithTheOtherSense) {
  const v1::Segment arc = MakeArc({0, 0}, 1, 0, kPi / 2);
  const std::vector<v1::Segment> m = Transformed(arc, Affine{-1, 0, 0, 1, 0, 0});
  ASSERT_EQ(m.size(), 1u);
  ASSERT_TRUE(m[0].has_arc());
  EXPECT_NEAR(m[0].arc().sweep_angle(), -kPi / 2, 1e-15);
  EXPECT_VEC_NEAR(StartPoint(m[0]), (Vec2{-1, 0}), 1e-15);
  EXPECT_VEC_NEAR(EndPoint(m[0]), (Vec2{0, 1}), 1e-15);
}

TEST(TransformedTest, NonUniformScaleTurnsArcsAndBulgesIntoEllipses) {
  const Affine stretch{2, 0, 0, 1, 0, 0};
  const std::vector<v1::Segment> m = Transformed(MakeArc({0, 0}, 1, 0, kPi), stretch);
  ASSERT_EQ(m.size(), 1u);
  ASSERT_TRUE(m[0].has_nurbs());
  for (Vec2 p : SamplePoints(m[0], 100)) EXPECT_NEAR(p.x * p.x / 4 + p.y * p.y, 1.0, 1e-13);
  v1::Segment poly;
  for (Vec2 q : {Vec2{-1, 0}, Vec2{1, 0}, Vec2{1, 2}})
    SetPoint(q, poly.mutable_polyline()->add_points());
  poly.mutable_polyline()->add_bulges(-1);  // clockwise half circle about (0, 0)
  poly.mutable_polyline()->add_bulges(0);
  const std::vector<v1::Segment> pm = Transformed(poly, stretch);
  ASSERT_EQ(pm.size(), 2u);
  ASSERT_TRUE(pm[0].has_nurbs());
  ASSERT_TRUE(pm[1].has_line());
  for (Vec2 p : SamplePoints(pm[0], 100)) {
    EXPECT_NEAR(p.x * p.x / 4 + p.y * p.y, 1.0, 1e-13);
    EXPECT_GE(p.y, -1e-12);  // bulge -1 from (-1,0) to (1,0) is clockwise: over the top
  }
  EXPECT_VEC_NEAR(EndPoint(pm[1]), (Vec2{2, 2}), 1e-15);
}

TEST(AppendFlattenedTest, ArcChordsStayWithinTheTolerance) {
  const double r = 10, tol = 1e-3;
  std::vector<Vec2> points{Vec2{r, 0}};
  AppendFlattened(MakeArc({0, 0}, r, 0, 2 * kPi), tol, &points);
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    EXPECT_NEAR(Norm(points[i]), r, 1e-12);
    const double sag = r - Norm(0.5 * (points[i] + points[i + 1]));
    EXPECT_LE(sag, tol);
  }
  EXPECT_VEC_NEAR(points.back(), (Vec2{r, 0}), 1e-12);
}

TEST(PolygonTest, AreaAndInside) {
  const std::vector<Vec2> square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(SignedArea(square), 4.0);
  std::vector<Vec2> cw(square.rbegin(), square.rend());
  EXPECT_DOUBLE_EQ(SignedArea(cw), -4.0);
  EXPECT_TRUE(PointInPolygon(square, {1, 1}));
  EXPECT_FALSE(PointInPolygon(square, {3, 1}));
  EXPECT_FALSE(PointInPolygon(square, {1, -0.5}));
}

}  // namespace
}  // namespace pocketing::client::internal
