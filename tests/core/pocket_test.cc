// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Tests of core/pocket.h: one CheckPocket test per rule, and Boundary against
// analytic signed distances and brute force over every feature.

#include "core/pocket.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace pocketing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-3;

// Rect returns the rectangle [x0, x1] x [y0, y1] as four lines, counter-
// clockwise or clockwise.
Loop Rect(double x0, double y0, double x1, double y1, bool ccw = true) {
  std::vector<Vec2> v = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (!ccw) std::reverse(v.begin(), v.end());
  Loop l;
  for (size_t i = 0; i < v.size(); ++i) l.segments.push_back(Line{v[i], v[(i + 1) % v.size()]});
  return l;
}

// RectPolyline is the same rectangle as one closed polyline.
Loop RectPolyline(double x0, double y0, double x1, double y1, bool ccw = true) {
  std::vector<Vec2> v = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}};
  if (!ccw) std::reverse(v.begin(), v.end());
  Loop l;
  l.segments.push_back(Polyline{v, {}});
  return l;
}

enum class CircleForm { kArc, kTwoArcs, kBulges, kNurbs };

// Circle returns the circle of radius r about c in the given form.
Loop Circle(Vec2 c, double r, bool ccw, CircleForm form = CircleForm::kArc) {
  Loop l;
  const double s = ccw ? 1.0 : -1.0;
  switch (form) {
    case CircleForm::kArc:
      l.segments.push_back(Arc{c, r, 0.3, s * 2 * kPi});
      break;
    case CircleForm::kTwoArcs:
      l.segments.push_back(Arc{c, r, 0.0, s * kPi});
      l.segments.push_back(Arc{c, r, s * kPi, s * kPi});
      break;
    case CircleForm::kBulges:
      l.segments.push_back(Polyline{{c + Vec2{r, 0}, c - Vec2{r, 0}, c + Vec2{r, 0}}, {s, s}});
      break;
    case CircleForm::kNurbs: {
      const double h = std::sqrt(0.5);
      Nurbs n;
      n.degree = 2;
      const Vec2 pts[9] = {{1, 0},   {1, 1},  {0, 1},  {-1, 1}, {-1, 0},
                           {-1, -1}, {0, -1}, {1, -1}, {1, 0}};
      for (const Vec2& p : pts) n.control_points.push_back(c + Vec2{p.x, s * p.y} * r);
      n.weights = {1, h, 1, h, 1, h, 1, h, 1};
      n.knots = {0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4};
      l.segments.push_back(n);
      break;
    }
  }
  return l;
}

// PolygonCircle returns a regular n-gon inscribed in the circle, as lines.
Loop PolygonCircle(Vec2 c, double r, int n, bool ccw = true) {
  Loop l;
  auto at = [&](int i) {
    const double a = (ccw ? 2.0 : -2.0) * kPi * (i % n) / n;
    return c + Vec2{std::cos(a), std::sin(a)} * r;
  };
  for (int i = 0; i < n; ++i) l.segments.push_back(Line{at(i), at(i + 1)});
  return l;
}

Loop PolygonLoop(const std::vector<Vec2>& v) {
  Loop l;
  for (size_t i = 0; i < v.size(); ++i) l.segments.push_back(Line{v[i], v[(i + 1) % v.size()]});
  return l;
}

std::string Describe(const std::vector<PocketDefect>& ds) {
  std::string s;
  for (const PocketDefect& d : ds) {
    s += "[loop " + std::to_string(d.loop) + " seg " + std::to_string(d.segment) + " " + d.field +
         ": " + d.message + "]\n";
  }
  return s;
}

// ---------------------------------------------------------------------------
// CheckPocket.

TEST(CheckPocketTest, ValidPocketsHaveNoDefect) {
  for (bool ccw : {true, false}) {
    for (CircleForm form :
         {CircleForm::kArc, CircleForm::kTwoArcs, CircleForm::kBulges, CircleForm::kNurbs}) {
      Pocket p;
      p.boundary = ccw ? Rect(0, 0, 10, 10) : RectPolyline(0, 0, 10, 10, false);
      p.islands.push_back(Circle({5, 5}, 2, !ccw, form));
      p.islands.push_back(Rect(0.5, 0.5, 1.5, 1.5, ccw));
      const auto ds = CheckPocket(p, kTol);
      EXPECT_TRUE(ds.empty()) << Describe(ds);
    }
  }
  // A pocket that is a circle, and a teardrop cubic (corner at its joint).
  Pocket circle;
  circle.boundary = Circle({0, 0}, 5, true, CircleForm::kNurbs);
  EXPECT_TRUE(CheckPocket(circle, kTol).empty()) << Describe(CheckPocket(circle, kTol));
  Pocket tear;
  tear.boundary.segments.push_back(CubicBezier{{0, 0}, {4, 4}, {-4, 4}, {0, 0}});
  EXPECT_TRUE(CheckPocket(tear, kTol).empty()) << Describe(CheckPocket(tear, kTol));
}

