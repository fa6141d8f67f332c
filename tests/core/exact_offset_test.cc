// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Scheme::kExact end to end: contours projected onto the exact offsets of the
// input curves, checked against closed-form distances (Fig. 10, circles) and
// an independent dense evaluation of a NURBS boundary.

#include "core/exact_offset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "core/contour.h"
#include "core/fast_marcher.h"
#include "core/initialization.h"
#include "core/internal/job_memory.h"
#include "core/toolpath.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

constexpr double kVertexTolerance = 1e-7;

struct Job {
  ToolpathSummary summary;
  std::vector<OffsetLevel> levels;
};

Job RunExact(const Pocket& pocket, double r, double s, double h, double tolerance = 1e-3,
             bool certify_topology = true) {
  Job job;
  ToolpathOptions o;
  o.scheme = Scheme::kExact;
  o.certify_topology = certify_topology;
  o.tool_radius = r;
  o.stepover = s;
  o.grid_resolution = h;
  o.tolerance = tolerance;
  const auto defects = CheckPocket(pocket, o.tolerance);
  EXPECT_TRUE(defects.empty());
  const Boundary b = Boundary::Build(pocket, o.tolerance);
  auto result =
      GenerateToolpath(b, o, PlanGrid(b.bounds(), o, uint64_t{1} << 26), [&job](OffsetLevel&& l) {
        job.levels.push_back(std::move(l));
        return true;
      });
  EXPECT_TRUE(result.ok()) << result.status();
  if (result.ok()) job.summary = *result;
  return job;
}

// Every vertex on the offset, every chord within the tolerance of it.
void ExpectOnOffsets(const Job& job, const std::function<double(Vec2)>& phi, double tolerance,
                     const char* what) {
  double worst_vertex = 0.0, worst_chord = 0.0;
  Vec2 where;
  double where_level = 0.0;
  for (const OffsetLevel& level : job.levels) {
    for (const Contour& c : level.contours) {
      ASSERT_GE(c.points.size(), 3u) << what;
      for (size_t k = 0; k < c.points.size(); ++k) {
        const Vec2 p = c.points[k], q = c.points[(k + 1) % c.points.size()];
        const double e = std::abs(phi(p) - level.offset);
        if (e > worst_vertex) {
          worst_vertex = e;
          where = p;
          where_level = level.offset;
        }
        worst_chord = std::max(worst_chord, std::abs(phi(Lerp(p, q, 0.5)) - level.offset));
        ASSERT_NE(p, q);
      }
    }
  }
  std::printf("%s: worst vertex error %.3g (at %.9g, %.9g, level %g), worst chord error %.3g\n",
              what, worst_vertex, where.x, where.y, where_level, worst_chord);
  EXPECT_LE(worst_vertex, kVertexTolerance) << what;
  EXPECT_LE(worst_chord, tolerance * 1.0001) << what;
}

double DistanceToOutput(const OffsetLevel& level, Vec2 p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Contour& c : level.contours) {
    for (Vec2 q : c.points) best = std::min(best, Distance(p, q));
  }
  return best;
}

// The segments chain into the same closed loop as the points, each segment
// on the offset: lines end to end, arcs with their centre L from the boundary
// feature they offset.
void ExpectSegmentsChain(const Job& job, const std::function<double(Vec2)>& phi) {
  for (const OffsetLevel& level : job.levels) {
    for (const Contour& c : level.contours) {
      ASSERT_FALSE(c.segments.empty());
      for (size_t k = 0; k < c.segments.size(); ++k) {
        const Segment& s = c.segments[k];
        const Segment& next = c.segments[(k + 1) % c.segments.size()];
        EXPECT_LT(Distance(EndPoint(s), StartPoint(next)), 1e-9);
        for (double t : {0.0, 0.25, 0.5, 0.75, 1.0}) {
          const Interval d = ParameterDomain(s);
          const Vec2 p = PointAt(s, d.begin + t * (d.end - d.begin));
          // Lines and arcs are exact; polylines (spline offsets) only at
          // their vertices.
          if (!std::holds_alternative<Polyline>(s)) {
            EXPECT_NEAR(phi(p), level.offset, kVertexTolerance)
                << "level " << level.offset << " segment " << k << " kind " << s.index()
                << " from (" << StartPoint(s).x << ", " << StartPoint(s).y << ") to ("
                << EndPoint(s).x << ", " << EndPoint(s).y << ")";
          }
        }
      }
    }
  }
}

