// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Tests of core/geometry.h against independent references: dense brute-force
// sampling (refined by golden-section search) for closest points, finite
// differences for derivatives, dense polylines for lengths and boxes, and
// analytic values (circles, semicircles) where they exist.

#include "core/geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/internal/geometry_internal.h"

namespace pocketing {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct NamedSegment {
  std::string name;
  Segment segment;
};

// RandomNurbs returns a clamped NURBS curve with non-uniform knots and, when
// `rational`, weights in [0.3, 3].
Nurbs RandomNurbs(int degree, int control_points, bool rational, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coord(0.0, 10.0), step(0.2, 3.0), weight(0.3, 3.0);
  Nurbs n;
  n.degree = degree;
  for (int i = 0; i < control_points; ++i) n.control_points.push_back({coord(rng), coord(rng)});
  if (rational) {
    for (int i = 0; i < control_points; ++i) n.weights.push_back(weight(rng));
  }
  double k = -1.5;
  for (int i = 0; i <= degree; ++i) n.knots.push_back(k);
  for (int i = 0; i < control_points - degree - 1; ++i) {
    k += step(rng);
    n.knots.push_back(k);
  }
  k += step(rng);
  for (int i = 0; i <= degree; ++i) n.knots.push_back(k);
  return n;
}

// CircleNurbs returns the full circle of radius r about c as the standard
// 9-point rational quadratic NURBS (knots 0,0,0,1,1,2,2,3,3,4,4,4).
Nurbs CircleNurbs(Vec2 c, double r) {
  const double h = std::sqrt(0.5);
  Nurbs n;
  n.degree = 2;
  const Vec2 pts[9] = {{1, 0},   {1, 1},  {0, 1},  {-1, 1}, {-1, 0},
                       {-1, -1}, {0, -1}, {1, -1}, {1, 0}};
  for (const Vec2& p : pts) n.control_points.push_back(c + p * r);
  n.weights = {1, h, 1, h, 1, h, 1, h, 1};
  n.knots = {0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4};
  return n;
}

Nurbs QuarterCircleNurbs(Vec2 c, double r) {
  Nurbs n;
  n.degree = 2;
  n.control_points = {c + Vec2{r, 0}, c + Vec2{r, r}, c + Vec2{0, r}};
  n.weights = {1, std::sqrt(0.5), 1};
  n.knots = {0, 0, 0, 1, 1, 1};
  return n;
}

std::vector<NamedSegment> AllCurves() {
  std::vector<NamedSegment> v;
  v.push_back({"line", Line{{0.5, -1.0}, {3.0, 1.25}}});
  v.push_back({"arc_ccw", Arc{{1.0, 2.0}, 2.0, 0.3, 2.5}});
  v.push_back({"arc_cw", Arc{{-1.0, 0.5}, 1.5, 2.0, -4.0}});
  v.push_back({"arc_full", Arc{{0.0, 0.0}, 3.0, 1.0, 2 * kPi}});
  v.push_back({"cubic_s", CubicBezier{{0, 0}, {1, 2}, {2, -2}, {3, 0}}});
  v.push_back({"cubic_loop", CubicBezier{{0, 0}, {4, 3}, {-2, 3}, {2, 0}}});
  v.push_back({"cubic_cusp", CubicBezier{{0, 0}, {1, 1}, {0, 1}, {1, 0}}});
  v.push_back({"cubic_arcish", CubicBezier{{2, 0}, {2, 1.1045695}, {1.1045695, 2}, {0, 2}}});
  v.push_back({"cubic_degenerate_handles", CubicBezier{{0, 0}, {0, 0}, {3, 3}, {3, 3}}});
  for (int d = 1; d <= 5; ++d) {
    v.push_back({"nurbs_poly_d" + std::to_string(d), RandomNurbs(d, d + 5, false, 11 + d)});
    v.push_back({"nurbs_rat_d" + std::to_string(d), RandomNurbs(d, d + 4, true, 101 + d)});
  }
  v.push_back({"nurbs_circle", CircleNurbs({1.0, -2.0}, 2.5)});
  v.push_back({"nurbs_quarter", QuarterCircleNurbs({0.0, 0.0}, 4.0)});
  {
    // Unclamped uniform cubic: domain [knots[3], knots[n]] = [3, 6].
    Nurbs n;
    n.degree = 3;
    n.control_points = {{0, 0}, {1, 3}, {3, 4}, {5, 1}, {6, 3}, {8, 0}};
    n.knots = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    v.push_back({"nurbs_unclamped", n});
  }
  {
    // Degree 3 with a double interior knot (C1 joint) and a triple one (C0).
    Nurbs n;
    n.degree = 3;
    n.control_points = {{0, 0}, {1, 2}, {2, 2}, {3, 0}, {4, -1}, {5, 1}, {6, 2}, {7, 0}, {8, 1}};
    n.knots = {0, 0, 0, 0, 1, 1, 2.5, 2.5, 2.5, 4, 4, 4, 4};
    v.push_back({"nurbs_multiknot", n});
  }
  v.push_back({"polyline_bulges",
               Polyline{{{0, 0}, {2, 0}, {2, 2}, {0, 3}, {-1, 1}}, {0.5, -1.0, 0.0, 2.0}}});
  v.push_back({"polyline_semicircle", Polyline{{{0, 0}, {2, 0}}, {1.0}}});
  v.push_back({"polyline_straight", Polyline{{{0, 0}, {1, 0}, {1, 1}, {3, 2}}, {}}});
  return v;
}

double SegmentSize(const Segment& s) {
  const Box b = BoundingBox(s);
  return std::hypot(b.width(), b.height());
}

// GoldenMin minimizes f over [a, b] by golden-section search.
template <class F>
double GoldenMin(const F& f, double a, double b) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < 200 && b - a > 1e-16; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  return std::min({f(a), f(b), fc, fd});
}