TEST(CheckPocketTest, EmptyLoop) {
  Pocket p;
  auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 0);
  EXPECT_EQ(ds[0].segment, -1);
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Loop{});
  ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 1);
  EXPECT_EQ(ds[0].segment, -1);
}

TEST(CheckPocketTest, SegmentDefectsCarryTheirField) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.boundary.segments.insert(p.boundary.segments.begin() + 2, Line{{10, 0}, {10, 0}});
  p.islands.push_back(Circle({5, 5}, 1, false));
  std::get<Arc>(p.islands[0].segments[0]).radius = -1.0;
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 2u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 0);
  EXPECT_EQ(ds[0].segment, 2);
  EXPECT_EQ(ds[0].field, "line.end");
  EXPECT_EQ(ds[1].loop, 1);
  EXPECT_EQ(ds[1].segment, 0);
  EXPECT_EQ(ds[1].field, "arc.radius");
}

TEST(CheckPocketTest, OpenLoop) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  std::get<Line>(p.boundary.segments[2]).start = {10, 10.01};  // gap of 0.01 before segment 2
  auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 0);
  EXPECT_EQ(ds[0].segment, 2);
  // Within the tolerance the loop counts as closed.
  std::get<Line>(p.boundary.segments[2]).start = {10, 10 + 0.5 * kTol};
  ds = CheckPocket(p, kTol);
  EXPECT_TRUE(ds.empty()) << Describe(ds);
  // The closing joint (last -> first) is checked too.
  std::get<Line>(p.boundary.segments[0]).start = {0.1, 0};
  ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].segment, 0);
}

TEST(CheckPocketTest, BowTieIntersectsItself) {
  Pocket p;
  p.boundary = PolygonLoop({{0, 0}, {2, 2}, {2, 0}, {0, 2}});
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 0);
  EXPECT_EQ(ds[0].segment, 0);  // segments 0 and 2 cross
  EXPECT_NE(ds[0].message.find("segments 0 and 2"), std::string::npos) << ds[0].message;
}

TEST(CheckPocketTest, SelfLoopingBezier) {
  // This cubic crosses itself at about (1, 0.856); a line closes it.
  Pocket p;
  p.boundary.segments.push_back(CubicBezier{{0, 0}, {3, 2}, {-1, 2}, {2, 0}});
  p.boundary.segments.push_back(Line{{2, 0}, {0, 0}});
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].segment, 0);
  EXPECT_NE(ds[0].message.find("segment 0 with itself"), std::string::npos) << ds[0].message;
  // The same loop as a NURBS curve.
  Nurbs n;
  n.degree = 3;
  n.control_points = {{0, 0}, {3, 2}, {-1, 2}, {2, 0}};
  n.knots = {0, 0, 0, 0, 1, 1, 1, 1};
  p.boundary.segments[0] = n;
  EXPECT_EQ(CheckPocket(p, kTol).size(), 1u);
}

TEST(CheckPocketTest, FoldBackAtAJoint) {
  // (5,0) -> (3,0) runs back over (0,0) -> (5,0).
  Pocket p;
  p.boundary = PolygonLoop({{0, 0}, {5, 0}, {3, 0}, {3, 3}});
  const auto ds = CheckPocket(p, kTol);
  ASSERT_FALSE(ds.empty());
  EXPECT_EQ(ds[0].loop, 0);
  EXPECT_NE(ds[0].message.find("folds back"), std::string::npos) << Describe(ds);
}

TEST(CheckPocketTest, SharpCornersAreNotSelfIntersections) {
  // A 5-degree spike and a 2-degree one with long arms: valid.
  for (double degrees : {5.0, 2.0}) {
    const double a = degrees * kPi / 180;
    Pocket p;
    p.boundary = PolygonLoop({{0, 0}, {10, 0}, {10 + 20 * std::cos(a), 20 * std::sin(a)}, {0, 1}});
    const auto ds = CheckPocket(p, kTol);
    EXPECT_TRUE(ds.empty()) << degrees << "\n" << Describe(ds);
  }
}