TEST(ExactOffsetTest, Fig10AtACoarseGridIsExact) {
  const Job job = RunExact(testing::Fig10Pocket(), 11, 22, 2.0);
  ASSERT_EQ(job.levels.size(), 5u);
  ExpectOnOffsets(job, testing::Fig10Distance, 1e-3, "fig10 h=2");
  ExpectSegmentsChain(job, testing::Fig10Distance);
  // Level 0 (offset 11): the square's inset corners and the tangent points
  // where the islands' offsets turn from lines into corner arcs.
  const Vec2 corners0[] = {{11, 11},   {489, 11},  {489, 489}, {11, 489},  {114, 200},
                           {114, 300}, {236, 200}, {236, 300}, {125, 189}, {225, 311},
                           {289, 200}, {411, 300}, {300, 189}, {400, 311}};
  for (Vec2 c : corners0) EXPECT_LT(DistanceToOutput(job.levels[0], c), kVertexTolerance) << c.x;
  // Level 2 (offset 55): where the right wall's offset meets island 2's
  // corner arcs, and where the islands' corner arcs meet between them.
  const double a = std::sqrt(55.0 * 55.0 - 45.0 * 45.0);
  const double b = std::sqrt(55.0 * 55.0 - 37.5 * 37.5);
  const Vec2 corners2[] = {{445, 300 + a}, {445, 200 - a}, {262.5, 300 + b}, {262.5, 200 - b},
                           {55, 55},       {445, 55},      {445, 445},       {55, 445}};
  for (Vec2 c : corners2) {
    EXPECT_LT(DistanceToOutput(job.levels[2], c), kVertexTolerance) << c.x << "," << c.y;
  }
  // Straight offsets are single segments: the level-0 outer loop is four
  // lines and nothing else.
  for (const Contour& c : job.levels[0].contours) {
    if (c.is_hole) continue;
    EXPECT_EQ(c.points.size(), 4u);
    EXPECT_EQ(c.segments.size(), 4u);
  }
  EXPECT_TRUE(job.summary.warnings.empty()) << job.summary.warnings[0];
}

// The three-islands pocket: their offsets reach the wall at 20 and each
// other at 33.3; the levels (R = 4, S = 7) stay clear of the thin crescents
// those contacts make (where the grid, not the geometry, decides topology).
Pocket ThreeIslands() { return testing::ThreeIslandsPocket(); }
double ThreeIslandsDistance(Vec2 q) { return testing::ThreeIslandsDistance(q); }

// Loop counts (outer, holes) per level of an exactly known field, traced on
// a fine grid: the reference topology.
std::vector<std::pair<int, int>> ReferenceTopology(const std::function<double(Vec2)>& phi,
                                                   const Box& box, double h,
                                                   const std::vector<double>& offsets) {
  const Grid g = GridFor(box, h);
  std::vector<double> v(g.node_count());
  for (uint32_t n = 0; n < g.node_count(); ++n) v[n] = phi(g.PositionOf(n));
  std::vector<std::pair<int, int>> t;
  for (double offset : offsets) {
    std::pair<int, int> c{0, 0};
    for (const ContourLoop& l : TraceContours(g, v, offset)) {
      (l.signed_area < 0 ? c.second : c.first)++;
    }
    t.push_back(c);
  }
  return t;
}

void ExpectTopologyMatches(const Job& job, const std::vector<std::pair<int, int>>& ref,
                           const char* what) {
  ASSERT_EQ(job.levels.size(), ref.size()) << what;
  for (size_t k = 0; k < ref.size(); ++k) {
    int outers = 0, holes = 0;
    for (const Contour& c : job.levels[k].contours) (c.is_hole ? holes : outers)++;
    EXPECT_EQ(outers, ref[k].first) << what << " level " << k;
    EXPECT_EQ(holes, ref[k].second) << what << " level " << k;
  }
}

std::vector<double> Offsets(const Job& job) {
  std::vector<double> o;
  for (const OffsetLevel& l : job.levels) o.push_back(l.offset);
  return o;
}