// BruteDistance returns the distance from q to the segment by dense sampling
// followed by golden-section refinement around the (up to 16) best sampled
// local minima.
double BruteDistance(const Segment& s, Vec2 q, int samples = 20000) {
  const Interval dom = ParameterDomain(s);
  auto dist = [&](double t) { return Distance(PointAt(s, t), q); };
  std::vector<double> d(samples + 1);
  for (int i = 0; i <= samples; ++i) d[i] = dist(dom.begin + (dom.end - dom.begin) * i / samples);
  std::vector<std::pair<double, int>> minima;
  for (int i = 0; i <= samples; ++i) {
    const bool left = i == 0 || d[i] <= d[i - 1];
    const bool right = i == samples || d[i] <= d[i + 1];
    if (left && right) minima.push_back({d[i], i});
  }
  std::sort(minima.begin(), minima.end());
  if (minima.size() > 16) minima.resize(16);
  double refined = minima.front().first;
  const double h = (dom.end - dom.begin) / samples;
  for (const auto& [value, i] : minima) {
    const double t = dom.begin + h * i;
    refined =
        std::min(refined, GoldenMin(dist, std::max(dom.begin, t - h), std::min(dom.end, t + h)));
  }
  return refined;
}

std::vector<double> Breakpoints(const Segment& s) {
  std::vector<double> b;
  if (const auto* n = std::get_if<Nurbs>(&s)) b = n->knots;
  if (const auto* p = std::get_if<Polyline>(&s)) {
    for (size_t i = 0; i < p->points.size(); ++i) b.push_back(double(i));
  }
  return b;
}

// DenseParameters returns n + 1 uniform parameters over the domain plus every
// breakpoint inside it (corners of polylines and degree-1 splines), sorted.
std::vector<double> DenseParameters(const Segment& s, int n) {
  const Interval dom = ParameterDomain(s);
  std::vector<double> ts;
  for (int i = 0; i <= n; ++i) ts.push_back(dom.begin + (dom.end - dom.begin) * i / n);
  for (double b : Breakpoints(s)) {
    if (b > dom.begin && b < dom.end) ts.push_back(b);
  }
  std::sort(ts.begin(), ts.end());
  return ts;
}

// QueryPoints returns random points around the segment plus points near its
// centres of curvature and beyond its ends.
std::vector<Vec2> QueryPoints(const Segment& s, uint32_t seed, int random_count) {
  std::mt19937 rng(seed);
  const Box b = BoundingBox(s).Inflated(0.5 * SegmentSize(s) + 0.1);
  std::uniform_real_distribution<double> ux(b.min.x, b.max.x), uy(b.min.y, b.max.y);
  std::vector<Vec2> q;
  for (int i = 0; i < random_count; ++i) q.push_back({ux(rng), uy(rng)});
  const Interval dom = ParameterDomain(s);
  const double w = dom.end - dom.begin;
  // Beyond the ends, along the end tangents.
  const Vec2 t0 = Normalized(DerivativeAt(s, dom.begin)), t1 = Normalized(DerivativeAt(s, dom.end));
  q.push_back(StartPoint(s) - t0 * 0.7);
  q.push_back(EndPoint(s) + t1 * 0.7);
  q.push_back(StartPoint(s) - t0 * 0.01 + LeftNormal(t0) * 0.02);
  q.push_back(EndPoint(s) + t1 * 0.01 - LeftNormal(t1) * 0.02);
  // Centres of curvature at a few parameters (and points just off them).
  for (int k = 1; k < 8; ++k) {
    const double t = dom.begin + w * (k + 0.13) / 8.5;
    const double h = 1e-5 * w;
    const Vec2 d1 = DerivativeAt(s, t);
    const Vec2 d2 =
        (DerivativeAt(s, std::min(t + h, dom.end)) - DerivativeAt(s, std::max(t - h, dom.begin))) /
        (std::min(t + h, dom.end) - std::max(t - h, dom.begin));
    const double cross = Cross(d1, d2);
    if (std::abs(cross) < 1e-12) continue;
    const double speed = Norm(d1);
    const double radius = speed * speed * speed / cross;  // signed
    if (std::abs(radius) > 100.0) continue;
    const Vec2 center = PointAt(s, t) + LeftNormal(d1 / speed) * radius;
    q.push_back(center);
    q.push_back(center + Vec2{1e-7, -2e-7});
  }
  return q;
}

// ---------------------------------------------------------------------------
// Closest points.

