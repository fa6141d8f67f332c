// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// RefineLevel on pockets with splines (docs/design/certified_topology.md,
// "Splines"): loop counts against an independent reference (a raster of the
// distance to a dense polyline of the curves, computed here), every point on
// the true offset, a level at a pinch refused, and the demo's plate.

#include "core/internal/topology_refine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "client/svg_input.h"
#include "core/geometry.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "core/vec2.h"
#include "server/convert.h"

namespace pocketing::internal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTolerance = 1e-3;

// BezierCircle: radius r about the origin in `spans` cubic spans, the
// standard approximation (inner control points at 4/3·tan(pi/(2·spans))·r
// along the tangents; kappa = 0.5523 for 4 spans). Its radius is >= r, equal
// at the spans' ends (one at (r, 0)).
Loop BezierCircle(double r, int spans) {
  const double k = 4.0 / 3.0 * std::tan(kPi / (2.0 * spans));
  Loop loop;
  for (int i = 0; i < spans; ++i) {
    const double a0 = 2.0 * kPi * i / spans, a1 = 2.0 * kPi * (i + 1) / spans;
    const Vec2 p0{r * std::cos(a0), r * std::sin(a0)};
    const Vec2 p3{r * std::cos(a1), r * std::sin(a1)};
    const Vec2 t0{-std::sin(a0), std::cos(a0)}, t1{-std::sin(a1), std::cos(a1)};
    loop.segments.push_back(CubicBezier{p0, p0 + t0 * (k * r), p3 - t1 * (k * r), p3});
  }
  return loop;
}

// Stadium island: the points within 8 of the segment (12, 0) -> (20, 0),
// two lines and two arcs. Its point farthest from the origin is (28, 0),
// uniquely, and its nearest to the pocket's left wall is (4, 0).
Loop Stadium() {
  Loop loop;
  loop.segments.push_back(Line{{12, -8}, {20, -8}});
  loop.segments.push_back(Arc{{20, 0}, 8, -kPi / 2.0, kPi});
  loop.segments.push_back(Line{{20, 8}, {12, 8}});
  loop.segments.push_back(Arc{{12, 0}, 8, kPi / 2.0, kPi});
  return loop;
}

Pocket SplinePocket(int spans) {
  Pocket p;
  p.boundary = BezierCircle(50, spans);
  p.islands.push_back(Stadium());
  return p;
}

// The reference: the curves as dense polylines (de Casteljau, here), the
// distance to them by brute force near the query's angle (the outer curve
// is star-shaped about the origin and within 0.02 of the circle of radius
// 50, so a nearest point is within 0.3 rad of the query's angle when the
// query is at least 5 from the origin), the stadium's distance in closed
// form.
struct Reference {
  std::vector<Vec2> outer;  // closed, in angle order
  double Distance(Vec2 x) const {
    const double sx = std::max({0.0, 12.0 - x.x, x.x - 20.0});
    const double island = std::hypot(sx, x.y) - 8.0;
    if (island <= 0.0 || std::hypot(x.x, x.y) >= 50.0) return -1.0;
    const int n = static_cast<int>(outer.size());
    double best = 1e300;
    if (std::hypot(x.x, x.y) < 5.0) {
      for (const Vec2& p : outer) best = std::min(best, SquaredNorm(p - x));
    } else {
      double a = std::atan2(x.y, x.x);
      if (a < 0) a += 2.0 * kPi;
      const int mid = static_cast<int>(a / (2.0 * kPi) * n);
      const int w = static_cast<int>(0.3 / (2.0 * kPi) * n);
      for (int k = mid - w; k <= mid + w; ++k) {
        const Vec2 p = outer[((k % n) + n) % n], q = outer[(((k + 1) % n) + n) % n];
        best = std::min(best, std::pow(ClosestPointOnLine(p, q, x).distance, 2));
      }
    }
    return std::min(std::sqrt(best), island);
  }
};

Reference MakeReference(const Pocket& pocket) {
  Reference ref;
  for (const Segment& s : pocket.boundary.segments) {
    const CubicBezier& c = std::get<CubicBezier>(s);
    constexpr int kSamples = 4000;  // chords ~0.02: sagitta ~1e-6
    for (int i = 0; i < kSamples; ++i) {
      const double t = static_cast<double>(i) / kSamples, u = 1.0 - t;
      ref.outer.push_back(c.p0 * (u * u * u) + c.p1 * (3 * u * u * t) + c.p2 * (3 * u * t * t) +
                          c.p3 * (t * t * t));
    }
  }
  return ref;
}