TEST(CheckPocketTest, NarrowNeckBelowHalfTolerance) {
  // Two squares joined by a neck of width w: w < tol/2 is a self-contact of
  // non-adjacent segments; w = 2 tol is fine.
  auto pocket = [](double w) {
    Pocket p;
    p.boundary = PolygonLoop({{0, 0},
                              {4, 0},
                              {4, 2 - w / 2},
                              {6, 2 - w / 2},
                              {6, 0},
                              {10, 0},
                              {10, 4},
                              {6, 4},
                              {6, 2 + w / 2},
                              {4, 2 + w / 2},
                              {4, 4},
                              {0, 4}});
    return p;
  };
  EXPECT_TRUE(CheckPocket(pocket(2 * kTol), kTol).empty());
  const auto ds = CheckPocket(pocket(0.4 * kTol), kTol);
  ASSERT_FALSE(ds.empty());
  // The neck's walls (segments 2 and 8) face each other; the corners around
  // the neck are within tolerance/2 of the other side too.
  bool walls = false;
  for (const PocketDefect& d : ds) {
    EXPECT_EQ(d.loop, 0);
    walls |= d.message.find("within 0.0004 of itself (segments 2 and 8") != std::string::npos;
  }
  EXPECT_TRUE(walls) << Describe(ds);
}

TEST(CheckPocketTest, IslandOutsideBoundary) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Circle({20, 5}, 1, false));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 1);
  EXPECT_NE(ds[0].message.find("not inside"), std::string::npos);
  // An island around the whole boundary is outside it too.
  p.islands[0] = Rect(-5, -5, 15, 15, false);
  EXPECT_EQ(CheckPocket(p, kTol).size(), 1u);
}

TEST(CheckPocketTest, IslandCrossingBoundary) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Rect(2, 2, 3, 3));
  p.islands.push_back(Circle({10, 5}, 1, false));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 2);
  EXPECT_NE(ds[0].message.find("crosses the boundary"), std::string::npos) << ds[0].message;
}

TEST(CheckPocketTest, IslandsOverlapping) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Circle({3, 5}, 1, false));
  p.islands.push_back(Circle({4, 5}, 1, false, CircleForm::kNurbs));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 2);
  EXPECT_NE(ds[0].message.find("crosses island 0"), std::string::npos) << ds[0].message;
}

TEST(CheckPocketTest, IslandTouchingTheWall) {
  for (double gap : {0.0, 0.5 * kTol, 0.9 * kTol}) {
    Pocket p;
    p.boundary = Rect(0, 0, 10, 10);
    p.islands.push_back(Rect(2, gap, 4, 2, false));
    const auto ds = CheckPocket(p, kTol);
    ASSERT_EQ(ds.size(), 1u) << gap << "\n" << Describe(ds);
    EXPECT_EQ(ds[0].loop, 1);
  }
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Rect(2, 1.5 * kTol, 4, 2, false));
  EXPECT_TRUE(CheckPocket(p, kTol).empty()) << Describe(CheckPocket(p, kTol));
  // Two islands 0.2 tol apart touch each other.
  p.islands.push_back(Rect(4 + 0.2 * kTol, 1, 5, 2, false));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 2);
  EXPECT_NE(ds[0].message.find("comes within"), std::string::npos);
}

TEST(CheckPocketTest, IslandInsideIsland) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Circle({5, 5}, 1, false));
  p.islands.push_back(Circle({5, 5}, 3, false));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 1);
  EXPECT_NE(ds[0].message.find("lies inside island 1"), std::string::npos) << ds[0].message;
}

TEST(CheckPocketTest, DefectOrderIsStable) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(PolygonLoop({{1, 1}, {2, 2}, {2, 1}, {1, 2}}));  // bow-tie
  p.islands.push_back(Circle({20, 20}, 1, false));                     // outside
  p.islands.push_back(Loop{});                                         // empty
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 3u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, 1);  // own defects first, by loop
  EXPECT_EQ(ds[1].loop, 3);
  EXPECT_EQ(ds[2].loop, 2);  // then placement
}

TEST(CheckPocketTest, BadTolerance) {
  Pocket p;
  p.boundary = Rect(0, 0, 1, 1);
  for (double t : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    const auto ds = CheckPocket(p, t);
    ASSERT_EQ(ds.size(), 1u);
    EXPECT_EQ(ds[0].loop, -1);
  }
}

TEST(CheckPocketTest, CoordinatesBeyondTheToleranceRange) {
  // |x| up to 1e12·tolerance resolve; beyond, a pocket-level defect.
  Pocket p;
  p.boundary = Rect(1e8, 0, 1e8 + 10, 10);
  EXPECT_TRUE(CheckPocket(p, kTol).empty());
  p.boundary = Rect(2e9, 0, 2e9 + 10, 10);
  const auto ds = CheckPocket(p, kTol);
  ASSERT_EQ(ds.size(), 1u) << Describe(ds);
  EXPECT_EQ(ds[0].loop, -1);
  EXPECT_EQ(ds[0].field, "tolerance");
  // And beyond 1e100 whatever the tolerance.
  p.boundary = Rect(0, 0, 1e101, 1e101);
  EXPECT_EQ(CheckPocket(p, 1e95).size(), 1u);
}