TEST(ClosestPointTest, AgreesWithBruteForceOnEveryCurveType) {
  int checked = 0;
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const double size = SegmentSize(c.segment);
    const Interval dom = ParameterDomain(c.segment);
    for (const Vec2& q : QueryPoints(c.segment, 7, 40)) {
      const CurvePoint got = ClosestPoint(c.segment, q);
      const double want = BruteDistance(c.segment, q);
      ASSERT_NEAR(got.distance, want, 1e-9 * size) << "q = (" << q.x << ", " << q.y << ")";
      // The answer is a point of the curve at the reported parameter.
      ASSERT_GE(got.parameter, dom.begin);
      ASSERT_LE(got.parameter, dom.end);
      ASSERT_NEAR(Distance(got.point, PointAt(c.segment, got.parameter)), 0.0, 1e-12 * size);
      ASSERT_NEAR(Distance(got.point, q), got.distance, 1e-12 * size);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(ClosestPointTest, FeatureGlobalAgreesWithBruteForce) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      const Box fb = BoundingBox(f);
      const double size = std::hypot(fb.width(), fb.height());
      // A segment that is exactly this feature, for the brute force.
      std::mt19937 rng(3);
      std::uniform_real_distribution<double> ux(fb.min.x - size, fb.max.x + size),
          uy(fb.min.y - size, fb.max.y + size);
      for (int i = 0; i < 12; ++i) {
        const Vec2 q{ux(rng), uy(rng)};
        const CurvePoint got = ClosestPoint(f, q);
        double best = std::numeric_limits<double>::infinity();
        const int n = 4000;
        for (int k = 0; k <= n; ++k) best = std::min(best, Distance(PointAt(f, double(k) / n), q));
        // Refine around the best sample.
        double tb = 0.0;
        for (int k = 0; k <= n; ++k) {
          if (Distance(PointAt(f, double(k) / n), q) == best) tb = double(k) / n;
        }
        best = std::min(best, GoldenMin([&](double t) { return Distance(PointAt(f, t), q); },
                                        std::max(0.0, tb - 1.0 / n), std::min(1.0, tb + 1.0 / n)));
        ASSERT_LE(got.distance, best + 1e-9 * size);
        ASSERT_NEAR(Distance(PointAt(f, got.parameter), q), got.distance, 1e-12 * (1 + size));
      }
    }
  }
}

TEST(ClosestPointTest, CentreOfArcIsAtRadius) {
  const Arc arc{{2.0, -1.0}, 3.0, 0.5, 1.7};
  const CurvePoint c = ClosestPoint(arc, arc.center);
  EXPECT_DOUBLE_EQ(c.distance, 3.0);
  const CurvePoint circle = ClosestPoint(Segment{CircleNurbs({1, 1}, 2.0)}, Vec2{1, 1});
  EXPECT_NEAR(circle.distance, 2.0, 1e-12);
}

TEST(ClosestPointTest, ArcOutsideSweepPicksNearerEnd) {
  // Arc from angle 0 to pi/2 (ccw) of radius 1: a point at angle -0.1 is
  // nearest the start, at angle pi/2 + 0.1 nearest the end, and at angle
  // pi + pi/4 + 0.01 (just past the bisector of the gap) nearest the start.
  const Arc arc{{0, 0}, 1.0, 0.0, kPi / 2};
  auto at = [](double angle, double r) { return Vec2{std::cos(angle), std::sin(angle)} * r; };
  EXPECT_EQ(ClosestPoint(arc, at(-0.1, 2.0)).parameter, 0.0);
  EXPECT_EQ(ClosestPoint(arc, at(kPi / 2 + 0.1, 2.0)).parameter, 1.0);
  EXPECT_EQ(ClosestPoint(arc, at(kPi + kPi / 4 + 0.01, 2.0)).parameter, 0.0);
  EXPECT_EQ(ClosestPoint(arc, at(kPi + kPi / 4 - 0.01, 2.0)).parameter, 1.0);
  // Clockwise arc: t = 1 at angle -pi/2.
  const Arc cw{{0, 0}, 1.0, 0.0, -kPi / 2};
  EXPECT_EQ(ClosestPoint(cw, at(-kPi / 2 - 0.1, 2.0)).parameter, 1.0);
  EXPECT_NEAR(ClosestPoint(cw, at(-kPi / 4, 2.0)).parameter, 0.5, 1e-15);
  EXPECT_NEAR(ClosestPoint(cw, at(-kPi / 4, 2.0)).distance, 1.0, 1e-15);
}

TEST(ClosestPointTest, LineClosedForm) {
  const Line l{{0, 0}, {4, 0}};
  const CurvePoint mid = ClosestPoint(l, {1, 3});
  EXPECT_DOUBLE_EQ(mid.parameter, 0.25);
  EXPECT_DOUBLE_EQ(mid.distance, 3.0);
  EXPECT_EQ(ClosestPoint(l, {-1, 1}).parameter, 0.0);
  EXPECT_EQ(ClosestPoint(l, {7, 4}).parameter, 1.0);
  EXPECT_DOUBLE_EQ(ClosestPoint(l, {7, 4}).distance, 5.0);
}

TEST(ClosestPointNearTest, ConvergesToGlobalFromNearbySeedAndNeverWorsens) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      const Box fb = BoundingBox(f);
      const double size = std::hypot(fb.width(), fb.height());
      std::mt19937 rng(5);
      std::uniform_real_distribution<double> ux(fb.min.x - size, fb.max.x + size),
          uy(fb.min.y - size, fb.max.y + size), useed(0.0, 1.0);
      for (int i = 0; i < 20; ++i) {
        const Vec2 q{ux(rng), uy(rng)};
        const CurvePoint global = ClosestPoint(f, q);
        const double seed = std::clamp(global.parameter + (useed(rng) - 0.5) * 1e-3, 0.0, 1.0);
        const CurvePoint near = ClosestPointNear(f, q, seed);
        ASSERT_NEAR(near.distance, global.distance, 1e-9 * size);
        // From any seed: never worse than the seed's point, and stationary
        // (perpendicular foot) unless at an end.
        const double any = useed(rng);
        const CurvePoint local = ClosestPointNear(f, q, any);
        ASSERT_LE(local.distance, Distance(PointAt(f, any), q) + 1e-15 * size);
        ASSERT_NEAR(Distance(PointAt(f, local.parameter), q), local.distance, 1e-12 * (1 + size));
        if (local.parameter > 0.0 && local.parameter < 1.0) {
          // g'(t) / 2 = (C - q)·C' vanishes (also at a cusp, where C' = 0).
          const Vec2 d = DerivativeAt(f, local.parameter);
          ASSERT_NEAR(Dot(local.point - q, d), 0.0, 1e-8 * (1 + size) * (1 + Length(f)));
        }
      }
    }
  }
}