TEST(ExactOffsetTest, CirclePocketWithThreeIslandsIsExact) {
  const Job job = RunExact(ThreeIslands(), 4, 7, 2.0);
  ASSERT_GE(job.levels.size(), 5u);
  ExpectOnOffsets(job, ThreeIslandsDistance, 1e-3, "three islands h=2");
  ExpectSegmentsChain(job, ThreeIslandsDistance);
  ExpectTopologyMatches(
      job, ReferenceTopology(ThreeIslandsDistance, {{-100, -100}, {100, 100}}, 0.25, Offsets(job)),
      "three islands");
  // Every arc of a level is about the pocket's centre or an island's centre.
  for (const OffsetLevel& l : job.levels) {
    for (const Contour& c : l.contours) {
      for (const Segment& s : c.segments) {
        const Arc* arc = std::get_if<Arc>(&s);
        ASSERT_NE(arc, nullptr);
        double best = Norm(arc->center);
        for (Vec2 c : testing::ThreeIslandsCentres())
          best = std::min(best, Distance(arc->center, c));
        EXPECT_LT(best, 1e-12);
      }
    }
  }
}

// An independent evaluator for the blob NURBS: de Boor in homogeneous
// coordinates, straight from the definition.
Nurbs BlobCurve() { return testing::BlobCurve(); }

Vec2 DeBoor(const Nurbs& n, double u) {
  const int p = n.degree;
  const int m = static_cast<int>(n.control_points.size());
  int k = p;
  while (k < m - 1 && u >= n.knots[k + 1]) ++k;
  std::vector<double> x(p + 1), y(p + 1), w(p + 1);
  for (int j = 0; j <= p; ++j) {
    const double wj = n.weights[k - p + j];
    x[j] = n.control_points[k - p + j].x * wj;
    y[j] = n.control_points[k - p + j].y * wj;
    w[j] = wj;
  }
  for (int r = 1; r <= p; ++r) {
    for (int j = p; j >= r; --j) {
      const double denom = n.knots[j + 1 + k - r] - n.knots[j + k - p];
      const double a = denom > 0 ? (u - n.knots[j + k - p]) / denom : 0.0;
      x[j] = (1 - a) * x[j - 1] + a * x[j];
      y[j] = (1 - a) * y[j - 1] + a * y[j];
      w[j] = (1 - a) * w[j - 1] + a * w[j];
    }
  }
  return {x[p] / w[p], y[p] / w[p]};
}

// Distance to the blob by dense sampling and golden-section refinement.
class BlobDistance {
 public:
  BlobDistance() : curve_(BlobCurve()) {
    for (int k = 0; k <= kSamples; ++k) samples_.push_back(DeBoor(curve_, double(k) / kSamples));
  }
  double Unsigned(Vec2 q) const {
    int best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= kSamples; ++k) {
      const double d = SquaredNorm(samples_[k] - q);
      if (d < bd) bd = d, best = k;
    }
    double lo = std::max(0.0, (best - 1.0) / kSamples), hi = std::min(1.0, (best + 1.0) / kSamples);
    const double g = (std::sqrt(5.0) - 1) / 2;
    for (int it = 0; it < 80; ++it) {
      const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
      if (SquaredNorm(DeBoor(curve_, a) - q) < SquaredNorm(DeBoor(curve_, b) - q)) {
        hi = b;
      } else {
        lo = a;
      }
    }
    return Distance(DeBoor(curve_, 0.5 * (lo + hi)), q);
  }
  // Sign by crossing number against the dense polygon (points far from the
  // curve only, which is all a level's vertex is).
  double Signed(Vec2 q) const { return (ContainsPoint(samples_, q) ? 1.0 : -1.0) * Unsigned(q); }

 private:
  static constexpr int kSamples = 20000;
  Nurbs curve_;
  std::vector<Vec2> samples_;
};

Pocket Blob() { return testing::BlobPocket(); }

TEST(ExactOffsetTest, NurbsPocketMatchesAnIndependentDenseEvaluation) {
  const BlobDistance blob;
  const Job job = RunExact(Blob(), 3, 5.5, 2.0);
  ASSERT_GE(job.levels.size(), 4u);
  ExpectOnOffsets(
      job, [&blob](Vec2 q) { return blob.Signed(q); }, 1e-3, "nurbs h=2");
  // Reference topology on a grid of the independent field.
  const auto ref = ReferenceTopology([&blob](Vec2 q) { return blob.Signed(q); },
                                     {{-90, -55}, {100, 80}}, 1.0, Offsets(job));
  ExpectTopologyMatches(job, ref, "nurbs");
}