TEST(CheckPocketTest, ThousandsOfCoincidentIslandsStopEarly) {
  // Every pair of 3000 identical islands touches: the search stops after
  // enough hits instead of measuring all 4.5 million pairs of pairs.
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  for (int i = 0; i < 3000; ++i) p.islands.push_back(Rect(2, 2, 4, 4, false));
  const auto ds = CheckPocket(p, kTol);
  ASSERT_FALSE(ds.empty());
  for (const PocketDefect& d : ds) {
    EXPECT_GE(d.loop, 2);  // island 0 has no island before it to be reported against
    EXPECT_NE(d.message.find("crosses island"), std::string::npos) << d.message;
  }
}

TEST(CheckPocketTest, HundredThousandSegmentsPass) {
  Pocket p;
  p.boundary = PolygonCircle({0, 0}, 100.0, 100000);
  // A few islands, one of them another fine polygon.
  p.islands.push_back(PolygonCircle({30, 0}, 10.0, 20000, false));
  p.islands.push_back(Circle({-30, 0}, 10.0, false));
  const auto ds = CheckPocket(p, kTol);
  EXPECT_TRUE(ds.empty()) << Describe(ds);
  // A polygon this fine is still checked: move vertex 501 back onto vertex
  // 499 and segment 500 runs back over segment 499.
  const Vec2 v499 = std::get<Line>(p.boundary.segments[499]).start;
  std::get<Line>(p.boundary.segments[500]).end = v499;
  std::get<Line>(p.boundary.segments[501]).start = v499;
  const auto bad = CheckPocket(p, kTol);
  ASSERT_FALSE(bad.empty());
  bool fold = false;
  for (const PocketDefect& d : bad) {
    EXPECT_EQ(d.loop, 0);
    fold |= d.message.find("segments 499 and 500 overlap beyond their joint") != std::string::npos;
  }
  EXPECT_TRUE(fold) << Describe(bad);
}

// ---------------------------------------------------------------------------
// Boundary.

// SquareWithHoleSdf: [0,10]^2 minus the disc of radius 2 about (5,5).
double SquareWithHoleSdf(Vec2 q) {
  const Box sq{{0, 0}, {10, 10}};
  const double d_sq =
      sq.Contains(q) ? std::min({q.x, 10 - q.x, q.y, 10 - q.y}) : -DistanceToBox(q, sq);
  const double d_c = Distance(q, {5, 5}) - 2.0;
  if (d_sq > 0 && d_c > 0) return std::min(d_sq, d_c);
  if (d_c <= 0) return -std::min(-d_c, d_sq);
  return d_sq;
}

TEST(BoundaryTest, SquareWithCircularIslandMatchesAnalyticDistance) {
  for (bool ccw : {true, false}) {
    for (CircleForm form :
         {CircleForm::kArc, CircleForm::kTwoArcs, CircleForm::kBulges, CircleForm::kNurbs}) {
      Pocket p;
      p.boundary = ccw ? Rect(0, 0, 10, 10) : RectPolyline(0, 0, 10, 10, false);
      p.islands.push_back(Circle({5, 5}, 2, !ccw, form));
      ASSERT_TRUE(CheckPocket(p, kTol).empty());
      const Boundary b = Boundary::Build(p, kTol);
      EXPECT_EQ(b.loop_count(), 2u);
      EXPECT_TRUE(b.region_on_left(0) == ccw);
      EXPECT_TRUE(b.region_on_left(1) == ccw);  // the island runs the other way
      std::mt19937 rng(17);
      std::uniform_real_distribution<double> u(-3.0, 13.0);
      for (int i = 0; i < 3000; ++i) {
        const Vec2 q{u(rng), u(rng)};
        ASSERT_NEAR(b.SignedDistance(q), SquareWithHoleSdf(q), 1e-12)
            << q.x << "," << q.y << " form " << int(form) << " ccw " << ccw;
      }
    }
  }
}