TEST(ClosestPointNearTest, LinesAndArcsAreGlobalForAnySeed) {
  Feature arc;
  arc.kind = FeatureKind::kArc;
  arc.center = {1, 1};
  arc.radius = 2.0;
  arc.start_angle = 0.2;
  arc.sweep_angle = -3.0;
  Feature line;
  line.kind = FeatureKind::kLine;
  line.a = {0, 0};
  line.b = {2, 1};
  for (const Vec2 q : {Vec2{0, 0}, Vec2{3, -2}, Vec2{-5, 1}, Vec2{1, 1}}) {
    for (double seed : {0.0, 0.3, 1.0}) {
      EXPECT_EQ(ClosestPointNear(arc, q, seed).distance, ClosestPoint(arc, q).distance);
      EXPECT_EQ(ClosestPointNear(line, q, seed).distance, ClosestPoint(line, q).distance);
    }
  }
}

// ---------------------------------------------------------------------------
// Derivatives, lengths, boxes.

TEST(DerivativeTest, MatchesCentralDifferences) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const Interval dom = ParameterDomain(c.segment);
    const double w = dom.end - dom.begin;
    const double h = 1e-6 * w;
    const std::vector<double> breaks = Breakpoints(c.segment);
    int checked = 0;
    for (int k = 0; k < 50; ++k) {
      const double t = dom.begin + w * (k + 0.37) / 50.0;
      bool near_break = false;
      for (double b : breaks) near_break |= std::abs(t - b) < 2 * h;
      if (near_break) continue;
      const Vec2 fd = (PointAt(c.segment, t + h) - PointAt(c.segment, t - h)) / (2 * h);
      const Vec2 d = DerivativeAt(c.segment, t);
      const double scale = Norm(d) + SegmentSize(c.segment) / w;
      ASSERT_NEAR(Distance(fd, d), 0.0, 1e-6 * scale) << "t = " << t;
      ++checked;
    }
    EXPECT_GT(checked, 40);
  }
}

TEST(DerivativeTest, FeatureDerivativesMatchCentralDifferences) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      for (int k = 1; k < 20; ++k) {
        const double t = k / 20.0, h = 1e-6;
        const Vec2 fd = (PointAt(f, t + h) - PointAt(f, t - h)) / (2 * h);
        const Vec2 d = DerivativeAt(f, t);
        ASSERT_NEAR(Distance(fd, d), 0.0, 1e-6 * (Norm(d) + Length(f)));
        if (Norm(d) > 1e-6) {
          ASSERT_NEAR(Distance(TangentAt(f, t), Normalized(d)), 0.0, 1e-12);
        }
      }
    }
  }
}

TEST(DerivativeTest, PolylineJointUsesThePieceThatStarts) {
  const Polyline pl{{{0, 0}, {2, 0}, {2, 3}}, {}};
  EXPECT_EQ(DerivativeAt(pl, 1.0), (Vec2{0, 3}));
  EXPECT_EQ(DerivativeAt(pl, 0.999), (Vec2{2, 0}));
  EXPECT_EQ(DerivativeAt(pl, 2.0), (Vec2{0, 3}));  // the end: the last piece
}

TEST(TangentTest, LimitDirectionWhereTheDerivativeVanishes) {
  Feature f = Decompose(CubicBezier{{0, 0}, {0, 0}, {3, 4}, {6, 0}}, 0)[0];
  EXPECT_NEAR(Distance(TangentAt(f, 0.0), Vec2{0.6, 0.8}), 0.0, 1e-12);
  // p2 == p3: the curve arrives along p3 - p1.
  Feature g = Decompose(CubicBezier{{0, 0}, {3, 4}, {6, 0}, {6, 0}}, 0)[0];
  EXPECT_NEAR(Distance(TangentAt(g, 1.0), Vec2{0.6, -0.8}), 0.0, 1e-12);
  // The cusp of (0,0),(1,1),(0,1),(1,0) at t = 1/2: the curve leaves it
  // downwards (C'' = (0, -6) there).
  Feature cusp = Decompose(CubicBezier{{0, 0}, {1, 1}, {0, 1}, {1, 0}}, 0)[0];
  EXPECT_NEAR(Distance(TangentAt(cusp, 0.5), Vec2{0.0, -1.0}), 0.0, 1e-6);
  // Arcs: clockwise arcs run clockwise.
  Feature arc = Decompose(Arc{{0, 0}, 1.0, 0.0, -1.0}, 0)[0];
  EXPECT_NEAR(Distance(TangentAt(arc, 0.0), Vec2{0, -1}), 0.0, 1e-15);
}

TEST(LengthTest, MatchesDensePolyline) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const std::vector<double> ts = DenseParameters(c.segment, 200000);
    double poly = 0.0;
    for (size_t i = 1; i < ts.size(); ++i) {
      poly += Distance(PointAt(c.segment, ts[i - 1]), PointAt(c.segment, ts[i]));
    }
    const double len = Length(c.segment);
    EXPECT_NEAR(len, poly, 1e-7 * len);
    EXPECT_GE(len, poly * (1 - 1e-11));  // a chord polygon is never longer
  }
}