// RasterLoops counts the boundary curves of A = {d >= level} on a raster of
// step `step` over [-52, 52]^2: components of A (8-connected) plus
// components of its complement (4-connected, the unbounded one included)
// minus 1.
int RasterLoops(const std::vector<double>& field, int n, double level) {
  std::vector<int> label(field.size(), -1);
  int components = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const bool in = pass == 0;
    for (int start = 0; start < n * n; ++start) {
      if (label[start] >= 0 || (field[start] >= level) != in) continue;
      ++components;
      std::vector<int> stack = {start};
      label[start] = components;
      while (!stack.empty()) {
        const int at = stack.back();
        stack.pop_back();
        const int i = at % n, j = at / n;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            if ((di == 0 && dj == 0) || (!in && di != 0 && dj != 0)) continue;
            const int a = i + di, b = j + dj;
            if (a < 0 || b < 0 || a >= n || b >= n) continue;
            const int k = b * n + a;
            if (label[k] >= 0 || (field[k] >= level) != in) continue;
            label[k] = components;
            stack.push_back(k);
          }
        }
      }
    }
  }
  return components - 1;
}

TEST(TopologyRefineSplineTest, CircleOfBeziersWithIslandHasTheReferencesLoops) {
  for (int spans : {4, 8}) {
    const Pocket pocket = SplinePocket(spans);
    const Boundary boundary = Boundary::Build(pocket, kTolerance);
    const Reference ref = MakeReference(pocket);
    constexpr double kStep = 0.25;
    const int n = static_cast<int>(104.0 / kStep) + 1;
    std::vector<double> field(static_cast<size_t>(n) * n);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i)
        field[j * n + i] = ref.Distance({-52 + i * kStep, -52 + j * kStep});
    }
    const Box box{{-52, -52}, {52, 52}};
    RefineLimits limits;
    limits.min_cell = limits.chord_tolerance = kTolerance;
    // 11 is the pinch: (39, 0) is 11 from the island's (28, 0) and from the
    // spline's (50, 0) (the spline's radius is >= 50, so that is its point
    // nearest to (39, 0)); the peak is 27, at (-23, 0).
    struct Case {
      double level;
      int loops;
    };
    int raster_compared = 0;
    for (const Case& c : {Case{3.0, 2}, Case{10.7, 2}, Case{11.3, 1}, Case{25.0, 1}}) {
      const std::string what =
          "spans " + std::to_string(spans) + " level " + std::to_string(c.level);
      // The raster's count, where it is stable 0.1 either side (just above
      // the pinch the superlevel set's horns end in tips thinner than the
      // raster, which it sees as specks), must be the analytic one.
      const int raster = RasterLoops(field, n, c.level);
      if (raster == RasterLoops(field, n, c.level - 0.1) &&
          raster == RasterLoops(field, n, c.level + 0.1)) {
        ++raster_compared;
        EXPECT_EQ(raster, c.loops) << what;
      }
      const int reference = c.loops;
      for (double h : {2.0, 0.5}) {
        const auto start = std::chrono::steady_clock::now();
        const RefineResult r = RefineLevel(boundary, box, h, c.level, limits);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        std::printf("%s h %g: %llu squares, %llu distances, %u leaves, %.1f ms\n", what.c_str(), h,
                    static_cast<unsigned long long>(r.cells),
                    static_cast<unsigned long long>(r.measurements), r.leaves, ms);
        ASSERT_TRUE(r.certified) << what << " h " << h << ": " << r.note;
        EXPECT_EQ(static_cast<int>(r.loops.size()), reference) << what << " h " << h;
        bool spline_feature = false;
        for (const RefinedLoop& loop : r.loops) {
          ASSERT_EQ(loop.points.size(), loop.features.size());
          ASSERT_EQ(loop.points.size(), loop.params.size());
          for (size_t k = 0; k < loop.points.size(); ++k) {
            const Vec2 p = loop.points[k];
            EXPECT_NEAR(boundary.SignedDistance(p), c.level, 1e-9)
                << what << " at " << p.x << ", " << p.y;
            // The features are the true boundary's, and nearest.
            ASSERT_LT(loop.features[k], boundary.features().size());
            const BoundaryPoint q = boundary.Nearest(p);
            EXPECT_NEAR(ClosestPoint(boundary.features()[loop.features[k]], p).distance, q.distance,
                        1e-9);
            spline_feature |= boundary.features()[loop.features[k]].kind == FeatureKind::kBezier;
            // The chord to the next point stays near the level.
            const Vec2 m = Lerp(p, loop.points[(k + 1) % loop.points.size()], 0.5);
            EXPECT_NEAR(boundary.SignedDistance(m), c.level, 2.0 * kTolerance) << what;
          }
        }
        EXPECT_TRUE(spline_feature) << what;
      }
    }
    EXPECT_GE(raster_compared, 3) << spans;
  }
}