TEST(BoundaryTest, OrientationIsDetectedEitherWay) {
  for (bool outer_ccw : {true, false}) {
    for (bool island_ccw : {true, false}) {
      Pocket p;
      p.boundary = Rect(0, 0, 10, 10, outer_ccw);
      p.islands.push_back(Rect(4, 4, 6, 6, island_ccw));
      const Boundary b = Boundary::Build(p, kTol);
      EXPECT_EQ(b.region_on_left(0), outer_ccw);
      EXPECT_EQ(b.region_on_left(1), !island_ccw);
      EXPECT_NEAR(b.SignedDistance({2, 2}), 2.0, 1e-15);
      EXPECT_NEAR(b.SignedDistance({5, 5}), -1.0, 1e-15);
      EXPECT_NEAR(b.SignedDistance({5, 3.5}), 0.5, 1e-15);
      EXPECT_NEAR(b.SignedDistance({-1, 5}), -1.0, 1e-15);
      EXPECT_TRUE(b.InRegion({1, 1}));
      EXPECT_FALSE(b.InRegion({5, 5}));
      EXPECT_FALSE(b.InRegion({11, 5}));
    }
  }
}

TEST(BoundaryTest, CirclePocket) {
  for (CircleForm form :
       {CircleForm::kArc, CircleForm::kTwoArcs, CircleForm::kBulges, CircleForm::kNurbs}) {
    for (bool ccw : {true, false}) {
      Pocket p;
      p.boundary = Circle({1, 2}, 5, ccw, form);
      const Boundary b = Boundary::Build(p, kTol);
      std::mt19937 rng(3);
      std::uniform_real_distribution<double> u(-8.0, 10.0);
      for (int i = 0; i < 2000; ++i) {
        const Vec2 q{u(rng), u(rng)};
        ASSERT_NEAR(b.SignedDistance(q), 5.0 - Distance(q, {1, 2}), 1e-12);
      }
      EXPECT_NEAR(b.SignedDistance({1, 2}), 5.0, 1e-12);  // the centre
    }
  }
}

TEST(BoundaryTest, ConvexAndReflexCornersAndJoints) {
  // L shape: [0,10]^2 minus [5,10]^2; reflex corner at (5,5).
  for (bool ccw : {true, false}) {
    std::vector<Vec2> v = {{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}};
    if (!ccw) std::reverse(v.begin(), v.end());
    Pocket p;
    p.boundary = PolygonLoop(v);
    ASSERT_TRUE(CheckPocket(p, kTol).empty());
    const Boundary b = Boundary::Build(p, kTol);
    const double r2 = std::sqrt(2.0);
    // Convex corner (0,0) along its bisector, both sides.
    EXPECT_NEAR(b.SignedDistance({-1, -1}), -r2, 1e-15);
    EXPECT_NEAR(b.SignedDistance({0.5, 0.5}), 0.5, 1e-15);
    // Reflex corner (5,5): from inside the region the joint is nearest; from
    // the notch, either notch edge.
    EXPECT_NEAR(b.SignedDistance({4, 4}), r2, 1e-15);
    EXPECT_NEAR(b.SignedDistance({6, 6}), -1.0, 1e-15);
    const Vec2 in{5 - 1e-9, 5 - 1e-9}, out{5 + 1e-9, 5 + 2e-9};
    EXPECT_NEAR(b.SignedDistance(in), std::hypot(5 - in.x, 5 - in.y), 1e-24);
    EXPECT_NEAR(b.SignedDistance(out), -(out.x - 5), 1e-24);
    const Vec2 in0{-1e-9, -1e-9};
    EXPECT_NEAR(b.SignedDistance(in0), -std::hypot(in0.x, in0.y), 1e-24);
    EXPECT_NEAR(b.SignedDistance({4.9, 5.3}), 0.1, 1e-14);
    // Points exactly at joints: distance 0, not in the region.
    for (const Vec2& q : v) {
      EXPECT_EQ(b.Nearest(q).distance, 0.0);
      EXPECT_EQ(b.SignedDistance(q), 0.0);
      EXPECT_FALSE(b.InRegion(q));
    }
    // Points exactly on an edge.
    EXPECT_EQ(b.SignedDistance({3, 0}), 0.0);
  }
}