TEST(LengthTest, AnalyticValues) {
  EXPECT_NEAR(Length(Segment{CircleNurbs({3, 4}, 2.0)}), 4 * kPi, 1e-12 * 4 * kPi);
  EXPECT_NEAR(Length(Segment{QuarterCircleNurbs({0, 0}, 4.0)}), 2 * kPi, 1e-12 * 2 * kPi);
  EXPECT_DOUBLE_EQ(Length(Arc{{0, 0}, 2.0, 1.0, -3.0}), 6.0);
  EXPECT_NEAR(Length(Polyline{{{0, 0}, {2, 0}}, {1.0}}), kPi, 1e-14);
  // A straight cubic with uniform speed: length = chord.
  EXPECT_NEAR(Length(CubicBezier{{0, 0}, {1, 0}, {2, 0}, {3, 0}}), 3.0, 1e-13);
}

TEST(BoundingBoxTest, ContainsDenseSamplesAndIsTight) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const Box box = BoundingBox(c.segment);
    const double size = SegmentSize(c.segment);
    Box samples;
    for (double t : DenseParameters(c.segment, 100000)) {
      const Vec2 p = PointAt(c.segment, t);
      ASSERT_TRUE(box.Inflated(1e-12 * size).Contains(p)) << t;
      samples.Extend(p);
    }
    EXPECT_NEAR(box.min.x, samples.min.x, 1e-8 * size);
    EXPECT_NEAR(box.min.y, samples.min.y, 1e-8 * size);
    EXPECT_NEAR(box.max.x, samples.max.x, 1e-8 * size);
    EXPECT_NEAR(box.max.y, samples.max.y, 1e-8 * size);
  }
}

TEST(BoundingBoxTest, AnalyticArcAndCircle) {
  const Box quarter = BoundingBox(Arc{{1, 1}, 2.0, 0.1, kPi});
  // From angle 0.1 through pi + 0.1: reaches the top (pi/2) only.
  EXPECT_NEAR(quarter.max.y, 3.0, 1e-15);
  EXPECT_NEAR(quarter.min.x, -1.0, 1e-15);
  EXPECT_NEAR(quarter.max.x, 1 + 2 * std::cos(0.1), 1e-15);
  EXPECT_NEAR(quarter.min.y, 1 + 2 * std::sin(kPi + 0.1), 1e-15);
  const Box circle = BoundingBox(Segment{CircleNurbs({1, -1}, 3.0)});
  EXPECT_NEAR(circle.min.x, -2.0, 1e-9);
  EXPECT_NEAR(circle.max.x, 4.0, 1e-9);
  EXPECT_NEAR(circle.min.y, -4.0, 1e-9);
  EXPECT_NEAR(circle.max.y, 2.0, 1e-9);
}

// ---------------------------------------------------------------------------
// Decompose.

TEST(DecomposeTest, ReproducesTheSegmentAtMappedParameters) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const std::vector<Feature> fs = Decompose(c.segment, 7);
    ASSERT_FALSE(fs.empty());
    const double size = SegmentSize(c.segment);
    const Interval dom = ParameterDomain(c.segment);
    EXPECT_DOUBLE_EQ(fs.front().source_begin, dom.begin);
    EXPECT_DOUBLE_EQ(fs.back().source_end, dom.end);
    for (size_t i = 0; i < fs.size(); ++i) {
      const Feature& f = fs[i];
      EXPECT_EQ(f.segment_index, 7u);
      if (i > 0) {
        EXPECT_DOUBLE_EQ(f.source_begin, fs[i - 1].source_end);
        EXPECT_NEAR(Distance(StartPoint(f), EndPoint(fs[i - 1])), 0.0, 1e-12 * size);
      }
      if (f.kind == FeatureKind::kBezier) {
        ASSERT_EQ(f.points.size(), size_t(f.degree) + 1);
        ASSERT_EQ(f.weights.size(), f.points.size());
        for (double w : f.weights) EXPECT_GT(w, 0.0);
      }
      for (int k = 0; k <= 20; ++k) {
        const double t = k / 20.0;
        ASSERT_NEAR(Distance(PointAt(f, t), PointAt(c.segment, ToSourceParameter(f, t))), 0.0,
                    1e-12 * size)
            << "feature " << i << " t " << t;
      }
    }
  }
}

TEST(DecomposeTest, FeatureCounts) {
  EXPECT_EQ(Decompose(Line{{0, 0}, {1, 0}}, 0).size(), 1u);
  EXPECT_EQ(Decompose(Arc{{0, 0}, 1, 0, 1}, 0)[0].kind, FeatureKind::kArc);
  EXPECT_EQ(Decompose(Segment{CircleNurbs({0, 0}, 1)}, 0).size(), 4u);
  EXPECT_EQ(Decompose(Segment{RandomNurbs(3, 8, true, 1)}, 0).size(), 5u);  // 8 - 3 spans
  const std::vector<Feature> pl =
      Decompose(Polyline{{{0, 0}, {1, 0}, {2, 1}, {2, 3}}, {0.0, 0.3}}, 0);
  ASSERT_EQ(pl.size(), 3u);
  EXPECT_EQ(pl[0].kind, FeatureKind::kLine);
  EXPECT_EQ(pl[1].kind, FeatureKind::kArc);
  EXPECT_EQ(pl[2].kind, FeatureKind::kLine);  // missing bulge: straight
}