// Matches contours of two runs (by their first point's nearest partner) and
// checks they are the same closed point sequences up to a cyclic shift.
void ExpectSameOutput(const Job& a, const Job& b, const char* what) {
  ASSERT_EQ(a.levels.size(), b.levels.size()) << what;
  for (size_t k = 0; k < a.levels.size(); ++k) {
    const auto& ca = a.levels[k].contours;
    const auto& cb = b.levels[k].contours;
    ASSERT_EQ(ca.size(), cb.size()) << what << " level " << k;
    for (const Contour& x : ca) {
      // The contour of b with a point closest to x's first point.
      const Contour* match = nullptr;
      size_t shift = 0;
      double best = std::numeric_limits<double>::infinity();
      for (const Contour& y : cb) {
        for (size_t i = 0; i < y.points.size(); ++i) {
          const double d = Distance(x.points[0], y.points[i]);
          if (d < best) best = d, match = &y, shift = i;
        }
      }
      ASSERT_NE(match, nullptr);
      ASSERT_EQ(x.points.size(), match->points.size()) << what << " level " << k;
      double worst = 0.0;
      for (size_t i = 0; i < x.points.size(); ++i) {
        worst = std::max(worst,
                         Distance(x.points[i], match->points[(i + shift) % match->points.size()]));
      }
      EXPECT_LE(worst, kVertexTolerance) << what << " level " << k;
    }
  }
}

TEST(ExactOffsetTest, OutputDoesNotDependOnTheGrid) {
  struct Case {
    const char* name;
    Pocket pocket;
    double r, s;
  };
  const Case cases[] = {{"fig10", testing::Fig10Pocket(), 11, 22},
                        {"three islands", ThreeIslands(), 4, 7},
                        {"nurbs", Blob(), 3, 5.5}};
  for (const Case& c : cases) {
    const Job coarse = RunExact(c.pocket, c.r, c.s, 2.0);
    for (double h : {1.0, 0.5}) {
      ExpectSameOutput(coarse, RunExact(c.pocket, c.r, c.s, h), c.name);
    }
  }
}

TEST(ExactOffsetTest, LargeJobsScratchInHugePagesGivesTheSameOutput) {
  // From internal::kJobMemoryNodes nodes up a job's per-level scratch comes
  // from a huge-page arena instead of the heap: the output must not change.
  const Job heap = RunExact(testing::Fig10Pocket(), 11, 22, 0.5);
  const Job arena = RunExact(testing::Fig10Pocket(), 11, 22, 0.3);
  ASSERT_LT(heap.summary.grid.node_count(), internal::kJobMemoryNodes);
  ASSERT_GE(arena.summary.grid.node_count(), internal::kJobMemoryNodes);
  ASSERT_EQ(arena.levels.size(), 5u);
  ExpectSameOutput(heap, arena, "fig10 heap / arena");
}

TEST(ExactOffsetTest, ProjectorKeepsNoStateBetweenLoops) {
  // Project reuses its working memory from call to call: the loops of two
  // levels projected one after another, twice over, through one projector
  // must each come out as they do from a fresh projector.
  const Boundary b = Boundary::Build(ThreeIslands(), 1e-3);
  const Grid g = GridFor(b.bounds(), 1.0);
  FastMarcher marcher(g, Scheme::kExact, b.features());
  for (const InitialNode& n : InitializeNearBoundary(b, g, 1.0)) {
    marcher.Seed(n.node, n.value, n.feature, n.t);
  }
  ASSERT_TRUE(marcher.MarchUntil(std::numeric_limits<double>::infinity()));
  std::vector<std::pair<double, ContourLoop>> loops;
  for (const double level : {4.0, 11.0}) {
    for (ContourLoop& loop : TraceContours(g, marcher.values(), level)) {
      loops.emplace_back(level, std::move(loop));
    }
  }
  ASSERT_GE(loops.size(), 4u);
  OffsetProjector shared(b, g.h, 1e-3);
  for (int round = 0; round < 2; ++round) {
    for (const auto& [level, loop] : loops) {
      OffsetProjector fresh(b, g.h, 1e-3);
      const Contour want =
          fresh.Project(loop, level, marcher.features(), marcher.feature_params(), nullptr);
      const Contour got =
          shared.Project(loop, level, marcher.features(), marcher.feature_params(), nullptr);
      ASSERT_GE(want.points.size(), 3u);
      EXPECT_EQ(got.points, want.points) << "level " << level << " round " << round;
      EXPECT_EQ(got.segments.size(), want.segments.size());
      for (const Vec2 p : got.points) EXPECT_NEAR(ThreeIslandsDistance(p), level, kVertexTolerance);
    }
  }
}

TEST(ExactOffsetTest, ChordToleranceIsRespected) {
  for (double tol : {1e-2, 1e-4}) {
    const Job job = RunExact(ThreeIslands(), 4, 7, 2.0, tol);
    ExpectOnOffsets(job, ThreeIslandsDistance, tol, "three islands tolerance");
  }
}