TEST(BoundaryTest, SharpCornersBetweenCurves) {
  // A lens: two arcs meeting at sharp corners (0, +-1); the region is the
  // intersection of two discs of radius 2 centred at (+-sqrt(3), 0).
  const double s3 = std::sqrt(3.0);
  const double a = kPi / 6;  // half-angle of each arc seen from its centre
  Pocket p;
  p.boundary.segments.push_back(Arc{{s3, 0}, 2.0, kPi - a, 2 * a});
  p.boundary.segments.push_back(Arc{{-s3, 0}, 2.0, -a, 2 * a});
  ASSERT_TRUE(CheckPocket(p, kTol).empty()) << Describe(CheckPocket(p, kTol));
  const Boundary b = Boundary::Build(p, kTol);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ux(-1.5, 1.5), uy(-2.5, 2.5);
  for (int i = 0; i < 3000; ++i) {
    const Vec2 q{ux(rng), uy(rng)};
    const double d1 = 2.0 - Distance(q, {s3, 0}), d2 = 2.0 - Distance(q, {-s3, 0});
    double want;
    if (d1 > 0 && d2 > 0) {
      want = std::min(d1, d2);
    } else {
      // Outside: distance to the lens = to the nearer arc, or to a corner.
      const Vec2 c1{0, 1}, c2{0, -1};
      double d = std::min(Distance(q, c1), Distance(q, c2));
      // The arc of disc 2 (right side, x >= 0) is nearest when q is seen from
      // (-s3, 0) within the arc's angle, likewise for disc 1.
      const double ang2 = std::atan2(q.y, q.x + s3), ang1 = std::atan2(q.y, q.x - s3);
      if (std::abs(ang2) <= a) d = std::min(d, std::abs(d2));
      if (std::abs(std::abs(ang1) - kPi) <= a) d = std::min(d, std::abs(d1));
      want = -d;
    }
    ASSERT_NEAR(b.SignedDistance(q), want, 1e-12) << q.x << "," << q.y;
  }
}

TEST(BoundaryTest, ThinWalls) {
  // Island 0.01 from the wall and two islands 0.005 apart.
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Rect(2, 0.01, 4, 2, false));
  p.islands.push_back(Rect(4.005, 0.5, 6, 2, false));
  ASSERT_TRUE(CheckPocket(p, kTol).empty()) << Describe(CheckPocket(p, kTol));
  const Boundary b = Boundary::Build(p, kTol);
  EXPECT_NEAR(b.SignedDistance({3, 0.004}), 0.004, 1e-15);
  EXPECT_NEAR(b.SignedDistance({3, 0.007}), 0.003, 1e-15);
  EXPECT_NEAR(b.SignedDistance({3, 0.02}), -0.01, 1e-15);
  EXPECT_NEAR(b.SignedDistance({4.002, 1}), 0.002, 1e-15);
  EXPECT_NEAR(b.SignedDistance({4.004, 1}), 0.001, 1e-15);
  EXPECT_NEAR(b.SignedDistance({4.0025, 1}), 0.0025, 1e-15);
}

// BruteNearest returns the smallest global closest-point distance over every
// feature.
double BruteNearest(const Boundary& b, Vec2 q) {
  double best = std::numeric_limits<double>::infinity();
  for (const Feature& f : b.features()) best = std::min(best, ClosestPoint(f, q).distance);
  return best;
}

Pocket MixedPocket(uint32_t seed, int islands) {
  Pocket p;
  // Boundary: a NURBS curve, a bulge polyline, an arc and lines.
  Nurbs n;
  n.degree = 3;
  n.control_points = {{0, 0}, {10, -3}, {20, 4}, {30, -2}, {40, 0}};
  n.weights = {1, 2, 0.5, 1.5, 1};
  n.knots = {0, 0, 0, 0, 0.4, 1, 1, 1, 1};
  p.boundary.segments.push_back(n);
  p.boundary.segments.push_back(Polyline{{{40, 0}, {42, 10}, {40, 20}, {40, 30}}, {0.3, -0.5}});
  p.boundary.segments.push_back(Arc{{20, 30}, 20.0, 0.0, kPi});
  p.boundary.segments.push_back(Line{{0, 30}, {0, 0}});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(3, 37), uy(3, 27), ur(0.05, 0.6);
  std::vector<std::pair<Vec2, double>> placed;
  while (static_cast<int>(placed.size()) < islands) {
    const Vec2 c{ux(rng), uy(rng)};
    const double r = ur(rng);
    bool ok = true;
    for (const auto& [pc, pr] : placed) ok &= Distance(c, pc) > r + pr + 0.1;
    if (!ok) continue;
    placed.push_back({c, r});
    switch (placed.size() % 3) {
      case 0:
        p.islands.push_back(Circle(c, r, false, CircleForm::kNurbs));
        break;
      case 1:
        p.islands.push_back(Rect(c.x - r, c.y - r / 2, c.x + r, c.y + r / 2, true));
        break;
      default: {
        Loop l;  // a drop: cubic + line
        l.segments.push_back(CubicBezier{c, c + Vec2{r, r}, c + Vec2{-r, r}, c + Vec2{0, 0.01}});
        l.segments.push_back(Line{c + Vec2{0, 0.01}, c});
        p.islands.push_back(l);
      }
    }
  }
  return p;
}