TEST(DecomposeTest, HighDegreeNurbs) {
  for (int d = 6; d <= 10; ++d) {
    const Nurbs n = RandomNurbs(d, d + 3, true, 900 + d);
    const Segment s = n;
    ASSERT_EQ(FindDefect(s, 1e-3), std::nullopt);
    for (const Feature& f : Decompose(s, 0)) {
      for (int k = 0; k <= 10; ++k) {
        ASSERT_NEAR(Distance(PointAt(f, k / 10.0), PointAt(s, ToSourceParameter(f, k / 10.0))), 0.0,
                    1e-10);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Exact circles and bulges.

TEST(NurbsCircleTest, EveryPointIsAtTheRadius) {
  const Vec2 c{1.0, -2.0};
  for (const Segment& s : {Segment{CircleNurbs(c, 2.5)}, Segment{QuarterCircleNurbs(c, 2.5)}}) {
    const Interval dom = ParameterDomain(s);
    for (int i = 0; i <= 1000; ++i) {
      const double t = dom.begin + (dom.end - dom.begin) * i / 1000.0;
      ASSERT_NEAR(Distance(PointAt(s, t), c), 2.5, 1e-14 * 2.5);
    }
    for (const Feature& f : Decompose(s, 0)) {
      for (int i = 0; i <= 100; ++i) ASSERT_NEAR(Distance(PointAt(f, i / 100.0), c), 2.5, 4e-15);
    }
    // Closest point from outside and inside: |q - c| - r.
    const Vec2 out = c + Vec2{3.0, 4.0};
    const Vec2 in = c + Vec2{0.3, 0.4};
    EXPECT_NEAR(ClosestPoint(s, out).distance, 2.5, 1e-12);
    EXPECT_NEAR(ClosestPoint(s, in).distance, 2.0, 1e-12);
  }
}

TEST(BulgeTest, SemicirclesAndSigns) {
  // Bulge 1: a counter-clockwise semicircle from (0,0) to (2,0) about (1,0),
  // passing below the chord; bulge -1 passes above.
  const Polyline ccw{{{0, 0}, {2, 0}}, {1.0}};
  const Polyline cw{{{0, 0}, {2, 0}}, {-1.0}};
  EXPECT_NEAR(Distance(PointAt(ccw, 0.5), Vec2{1, -1}), 0.0, 1e-15);
  EXPECT_NEAR(Distance(PointAt(cw, 0.5), Vec2{1, 1}), 0.0, 1e-15);
  const Feature f = Decompose(ccw, 0)[0];
  ASSERT_EQ(f.kind, FeatureKind::kArc);
  EXPECT_NEAR(f.radius, 1.0, 1e-15);
  EXPECT_NEAR(f.sweep_angle, kPi, 1e-15);
  EXPECT_NEAR(Distance(f.center, Vec2{1, 0}), 0.0, 1e-15);
  EXPECT_NEAR(Decompose(cw, 0)[0].sweep_angle, -kPi, 1e-15);
  // A general bulge: sweep = 4 atan(b), ends on the points, constant radius.
  const Polyline pl{{{1, 1}, {4, 2}}, {-0.4}};
  const Feature g = Decompose(pl, 0)[0];
  EXPECT_NEAR(g.sweep_angle, 4 * std::atan(-0.4), 1e-15);
  EXPECT_NEAR(Distance(StartPoint(g), Vec2{1, 1}), 0.0, 1e-14);
  EXPECT_NEAR(Distance(EndPoint(g), Vec2{4, 2}), 0.0, 1e-14);
  for (int i = 0; i <= 10; ++i) {
    EXPECT_NEAR(Distance(PointAt(pl, i / 10.0), g.center), g.radius, 1e-14);
  }
  // Bulge < 0 (clockwise) bends to the left of the chord direction.
  EXPECT_GT(Cross(Vec2{3, 1}, PointAt(pl, 0.5) - Vec2{1, 1}), 0.0);
  EXPECT_NEAR(Length(pl), g.radius * std::abs(g.sweep_angle), 1e-14);
}

TEST(BulgeTest, ClosestPointOnSemicircleFromItsCentre) {
  const Polyline pl{{{0, 0}, {2, 0}}, {1.0}};
  // The semicircle runs below the chord: from above, the ends are nearest.
  EXPECT_NEAR(ClosestPoint(pl, {1, 0}).distance, 1.0, 1e-15);
  EXPECT_NEAR(ClosestPoint(pl, {1, -2}).distance, 1.0, 1e-15);
  EXPECT_NEAR(ClosestPoint(pl, {1, 2}).distance, std::sqrt(5.0), 1e-15);
  // (2.5, -0.5) projects radially inside the lower half: sqrt(1.5^2 + 0.5^2) - 1.
  EXPECT_NEAR(ClosestPoint(pl, {2.5, -0.5}).distance, std::sqrt(2.5) - 1.0, 1e-15);
}

// ---------------------------------------------------------------------------
// Reversed.

TEST(ReversedTest, SameCurveTheOtherWay) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    const Segment r = Reversed(c.segment);
    const Interval d = ParameterDomain(c.segment), dr = ParameterDomain(r);
    EXPECT_DOUBLE_EQ(d.begin, dr.begin);
    EXPECT_DOUBLE_EQ(d.end, dr.end);
    for (int i = 0; i <= 40; ++i) {
      const double t = d.begin + (d.end - d.begin) * i / 40.0;
      ASSERT_NEAR(Distance(PointAt(c.segment, t), PointAt(r, d.begin + d.end - t)), 0.0,
                  1e-12 * SegmentSize(c.segment));
    }
    EXPECT_NEAR(Length(r), Length(c.segment), 1e-12 * Length(c.segment));
  }
}

// ---------------------------------------------------------------------------
// SampleParameters.

TEST(SampleParametersTest, StepsAreAtMostMaxStep) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      const double len = Length(f);
      for (double step : {len / 3.7, len / 50.0, 2.0 * len}) {
        const std::vector<double> ts = SampleParameters(f, step);
        ASSERT_GE(ts.size(), 2u);
        EXPECT_EQ(ts.front(), 0.0);
        EXPECT_EQ(ts.back(), 1.0);
        EXPECT_LE(ts.size() - 1, size_t(std::ceil(len / step)) + 1);
        double total = 0.0;
        for (size_t i = 1; i < ts.size(); ++i) {
          ASSERT_LT(ts[i - 1], ts[i]);
          // Arc length of the step by a fine polyline (a lower bound within 1e-9).
          double gap = 0.0;
          Vec2 prev = PointAt(f, ts[i - 1]);
          for (int k = 1; k <= 2000; ++k) {
            const Vec2 p = PointAt(f, ts[i - 1] + (ts[i] - ts[i - 1]) * k / 2000.0);
            gap += Distance(prev, p);
            prev = p;
          }
          ASSERT_LE(gap, step * (1 + 1e-9));
          total += gap;
        }
        EXPECT_NEAR(total, len, 1e-5 * len);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// FindDefect: one test per rule.

void ExpectDefect(const Segment& s, const std::string& field, double min_length = 1e-3) {
  const std::optional<SegmentDefect> d = FindDefect(s, min_length);
  ASSERT_TRUE(d.has_value()) << "expected a defect at " << field;
  EXPECT_EQ(d->field, field) << d->message;
  EXPECT_FALSE(d->message.empty());
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(FindDefectTest, UsableSegmentsHaveNone) {
  for (const NamedSegment& c : AllCurves()) {
    EXPECT_EQ(FindDefect(c.segment, 1e-3), std::nullopt) << c.name;
  }
  EXPECT_EQ(FindDefect(Arc{{0, 0}, 1.0, 0.0, -2 * kPi}, 1e-3), std::nullopt);
}

TEST(FindDefectTest, Line) {
  ExpectDefect(Line{{1, 1}, {1, 1}}, "line.end");
  ExpectDefect(Line{{1, 1}, {1, 1}}, "line.end", 0.0);  // zero length even with no tolerance
  ExpectDefect(Line{{1, 1}, {1.0005, 1}}, "line.end");  // shorter than the tolerance
  ExpectDefect(Line{{kNaN, 1}, {2, 1}}, "line.start");
  ExpectDefect(Line{{0, 1}, {2, kInf}}, "line.end");
}

TEST(FindDefectTest, Arc) {
  ExpectDefect(Arc{{0, 0}, 0.0, 0.0, 1.0}, "arc.radius");
  ExpectDefect(Arc{{0, 0}, -1.0, 0.0, 1.0}, "arc.radius");
  ExpectDefect(Arc{{0, 0}, 1e-4, 0.0, 1.0}, "arc.radius");  // below the tolerance
  ExpectDefect(Arc{{0, 0}, 1.0, 0.0, 0.0}, "arc.sweep_angle");
  ExpectDefect(Arc{{0, 0}, 1.0, 0.0, 2 * kPi + 1e-6}, "arc.sweep_angle");
  ExpectDefect(Arc{{0, 0}, 1.0, 0.0, -7.0}, "arc.sweep_angle");
  ExpectDefect(Arc{{0, 0}, 1.0, 0.0, 1e-4}, "arc.sweep_angle");  // length 1e-4 < tolerance
  ExpectDefect(Arc{{kNaN, 0}, 1.0, 0.0, 1.0}, "arc.center");
  ExpectDefect(Arc{{0, 0}, kInf, 0.0, 1.0}, "arc.radius");
  ExpectDefect(Arc{{0, 0}, 1.0, kNaN, 1.0}, "arc.start_angle");
  ExpectDefect(Arc{{0, 0}, 1.0, 0.0, kInf}, "arc.sweep_angle");
}

TEST(FindDefectTest, Cubic) {
  ExpectDefect(CubicBezier{{1, 1}, {1, 1}, {1, 1}, {1, 1}}, "cubic");
  ExpectDefect(CubicBezier{{1, 1}, {1, 1.0001}, {1, 1}, {1.0001, 1}}, "cubic");
  ExpectDefect(CubicBezier{{0, 0}, {1, kNaN}, {2, 0}, {3, 0}}, "cubic.p1");
  ExpectDefect(CubicBezier{{0, 0}, {1, 0}, {2, 0}, {kInf, 0}}, "cubic.p3");
  // p0 == p3 with handles out: a closed teardrop, usable.
  EXPECT_EQ(FindDefect(CubicBezier{{0, 0}, {1, 1}, {-1, 1}, {0, 0}}, 1e-3), std::nullopt);
}

TEST(FindDefectTest, Nurbs) {
  const Nurbs good = RandomNurbs(3, 7, true, 5);
  ASSERT_EQ(FindDefect(good, 1e-3), std::nullopt);
  Nurbs n = good;
  n.degree = 0;
  ExpectDefect(n, "nurbs.degree");
  n.degree = 11;
  ExpectDefect(n, "nurbs.degree");
  n = good;
  n.control_points.resize(3);  // degree 3 needs 4
  ExpectDefect(n, "nurbs.control_points");
  n = good;
  n.knots.pop_back();
  ExpectDefect(n, "nurbs.knots");
  n = good;
  n.knots[5] = n.knots[4] - 0.1;
  ExpectDefect(n, "nurbs.knots[5]");
  n = good;
  for (double& k : n.knots) k = 1.0;  // empty domain
  ExpectDefect(n, "nurbs.knots");
  n = good;
  n.weights.pop_back();
  ExpectDefect(n, "nurbs.weights");
  n = good;
  n.weights[2] = 0.0;
  ExpectDefect(n, "nurbs.weights[2]");
  n.weights[2] = -1.0;
  ExpectDefect(n, "nurbs.weights[2]");
  n = good;
  n.weights[4] = kNaN;
  ExpectDefect(n, "nurbs.weights[4]");
  n = good;
  n.knots[6] = kInf;
  ExpectDefect(n, "nurbs.knots[6]");
  n = good;
  n.control_points[3].y = kNaN;
  ExpectDefect(n, "nurbs.control_points[3]");
  n = good;
  n.weights.clear();  // no weights: all 1, usable
  EXPECT_EQ(FindDefect(n, 1e-3), std::nullopt);
  // Interior knot of multiplicity degree + 1: the curve would break.
  n = good;
  n.control_points.push_back({1, 9});
  n.weights.push_back(1.0);
  n.knots = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};
  ExpectDefect(n, "nurbs.knots[4]");
  // Multiplicity degree + 1 at the domain's end is fine (the rest is unused).
  n = good;
  n.knots = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2};
  EXPECT_EQ(FindDefect(n, 1e-3), std::nullopt);
  // All control points equal: collapsed.
  n = good;
  for (Vec2& p : n.control_points) p = {2, 2};
  ExpectDefect(n, "nurbs.control_points");
}

TEST(FindDefectTest, Polyline) {
  ExpectDefect(Polyline{{{0, 0}}, {}}, "polyline.points");
  ExpectDefect(Polyline{{}, {}}, "polyline.points");
  ExpectDefect(Polyline{{{0, 0}, {1, 0}, {kNaN, 1}}, {}}, "polyline.points[2]");
  ExpectDefect(Polyline{{{0, 0}, {1, 0}, {1, 1}}, {0.0, 0.5, 0.1}}, "polyline.bulges");
  ExpectDefect(Polyline{{{0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}}, {0.0, 0.1, 0.2, kInf}},
               "polyline.bulges[3]");
  ExpectDefect(Polyline{{{0, 0}, {1, 0}, {1, 0}, {2, 1}}, {}}, "polyline.points[2]");
  ExpectDefect(Polyline{{{0, 0}, {1, 0}, {1.0002, 0}}, {0.0, 1.0}}, "polyline.points[2]");
  EXPECT_EQ(FindDefect(Polyline{{{0, 0}, {1, 0}, {1, 1}}, {-1.0}}, 1e-3), std::nullopt);
}

// ---------------------------------------------------------------------------
// Internal helpers used by pocket.cc.

TEST(FlattenTest, ChordsStayWithinDeviation) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      std::vector<Vec2> pts;
      geometry_internal::FlattenFeature(f, 1e-3, 1 << 14, &pts);
      ASSERT_GE(pts.size(), 2u);
      EXPECT_EQ(pts.front(), StartPoint(f));
      EXPECT_EQ(pts.back(), EndPoint(f));
      // Every curve sample is within the deviation of the polyline.
      for (int k = 0; k <= 500; ++k) {
        const Vec2 p = PointAt(f, k / 500.0);
        double best = std::numeric_limits<double>::infinity();
        for (size_t i = 1; i < pts.size(); ++i) {
          best = std::min(best, ClosestPointOnLine(pts[i - 1], pts[i], p).distance);
        }
        ASSERT_LE(best, 1e-3 * (1 + 1e-9));
      }
    }
  }
}