TEST(TopologyRefineSplineTest, LevelAtTheSplinePinchIsBelowTheTolerance) {
  const Boundary boundary = Boundary::Build(SplinePocket(4), kTolerance);
  RefineLimits limits;
  limits.min_cell = limits.chord_tolerance = kTolerance;
  for (double level : {11.0 + 1e-5, 11.0 - 1e-5}) {
    const RefineResult r = RefineLevel(boundary, Box{{-52, -52}, {52, 52}}, 2.0, level, limits);
    EXPECT_FALSE(r.certified) << level;
    EXPECT_TRUE(r.loops.empty());
    EXPECT_NE(r.note.find("below the tolerance"), std::string::npos) << r.note;
  }
}

// The line-and-arc pocket's results do not depend on the spline code: a
// pocket with no spline gives the same loops as before (checked here by
// certifying a pinch level of the stadium in a circle of arcs, whose loop
// count is known).
TEST(TopologyRefineSplineTest, ArcPocketStillCertifies) {
  Pocket p;
  p.boundary.segments.push_back(Arc{{0, 0}, 50, 0.0, 2.0 * kPi});
  p.islands.push_back(Stadium());
  const Boundary boundary = Boundary::Build(p, kTolerance);
  RefineLimits limits;
  limits.min_cell = limits.chord_tolerance = kTolerance;
  const Box box{{-52, -52}, {52, 52}};
  const RefineResult below = RefineLevel(boundary, box, 2.0, 10.7, limits);
  const RefineResult above = RefineLevel(boundary, box, 2.0, 11.3, limits);
  ASSERT_TRUE(below.certified) << below.note;
  ASSERT_TRUE(above.certified) << above.note;
  EXPECT_EQ(below.loops.size(), 2u);
  EXPECT_EQ(above.loops.size(), 1u);
  for (const RefinedLoop& loop : below.loops) {
    for (Vec2 q : loop.points) EXPECT_NEAR(boundary.SignedDistance(q), 10.7, 1e-9);
  }
}

// examples/plate.svg through the client's own reader (client/svg_input.h,
// the y axis flipped) and server::ToCorePocket, as the `pocket` command and
// the service see it: a 110 x 70 rounded rectangle (corner radius 5, its
// arcs' centres from the SVG arc parametrisation, off by ~1e-14), a round
// boss and a free-form blob of two quadratics (as cubics) and two cubics.
Pocket PlateSvg() {
  const auto drawing = client::ReadSvgFile(POCKETING_SOURCE_DIR "/examples/plate.svg", {});
  EXPECT_TRUE(drawing.ok()) << drawing.status();
  if (!drawing.ok() || drawing->pockets.size() != 1) return Pocket{};
  return server::ToCorePocket(drawing->pockets[0]);
}

Vec2 Moved(Vec2 p, Vec2 d) { return p + d; }

// Translated returns the pocket moved by d (every segment's points).
Pocket Translated(const Pocket& pocket, Vec2 d) {
  auto move = [d](Loop loop) {
    for (Segment& s : loop.segments) {
      std::visit(
          [d](auto& c) {
            using T = std::decay_t<decltype(c)>;
            if constexpr (std::is_same_v<T, Line>) {
              c.start = Moved(c.start, d);
              c.end = Moved(c.end, d);
            } else if constexpr (std::is_same_v<T, Arc>) {
              c.center = Moved(c.center, d);
            } else if constexpr (std::is_same_v<T, CubicBezier>) {
              c.p0 = Moved(c.p0, d);
              c.p1 = Moved(c.p1, d);
              c.p2 = Moved(c.p2, d);
              c.p3 = Moved(c.p3, d);
            } else if constexpr (std::is_same_v<T, Nurbs>) {
              for (Vec2& q : c.control_points) q = Moved(q, d);
            } else {
              for (Vec2& q : c.points) q = Moved(q, d);
            }
          },
          s);
    }
    return loop;
  };
  Pocket out;
  out.boundary = move(pocket.boundary);
  for (const Loop& island : pocket.islands) out.islands.push_back(move(island));
  return out;
}