TEST(BoundaryTest, NearestAgreesWithBruteForce) {
  const Pocket p = MixedPocket(21, 60);
  ASSERT_TRUE(CheckPocket(p, kTol).empty()) << Describe(CheckPocket(p, kTol));
  const Boundary b = Boundary::Build(p, kTol);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> ux(-10, 50), uy(-15, 60), far(-1000, 1000);
  for (int i = 0; i < 4000; ++i) {
    const Vec2 q = i % 40 == 0 ? Vec2{far(rng), far(rng)} : Vec2{ux(rng), uy(rng)};
    const BoundaryPoint got = b.Nearest(q);
    const double want = BruteNearest(b, q);
    ASSERT_NEAR(got.distance, want, 1e-12 * (1 + want)) << q.x << "," << q.y;
    ASSERT_LT(got.feature, b.features().size());
    ASSERT_NEAR(Distance(PointAt(b.features()[got.feature], got.t), q), got.distance,
                1e-12 * (1 + want));
  }
}

TEST(BoundaryTest, NearestWithinIsNearestWhenItIsNearerThanTheLimit) {
  // The bounded query must give Nearest's point when that point is nearer
  // than the limit, and nothing otherwise: limits just below and just above
  // the answer, and far from it. (The spline solver stops at its tolerance,
  // ~1e-12 relative, by a path that depends on the bound, so limits within
  // that of the answer may go either way: none is tested.)
  const Pocket p = MixedPocket(21, 60);
  ASSERT_TRUE(CheckPocket(p, kTol).empty()) << Describe(CheckPocket(p, kTol));
  const Boundary b = Boundary::Build(p, kTol);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-10, 50), uy(-15, 60), scale(0.0, 3.0);
  int found = 0, none = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec2 q{ux(rng), uy(rng)};
    const BoundaryPoint want = b.Nearest(q);
    const double tol = 1e-12 * (1.0 + want.distance);
    double s = scale(rng);
    if (std::abs(s - 1.0) < 1e-6) s = 2.0;
    for (const double limit :
         {want.distance * (1.0 - 1e-6), want.distance * (1.0 + 1e-6), want.distance * s}) {
      const std::optional<BoundaryPoint> got = b.NearestWithin(q, limit);
      ASSERT_EQ(got.has_value(), want.distance < limit) << q.x << "," << q.y << " " << limit;
      if (!got) {
        ++none;
        continue;
      }
      ++found;
      // The feature may differ at a joint, where two are equally near.
      EXPECT_NEAR(got->distance, want.distance, tol);
      EXPECT_NEAR(Distance(got->point, want.point), 0.0, 1e-6);
      EXPECT_NEAR(Distance(PointAt(b.features()[got->feature], got->t), q), got->distance, tol);
    }
  }
  EXPECT_GT(found, 4000);  // both answers were exercised
  EXPECT_GT(none, 4000);
  // No limit above zero: nothing is nearer. A non-finite query: NaN, as
  // Nearest (callers asking "is anything nearer" then see an obstacle).
  EXPECT_FALSE(b.NearestWithin({1.0, 1.0}, 0.0).has_value());
  EXPECT_FALSE(b.NearestWithin({1.0, 1.0}, -1.0).has_value());
  const std::optional<BoundaryPoint> nan =
      b.NearestWithin({std::numeric_limits<double>::quiet_NaN(), 1.0}, 5.0);
  ASSERT_TRUE(nan.has_value());
  EXPECT_TRUE(std::isnan(nan->distance));
  EXPECT_TRUE(std::isnan(b.Nearest({std::numeric_limits<double>::infinity(), 1.0}).distance));
}

TEST(BoundaryTest, NearestWithinSkippingALoopIsTheNearestOfTheOthers) {
  // The same query over every loop but one: brute force over the other
  // loops' features gives the answer (or nothing within the limit).
  const Pocket p = MixedPocket(21, 60);
  ASSERT_TRUE(CheckPocket(p, kTol).empty());
  const Boundary b = Boundary::Build(p, kTol);
  ASSERT_GE(b.loop_count(), 2u);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-10, 50), uy(-15, 60), scale(0.5, 3.0);
  int found = 0, none = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec2 q{ux(rng), uy(rng)};
    const LoopId skip = static_cast<LoopId>(i % b.loop_count());
    double want = std::numeric_limits<double>::infinity();
    for (uint32_t f = 0; f < b.features().size(); ++f) {
      if (b.loop_of(f) != skip) want = std::min(want, ClosestPoint(b.features()[f], q).distance);
    }
    const double limit = want * scale(rng);
    if (std::abs(limit - want) < 1e-6 * (1 + want)) continue;
    const std::optional<BoundaryPoint> got = b.NearestWithin(q, limit, skip);
    ASSERT_EQ(got.has_value(), want < limit) << q.x << "," << q.y << " skip " << skip;
    if (!got) {
      ++none;
      continue;
    }
    ++found;
    EXPECT_NE(b.loop_of(got->feature), skip);
    EXPECT_NEAR(got->distance, want, 1e-9 * (1 + want));
  }
  EXPECT_GT(found, 1000);  // both answers were exercised
  EXPECT_GT(none, 200);
}