TEST(ExactOffsetTest, NarrowNeckIsCertifiedFromExactDistances) {
  // The dumbbell's 20-wide neck closes at offset 10. At h = 2 the level at
  // 9.5 passes the neck with a gap of 1 < 2h: the grid cannot tell (with
  // certification off it is reported), the exact rebuild can: one loop
  // through the neck, on the offset. The level at 4 (gap 12) is not in
  // doubt; 15 (the neck closed) is two loops.
  Pocket p;
  const Vec2 pts[] = {{0, 0},     {100, 0},   {100, 40}, {140, 40}, {140, 0},   {240, 0},
                      {240, 100}, {140, 100}, {140, 60}, {100, 60}, {100, 100}, {0, 100}};
  for (int k = 0; k < 12; ++k) p.boundary.segments.push_back(Line{pts[k], pts[(k + 1) % 12]});
  const Job grid_only = RunExact(p, 4, 5.5, 2.0, 1e-3, /*certify_topology=*/false);
  ASSERT_GE(grid_only.levels.size(), 2u);
  EXPECT_FALSE(grid_only.levels[0].topology_unresolved) << grid_only.levels[0].topology_note;
  EXPECT_TRUE(grid_only.levels[1].topology_unresolved);
  EXPECT_NE(grid_only.levels[1].topology_note.find("within 2h"), std::string::npos)
      << grid_only.levels[1].topology_note;
  const Job job = RunExact(p, 4, 5.5, 2.0);
  ASSERT_GE(job.levels.size(), 3u);
  EXPECT_FALSE(job.levels[1].topology_unresolved) << job.levels[1].topology_note;
  EXPECT_EQ(job.levels[1].contours.size(), 1u);
  EXPECT_EQ(job.levels[2].contours.size(), 2u);
  // The dumbbell's exact distance: the nearest of its twelve edges.
  const auto phi = [&pts](Vec2 q) {
    double d = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 12; ++k) {
      d = std::min(d, ClosestPoint(Segment{Line{pts[k], pts[(k + 1) % 12]}}, q).distance);
    }
    return d;
  };
  for (const Contour& c : job.levels[1].contours) {
    for (Vec2 q : c.points) EXPECT_NEAR(phi(q), 9.5, 1e-9);
  }
}

TEST(ExactOffsetTest, FinePolygonPiecesShorterThanTheGridAreChainedNotChorded) {
  // A 64-gon island (circumradius 9): at offsets 3 and 7 its edges' offsets
  // (0.88 long) and corner arcs (0.29 and 0.69) are shorter than h = 0.75,
  // so consecutive grid vertices project onto elements several pieces apart
  // along the island. The projection chains the pieces in between (no
  // straight chords), every vertex on the exact offset.
  Pocket p;
  p.boundary = RectangleLoop(-50, -50, 50, 50);
  std::vector<Vec2> gon;
  for (int k = 0; k < 64; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 64;
    gon.push_back(Vec2{std::cos(a), std::sin(a)} * 9.0);
  }
  Loop island;
  for (int k = 0; k < 64; ++k) island.segments.push_back(Line{gon[k], gon[(k + 1) % 64]});
  p.islands.push_back(island);
  const auto phi = [&gon](Vec2 q) {
    double d = std::min({q.x + 50, 50 - q.x, q.y + 50, 50 - q.y});
    for (int k = 0; k < 64; ++k) {
      d = std::min(d, ClosestPoint(Segment{Line{gon[k], gon[(k + 1) % 64]}}, q).distance);
    }
    return d;
  };
  for (const bool certify : {false, true}) {
    const Job job = RunExact(p, 3, 4, 0.75, 1e-3, certify);
    ASSERT_GE(job.levels.size(), 3u);
    for (const std::string& w : job.summary.warnings) {
      EXPECT_EQ(w.find("chord"), std::string::npos) << w;
    }
    for (const OffsetLevel& level : job.levels) {
      EXPECT_FALSE(level.topology_unresolved) << level.offset << ": " << level.topology_note;
      // The wall's offset and the island's, apart until they meet at 20.5.
      if (level.offset < 20) {
        EXPECT_EQ(level.contours.size(), 2u) << level.offset;
      }
    }
    ExpectOnOffsets(job, phi, 1e-3, certify ? "64-gon, certified" : "64-gon, grid topology");
    ExpectSegmentsChain(job, phi);
  }
}

}  // namespace
}  // namespace pocketing