TEST(FlattenTest, EstimateBoundsTheChordCount) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      for (double dev : {1e-2, 1e-4, 1e-6}) {
        std::vector<Vec2> pts;
        geometry_internal::FlattenFeature(f, dev, 1 << 14, &pts);
        const int actual = static_cast<int>(pts.size()) - 1;
        const int estimate = geometry_internal::EstimateChords(f, dev, 1 << 14);
        // Never much below (the chord budget relies on it), and not wildly
        // conservative (a nearly folded span may need far fewer chords
        // than its control polygon suggests).
        EXPECT_GE(4 * estimate + 2, actual) << dev;
        EXPECT_LE(estimate, 16 * actual + 16) << dev;
      }
    }
  }
}

TEST(AreaIntegralTest, ClosedCurvesGiveTheirArea) {
  double area = 0.0;
  for (const Feature& f : Decompose(Segment{CircleNurbs({5, 7}, 2.0)}, 0)) {
    area += geometry_internal::AreaIntegral(f, {1, 1});
  }
  EXPECT_NEAR(area, 4 * kPi, 1e-12 * 4 * kPi);
  // Clockwise full arc: negative.
  const Feature arc = Decompose(Arc{{3, -1}, 1.5, 0.4, -2 * kPi}, 0)[0];
  EXPECT_NEAR(geometry_internal::AreaIntegral(arc, {0, 0}), -kPi * 2.25, 1e-13);
}

TEST(CoverBoxesTest, BoxesContainTheFeature) {
  for (const NamedSegment& c : AllCurves()) {
    SCOPED_TRACE(c.name);
    for (const Feature& f : Decompose(c.segment, 0)) {
      std::vector<Box> boxes;
      geometry_internal::CoverBoxes(f, 0.3, &boxes);
      ASSERT_FALSE(boxes.empty());
      for (int k = 0; k <= 1000; ++k) {
        const Vec2 p = PointAt(f, k / 1000.0);
        bool inside = false;
        for (const Box& b : boxes) inside |= b.Inflated(1e-12).Contains(p);
        ASSERT_TRUE(inside) << k;
      }
    }
  }
}

}  // namespace
}  // namespace pocketing