TEST(BoundaryTest, NearestAgreesWithBruteForceWithMixedScales) {
  // One huge square around many tiny squares: index pieces of very different
  // sizes, queries near the tiny ones and far from everything.
  Pocket p;
  p.boundary = Rect(-500, -500, 500, 500);
  for (int i = 0; i < 400; ++i) {
    const double x = (i % 20) * 0.5, y = (i / 20) * 0.5;
    p.islands.push_back(Rect(x, y, x + 0.1, y + 0.1, false));
  }
  ASSERT_TRUE(CheckPocket(p, kTol).empty());
  const Boundary b = Boundary::Build(p, kTol);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-600, 600), v(-2, 12);
  for (int i = 0; i < 1000; ++i) {
    const Vec2 q = i % 2 ? Vec2{u(rng), u(rng)} : Vec2{v(rng), v(rng)};
    ASSERT_NEAR(b.Nearest(q).distance, BruteNearest(b, q), 1e-12 * (1 + std::abs(q.x)));
  }
}

TEST(BoundaryTest, LoopStructure) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  p.islands.push_back(Circle({5, 5}, 1, false, CircleForm::kNurbs));  // 4 spans
  p.islands.push_back(RectPolyline(1, 1, 2, 2, false));               // 4 pieces
  const Boundary b = Boundary::Build(p, kTol);
  ASSERT_EQ(b.loop_count(), 3u);
  EXPECT_EQ(b.features().size(), 12u);
  EXPECT_EQ(b.LoopFeatures(0), (std::pair<uint32_t, uint32_t>{0, 4}));
  EXPECT_EQ(b.LoopFeatures(1), (std::pair<uint32_t, uint32_t>{4, 8}));
  EXPECT_EQ(b.LoopFeatures(2), (std::pair<uint32_t, uint32_t>{8, 12}));
  for (uint32_t f = 0; f < 12; ++f) {
    const auto [begin, end] = b.LoopFeatures(b.loop_of(f));
    EXPECT_GE(f, begin);
    EXPECT_LT(f, end);
    const uint32_t next = b.NextFeature(f);
    EXPECT_EQ(b.PreviousFeature(next), f);
    EXPECT_EQ(next, f + 1 == end ? begin : f + 1);
    // Consecutive features meet.
    EXPECT_NEAR(Distance(EndPoint(b.features()[f]), StartPoint(b.features()[next])), 0.0, 1e-12);
  }
  EXPECT_EQ(b.features()[9].segment_index, 0u);
  EXPECT_EQ(b.bounds().min, (Vec2{0, 0}));
  EXPECT_EQ(b.bounds().max, (Vec2{10, 10}));
  const Boundary empty;
  EXPECT_EQ(empty.loop_count(), 0u);
}

TEST(BoundaryTest, JointsWithinToleranceAreJoined) {
  Pocket p;
  p.boundary = Rect(0, 0, 10, 10);
  std::get<Line>(p.boundary.segments[1]).start = {10, 0.0004};
  ASSERT_TRUE(CheckPocket(p, kTol).empty());
  const Boundary b = Boundary::Build(p, kTol);
  for (uint32_t f = 0; f < 4; ++f) {
    EXPECT_EQ(EndPoint(b.features()[f]), StartPoint(b.features()[b.NextFeature(f)]));
  }
  EXPECT_TRUE(b.InRegion({9.99, 0.01}));
}

TEST(BoundaryTest, FinePolygonPocket) {
  Pocket p;
  p.boundary = PolygonCircle({0, 0}, 100.0, 100000);
  const Boundary b = Boundary::Build(p, kTol);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-110, 110);
  const double apothem = 100.0 * std::cos(kPi / 100000);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 q{u(rng), u(rng)};
    const double r = Norm(q);
    // Between the inscribed and circumscribed circles of the polygon.
    const double d = b.SignedDistance(q);
    ASSERT_LE(d, 100.0 - r + 1e-9);
    ASSERT_GE(d, apothem - r - 1e-9);
  }
}

}  // namespace
}  // namespace pocketing