TEST(TopologyRefineSplineTest, PlateSvgHasEveryLevelCertified) {
  const Pocket pocket = PlateSvg();
  ASSERT_TRUE(CheckPocket(pocket, kDefaultTolerance).empty());
  const Boundary boundary = Boundary::Build(pocket, kDefaultTolerance);
  for (const double h : {0.0, 0.25, 1.0}) {  // 0: the job's own (0.5)
    ToolpathOptions o;
    o.tool_radius = 2;
    o.stepover = 3;
    o.grid_resolution = h;
    std::vector<OffsetLevel> levels;
    auto result = GenerateToolpath(boundary, o, PlanGrid(boundary.bounds(), o, uint64_t{1} << 26),
                                   [&levels](OffsetLevel&& level) {
                                     levels.push_back(std::move(level));
                                     return true;
                                   });
    ASSERT_TRUE(result.ok()) << result.status();
    std::printf("plate.svg h %g: %zu levels, %u certified, %llu squares, %llu distances, %.3f s\n",
                h, levels.size(), result->certified_levels,
                static_cast<unsigned long long>(result->certify_squares),
                static_cast<unsigned long long>(result->certify_distances),
                result->certify_seconds);
    ASSERT_EQ(levels.size(), 5u);
    for (const OffsetLevel& level : levels) {
      EXPECT_FALSE(level.topology_unresolved) << "h " << h << " level " << level.index << " offset "
                                              << level.offset << ": " << level.topology_note;
      for (const Contour& c : level.contours) {
        for (Vec2 q : c.points) {
          EXPECT_NEAR(boundary.SignedDistance(q), level.offset, 1e-9 * std::max(1.0, level.offset));
        }
      }
    }
  }
}

// Level 5 (= the corner radius) runs through the four corners' arc centres,
// where the level has a right-angled corner. Wherever a centre falls among
// the squares (inside a finest one, within rounding of an edge or a corner
// of one, in a neighbour), the level must be certified, with the loop the
// level has (one loop round the boss and the blob ... counted below) and
// every point on it. The squares stay put (the box is fixed); the plate
// moves by fractions of h, of the finest square and of rounding.
TEST(TopologyRefineSplineTest, PlateLevelThroughTheArcCentresCertifiesWhereverTheyFall) {
  const Pocket plate = PlateSvg();
  ASSERT_FALSE(plate.boundary.segments.empty());
  const Box box{{3.75, 3.75}, {116.25, 76.25}};
  const double h = 0.5;
  const double unit = 128.0 / (1 << 17);  // the finest square's side (root 128 for h 0.5)
  std::vector<Vec2> shifts = {{0, 0}, {1e-14, -1e-14}, {-3e-13, 2e-13}};
  for (int k = 0; k < 5; ++k) {
    shifts.push_back(Vec2{0.137 + 0.19 * k, 0.71 - 0.13 * k} * h);
    shifts.push_back(Vec2{0.5 * k, 0.25 * (4 - k)} * unit);  // on edges and corners of squares
    shifts.push_back(Vec2{0.23 + 0.17 * k, 0.91 - 0.2 * k} * unit);
    shifts.push_back(Vec2{0.3183098861837907, 0.2718281828459045} * h +
                     Vec2{0.5 * k, -0.5 * k} * unit);  // the first shift's own nodes
  }
  size_t count = 0;
  for (const Vec2 d : shifts) {
    const Boundary boundary = Boundary::Build(Translated(plate, d), kDefaultTolerance);
    for (const bool follow : {false, true}) {
      RefineLimits limits;
      limits.follow_level = follow;
      if (!follow) limits.max_leaf = std::numeric_limits<double>::infinity();
      const RefineResult r = RefineLevel(boundary, box, h, 5.0, limits);
      EXPECT_TRUE(r.certified) << "shift (" << d.x << ", " << d.y << ") follow " << follow << ": "
                               << r.note;
      if (!r.certified) continue;
      if (count == 0) count = r.loops.size();
      EXPECT_EQ(r.loops.size(), count) << "shift (" << d.x << ", " << d.y << ")";
      for (const RefinedLoop& loop : r.loops) {
        for (Vec2 q : loop.points) {
          // Followed: moved onto the true level to 1e-11 of the pocket's
          // size; crossings only: on the approximation's (within eps).
          EXPECT_NEAR(boundary.SignedDistance(q), 5.0, follow ? 2e-9 : 2e-3);
        }
      }
    }
  }
  EXPECT_EQ(count, 3u);  // the outer loop, round the boss, round the blob
}

}  // namespace
}  // namespace pocketing::internal
