// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Tests of core/region.h. Every case is checked against an independent
// boolean, Clipper 6.4 (libpolyclipping, Boost licence), run on the input
// loops flattened to within kDeviation: the area of the symmetric difference
// between ResolveRegion's pockets (flattened the same way) and Clipper's
// result, the total area (ours exact, from Green's theorem on the curves),
// Clipper's outer / hole counts, CheckPocket on every pocket, disjoint
// interiors (Clipper intersection of every pair of pockets), and that every
// output segment lies on the input segment its origin names. Analytic checks
// where the answer has a closed form.

#include "core/region.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <polyclipping/clipper.hpp>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "core/geometry.h"
#include "core/internal/geometry_internal.h"
#include "core/pocket.h"

namespace pocketing {
namespace {

constexpr double kPi = 3.14159265358979323846;
// kDeviation is how far the flattened polygons given to Clipper stray from
// the curves; kScale maps drawing units to Clipper's integers (1e-6 units).
constexpr double kDeviation = 1e-4;
constexpr double kScale = 1e6;
// kShrink: see ClipperRegion.
constexpr double kShrink = 5e-4;

Loop Rect(double x0, double y0, double x1, double y1, bool ccw = true) {
  std::vector<Vec2> v = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (!ccw) std::reverse(v.begin(), v.end());
  Loop l;
  for (size_t i = 0; i < v.size(); ++i) l.segments.push_back(Line{v[i], v[(i + 1) % v.size()]});
  return l;
}

Loop Circle(Vec2 c, double r, double start = 0.0, bool ccw = true) {
  Loop l;
  l.segments.push_back(Arc{c, r, start, ccw ? 2 * kPi : -2 * kPi});
  return l;
}

// RoundedRect is a card outline: four lines and four quarter arcs.
Loop RoundedRect(double x0, double y0, double x1, double y1, double r) {
  Loop l;
  l.segments.push_back(Line{{x0 + r, y0}, {x1 - r, y0}});
  l.segments.push_back(Arc{{x1 - r, y0 + r}, r, -kPi / 2, kPi / 2});
  l.segments.push_back(Line{{x1, y0 + r}, {x1, y1 - r}});
  l.segments.push_back(Arc{{x1 - r, y1 - r}, r, 0, kPi / 2});
  l.segments.push_back(Line{{x1 - r, y1}, {x0 + r, y1}});
  l.segments.push_back(Arc{{x0 + r, y1 - r}, r, kPi / 2, kPi / 2});
  l.segments.push_back(Line{{x0, y1 - r}, {x0, y0 + r}});
  l.segments.push_back(Arc{{x0 + r, y0 + r}, r, kPi, kPi / 2});
  return l;
}

LoopGroup Group(std::vector<Loop> loops, FillRule rule, uint32_t first_source = 0) {
  LoopGroup g;
  g.rule = rule;
  for (Loop& l : loops) g.loops.push_back({std::move(l), first_source++});
  return g;
}

// Flatten returns the loop as a Clipper path.
ClipperLib::Path Flatten(const Loop& loop) {
  std::vector<Vec2> pts;
  for (size_t s = 0; s < loop.segments.size(); ++s) {
    for (const Feature& f : Decompose(loop.segments[s], static_cast<uint32_t>(s))) {
      geometry_internal::FlattenFeature(f, kDeviation, 1 << 16, &pts);
      pts.pop_back();
    }
  }
  ClipperLib::Path path;
  for (const Vec2& p : pts) {
    path.push_back({static_cast<ClipperLib::cInt>(std::llround(p.x * kScale)),
                    static_cast<ClipperLib::cInt>(std::llround(p.y * kScale))});
  }
  return path;
}

ClipperLib::Paths PocketPaths(const Pocket& p) {
  ClipperLib::Paths paths = {Flatten(p.boundary)};
  for (const Loop& l : p.islands) paths.push_back(Flatten(l));
  return paths;
}

double PathsArea(const ClipperLib::Paths& paths) {
  double a = 0.0;
  for (const ClipperLib::Path& p : paths) a += ClipperLib::Area(p);
  return a / (kScale * kScale);
}

double LoopArea(const Loop& loop) {
  double a = 0.0;
  Vec2 origin = StartPoint(loop.segments[0]);
  for (size_t s = 0; s < loop.segments.size(); ++s) {
    for (const Feature& f : Decompose(loop.segments[s], 0)) {
      a += geometry_internal::AreaIntegral(f, origin);
    }
  }
  return a;
}

double LoopLength(const Loop& loop) {
  double len = 0.0;
  for (const Segment& s : loop.segments) len += Length(s);
  return len;
}

// Reference is Clipper's region: each group by its rule, groups united.
struct Reference {
  ClipperLib::Paths paths;
  int outers = 0;
  int holes = 0;
  double perimeter = 0.0;
};

Reference ClipperRegion(const std::vector<LoopGroup>& groups) {
  Reference ref;
  ClipperLib::Clipper all;
  for (const LoopGroup& g : groups) {
    ClipperLib::Clipper c;
    for (const RegionLoop& l : g.loops) {
      c.AddPath(Flatten(l.loop), ClipperLib::ptSubject, true);
      ref.perimeter += LoopLength(l.loop);
    }
    ClipperLib::Paths solution;
    const ClipperLib::PolyFillType rule =
        g.rule == FillRule::kEvenOdd ? ClipperLib::pftEvenOdd : ClipperLib::pftNonZero;
    c.Execute(ClipperLib::ctUnion, solution, rule, rule);
    all.AddPaths(solution, ClipperLib::ptSubject, true);
  }
  all.Execute(ClipperLib::ctUnion, ref.paths, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  // Pockets are the connected components of the open region, so the counts
  // are taken after shrinking the region by kShrink: where it pinches to a
  // point (Clipper may keep one outline with a hole touching it there) the
  // components come apart, and slivers between coincident curves'
  // different chords (narrower than 2·kShrink) vanish.
  ClipperLib::ClipperOffset offset;
  offset.AddPaths(ref.paths, ClipperLib::jtMiter, ClipperLib::etClosedPolygon);
  ClipperLib::PolyTree tree;
  offset.Execute(tree, -kShrink * kScale);
  for (ClipperLib::PolyNode* n = tree.GetFirst(); n != nullptr; n = n->GetNext()) {
    (n->IsHole() ? ref.holes : ref.outers) += 1;
  }
  return ref;
}

double BooleanArea(const ClipperLib::Paths& a, const ClipperLib::Paths& b,
                   ClipperLib::ClipType type) {
  ClipperLib::Clipper c;
  c.AddPaths(a, ClipperLib::ptSubject, true);
  c.AddPaths(b, ClipperLib::ptClip, true);
  ClipperLib::Paths out;
  c.Execute(type, out, ClipperLib::pftEvenOdd, ClipperLib::pftEvenOdd);
  return std::abs(PathsArea(out));
}

const Segment& InputSegment(const std::vector<LoopGroup>& groups, SegmentOrigin o) {
  for (const LoopGroup& g : groups) {
    for (const RegionLoop& l : g.loops) {
      if (l.source == o.source) return l.loop.segments.at(o.segment);
    }
  }
  static const Segment kNone = Line{};
  ADD_FAILURE() << "no source " << o.source;
  return kNone;
}

// Check runs ResolveRegion and checks every property listed in the file
// comment; it returns the region.
// `reference` is what Clipper gets (by default `groups`; without the loops
// drawn twice where the case has them).
Region Check(const std::vector<LoopGroup>& groups, double tolerance,
             const std::vector<LoopGroup>* reference = nullptr) {
  absl::StatusOr<Region> result = ResolveRegion(groups, tolerance);
  EXPECT_TRUE(result.ok()) << result.status();
  if (!result.ok()) return {};
  const Region& region = *result;
  const Reference ref = ClipperRegion(reference != nullptr ? *reference : groups);
  ClipperLib::Paths mine;
  int islands = 0;
  double exact_area = 0.0;
  for (size_t k = 0; k < region.pockets.size(); ++k) {
    const RegionPocket& rp = region.pockets[k];
    const std::vector<PocketDefect> defects = CheckPocket(rp.pocket, tolerance);
    EXPECT_TRUE(defects.empty()) << "pocket " << k << ": " << defects[0].message;
    ClipperLib::Paths paths = PocketPaths(rp.pocket);
    mine.insert(mine.end(), paths.begin(), paths.end());
    islands += static_cast<int>(rp.pocket.islands.size());
    exact_area += std::abs(LoopArea(rp.pocket.boundary));
    for (const Loop& l : rp.pocket.islands) exact_area -= std::abs(LoopArea(l));
    // Origins: one per segment, and each segment lies on its origin.
    EXPECT_EQ(rp.origins.size(), 1 + rp.pocket.islands.size());
    if (rp.origins.size() != 1 + rp.pocket.islands.size()) continue;
    for (size_t j = 0; j < rp.origins.size(); ++j) {
      const Loop& loop = j == 0 ? rp.pocket.boundary : rp.pocket.islands[j - 1];
      EXPECT_EQ(rp.origins[j].size(), loop.segments.size());
      if (rp.origins[j].size() != loop.segments.size()) continue;
      for (size_t s = 0; s < loop.segments.size(); ++s) {
        const Segment& in = InputSegment(groups, rp.origins[j][s]);
        const Interval d = ParameterDomain(loop.segments[s]);
        for (double w : {0.0, 0.37, 0.5, 1.0}) {
          const Vec2 p = PointAt(loop.segments[s], d.begin + w * (d.end - d.begin));
          EXPECT_LT(ClosestPoint(in, p).distance, tolerance)
              << "pocket " << k << " loop " << j << " segment " << s << " at " << w;
        }
      }
    }
  }
  const double slack = 4.0 * kDeviation * ref.perimeter + 1e-9;
  EXPECT_LT(BooleanArea(mine, ref.paths, ClipperLib::ctXor), slack);
  EXPECT_NEAR(exact_area, std::abs(PathsArea(ref.paths)), slack);
  EXPECT_EQ(static_cast<int>(region.pockets.size()), ref.outers);
  EXPECT_EQ(islands, ref.holes);
  for (size_t i = 0; i < region.pockets.size(); ++i) {
    for (size_t j = i + 1; j < region.pockets.size(); ++j) {
      EXPECT_LT(BooleanArea(PocketPaths(region.pockets[i].pocket),
                            PocketPaths(region.pockets[j].pocket), ClipperLib::ctIntersection),
                slack)
          << "pockets " << i << " and " << j << " overlap";
    }
  }
  return region;
}

double TotalArea(const Region& r) {
  double a = 0.0;
  for (const RegionPocket& p : r.pockets) {
    a += std::abs(LoopArea(p.pocket.boundary));
    for (const Loop& l : p.pocket.islands) a -= std::abs(LoopArea(l));
  }
  return a;
}

bool HasVertex(const Region& r, Vec2 v, double eps) {
  for (const RegionPocket& p : r.pockets) {
    for (const Segment& s : p.pocket.boundary.segments) {
      if (Distance(StartPoint(s), v) < eps) return true;
    }
  }
  return false;
}

bool AnyNoteMentions(const Region& r, const std::string& text) {
  for (const RegionNote& n : r.notes) {
    if (n.message.find(text) != std::string::npos) return true;
  }
  return false;
}

// SameSegment compares two segments field by field, exactly.
bool SameSegment(const Segment& a, const Segment& b) {
  if (a.index() != b.index()) return false;
  if (const Line* l = std::get_if<Line>(&a)) {
    const Line& m = std::get<Line>(b);
    return l->start == m.start && l->end == m.end;
  }
  if (const Arc* c = std::get_if<Arc>(&a)) {
    const Arc& d = std::get<Arc>(b);
    return c->center == d.center && c->radius == d.radius && c->start_angle == d.start_angle &&
           c->sweep_angle == d.sweep_angle;
  }
  if (const CubicBezier* c = std::get_if<CubicBezier>(&a)) {
    const CubicBezier& d = std::get<CubicBezier>(b);
    return c->p0 == d.p0 && c->p1 == d.p1 && c->p2 == d.p2 && c->p3 == d.p3;
  }
  if (const Nurbs* n = std::get_if<Nurbs>(&a)) {
    const Nurbs& m = std::get<Nurbs>(b);
    return n->degree == m.degree && n->knots == m.knots && n->control_points == m.control_points &&
           n->weights == m.weights;
  }
  const Polyline& p = std::get<Polyline>(a);
  const Polyline& q = std::get<Polyline>(b);
  return p.points == q.points && p.bulges == q.bulges;
}

bool SameLoop(const Loop& a, const Loop& b) {
  if (a.segments.size() != b.segments.size()) return false;
  for (size_t i = 0; i < a.segments.size(); ++i) {
    if (!SameSegment(a.segments[i], b.segments[i])) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------

TEST(ResolveRegionTest, TwoOverlappingRectanglesEvenOddGiveTwoLShapes) {
  const std::vector<LoopGroup> groups = {
      Group({Rect(0, 0, 10, 10), Rect(5, 5, 15, 15)}, FillRule::kEvenOdd)};
  const Region r = Check(groups, 1e-3);
  ASSERT_EQ(r.pockets.size(), 2u);
  for (const RegionPocket& p : r.pockets) {
    EXPECT_TRUE(p.pocket.islands.empty());
    EXPECT_NEAR(std::abs(LoopArea(p.pocket.boundary)), 75.0, 1e-9);
    EXPECT_EQ(p.pocket.boundary.segments.size(), 6u);  // an L
    for (const Segment& s : p.pocket.boundary.segments)
      EXPECT_TRUE(std::holds_alternative<Line>(s));
  }
  // The L-shapes touch where the outlines cross, at (10, 5) and (5, 10).
  for (const RegionPocket& p : r.pockets) {
    bool a = false, b = false;
    for (const Segment& s : p.pocket.boundary.segments) {
      a = a || StartPoint(s) == Vec2{10, 5};
      b = b || StartPoint(s) == Vec2{5, 10};
    }
    EXPECT_TRUE(a && b);
  }
  ASSERT_FALSE(r.notes.empty());
  EXPECT_EQ(r.notes[0].sources, (std::vector<uint32_t>{0, 1}));
  EXPECT_TRUE(AnyNoteMentions(r, "even-odd"));
}

TEST(ResolveRegionTest, TwoOverlappingRectanglesInTwoNonZeroGroupsUnite) {
  const std::vector<LoopGroup> groups = {Group({Rect(0, 0, 10, 10)}, FillRule::kNonZero, 0),
                                         Group({Rect(5, 5, 15, 15, false)}, FillRule::kNonZero, 1)};
  const Region r = Check(groups, 1e-3);
  ASSERT_EQ(r.pockets.size(), 1u);
  EXPECT_NEAR(TotalArea(r), 175.0, 1e-9);
  EXPECT_EQ(r.pockets[0].pocket.boundary.segments.size(), 8u);
  EXPECT_TRUE(AnyNoteMentions(r, "united"));
}

TEST(ResolveRegionTest, AcrossGroupsEvenOddMakesAnElementInsideAnotherAHole) {
  // An SVG-style drawing: a rectangle and a circle inside it, each an element
  // (group) of its own, nonzero within each. Combined even-odd the circle is
  // an island (area 200 - 9 pi); combined as a union it is filled over.
  const std::vector<LoopGroup> groups = {Group({Rect(0, 0, 20, 10)}, FillRule::kNonZero, 0),
                                         Group({Circle({10, 5}, 3)}, FillRule::kNonZero, 1)};
  absl::StatusOr<Region> xored = ResolveRegion(groups, 1e-3, FillRule::kEvenOdd);
  ASSERT_TRUE(xored.ok()) << xored.status();
  ASSERT_EQ(xored->pockets.size(), 1u);
  ASSERT_EQ(xored->pockets[0].pocket.islands.size(), 1u);
  EXPECT_NEAR(TotalArea(*xored), 200.0 - 9.0 * M_PI, 1e-9);
  absl::StatusOr<Region> united = ResolveRegion(groups, 1e-3, FillRule::kNonZero);
  ASSERT_TRUE(united.ok()) << united.status();
  ASSERT_EQ(united->pockets.size(), 1u);
  EXPECT_TRUE(united->pockets[0].pocket.islands.empty());
  EXPECT_NEAR(TotalArea(*united), 200.0, 1e-9);
  // Two overlapping rectangles as two elements, combined even-odd: the two
  // L-shapes of the symmetric difference (area 2 * 75).
  const std::vector<LoopGroup> overlapping = {Group({Rect(0, 0, 10, 10)}, FillRule::kNonZero, 0),
                                              Group({Rect(5, 5, 15, 15)}, FillRule::kNonZero, 1)};
  absl::StatusOr<Region> ls = ResolveRegion(overlapping, 1e-3, FillRule::kEvenOdd);
  ASSERT_TRUE(ls.ok()) << ls.status();
  EXPECT_EQ(ls->pockets.size(), 2u);
  EXPECT_NEAR(TotalArea(*ls), 150.0, 1e-9);
  EXPECT_TRUE(AnyNoteMentions(*ls, "between elements"));
}

TEST(ResolveRegionTest, CardDrawnThreeTimesSlightlyOffset) {
  std::vector<Loop> cards;
  for (int k = 0; k < 3; ++k)
    cards.push_back(RoundedRect(0.3 * k, 0.2 * k, 85.6 + 0.3 * k, 54 + 0.2 * k, 3.0));
  const Region even = Check({Group(cards, FillRule::kEvenOdd)}, 1e-3);
  EXPECT_GT(even.pockets.size(), 1u);
  const Region nonzero = Check({Group(cards, FillRule::kNonZero)}, 1e-3);
  ASSERT_EQ(nonzero.pockets.size(), 1u);
  EXPECT_TRUE(nonzero.pockets[0].pocket.islands.empty());
  // The union keeps arcs as arcs of the input's corner circles.
  int arcs = 0;
  for (const Segment& s : nonzero.pockets[0].pocket.boundary.segments) {
    if (const Arc* a = std::get_if<Arc>(&s)) {
      EXPECT_DOUBLE_EQ(a->radius, 3.0);
      ++arcs;
    }
  }
  EXPECT_GE(arcs, 4);
}

TEST(ResolveRegionTest, ShadowOutline) {
  // An outline as a bulge polyline and its shadow, the same shape moved by
  // (1.5, -1), as a drawing program exports them.
  auto shape = [](Vec2 o) {
    Loop l;
    Polyline p;
    for (Vec2 v : {Vec2{0, 0}, Vec2{30, 0}, Vec2{30, 20}, Vec2{10, 20}, Vec2{0, 10}, Vec2{0, 0}}) {
      p.points.push_back(v + o);
    }
    p.bulges = {0.0, 0.4, 0.0, -0.3, 0.0};
    l.segments.push_back(p);
    return l;
  };
  const std::vector<LoopGroup> groups = {
      Group({shape({0, 0}), shape({1.5, -1})}, FillRule::kEvenOdd)};
  const Region r = Check(groups, 1e-3);
  EXPECT_GE(r.pockets.size(), 2u);
  const Region u = Check({Group({shape({0, 0}), shape({1.5, -1})}, FillRule::kNonZero)}, 1e-3);
  EXPECT_EQ(u.pockets.size(), 1u);
}

TEST(ResolveRegionTest, CircleDrawnTwiceCountsOnce) {
  // The same circle as one arc, then clockwise from another start as two.
  Loop twice;
  twice.segments.push_back(Arc{{5, 5}, 4, 1.0, -kPi});
  twice.segments.push_back(Arc{{5, 5}, 4, 1.0 - kPi, -kPi});
  const std::vector<LoopGroup> groups = {
      Group({Circle({5, 5}, 4), std::move(twice)}, FillRule::kEvenOdd, 7)};
  const std::vector<LoopGroup> once = {Group({Circle({5, 5}, 4)}, FillRule::kEvenOdd, 7)};
  const Region r = Check(groups, 1e-3, &once);
  ASSERT_EQ(r.pockets.size(), 1u);
  EXPECT_TRUE(SameLoop(r.pockets[0].pocket.boundary, Circle({5, 5}, 4)));
  EXPECT_NEAR(TotalArea(r), kPi * 16, 1e-9);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_EQ(r.notes[0].sources, (std::vector<uint32_t>{8, 7}));
  EXPECT_NE(r.notes[0].message.find("drawn again"), std::string::npos);
  // In two groups the copies are kept (each group's rule needs its loops):
  // the shared curve is merged and classified once, and the one pocket is
  // the first circle again (its two pieces joined back into its segment).
  const Region u = Check({Group({Circle({5, 5}, 4)}, FillRule::kEvenOdd, 0),
                          Group({Circle({5, 5}, 4, 2.5, false)}, FillRule::kNonZero, 1)},
                         1e-3);
  ASSERT_EQ(u.pockets.size(), 1u);
  EXPECT_TRUE(SameLoop(u.pockets[0].pocket.boundary, Circle({5, 5}, 4)));
  EXPECT_TRUE(AnyNoteMentions(u, "run together"));
}

TEST(ResolveRegionTest, RectangleAndCrossingCircle) {
  // The circle of radius 4.5 about (10, 5) crosses the rectangle's side
  // x = 12 at y = 5 ± sqrt(4.5² - 2²) and nothing else.
  const Vec2 c{10, 5};
  const double r2 = 4.5 * 4.5, y = std::sqrt(r2 - 4.0);
  for (FillRule rule : {FillRule::kEvenOdd, FillRule::kNonZero}) {
    const Region r = Check({Group({Rect(0, 0, 12, 10), Circle(c, 4.5)}, rule)}, 1e-4);
    EXPECT_TRUE(HasVertex(r, {12, 5 + y}, 1e-12));
    EXPECT_TRUE(HasVertex(r, {12, 5 - y}, 1e-12));
    // The circle's cap beyond x = 12 (chord at distance 2 from the centre).
    const double cap = r2 * std::acos(2.0 / 4.5) - 2 * y;
    const double expected = rule == FillRule::kNonZero ? 120 + cap : 120 + cap - (r2 * kPi - cap);
    EXPECT_NEAR(TotalArea(r), expected, 1e-9);
    for (const RegionPocket& p : r.pockets) {
      for (const Loop* l : {&p.pocket.boundary}) {
        for (const Segment& s : l->segments) {
          if (const Arc* a = std::get_if<Arc>(&s)) {
            EXPECT_EQ(a->center, c);
            EXPECT_EQ(a->radius, 4.5);
          }
        }
      }
    }
  }
}

TEST(ResolveRegionTest, LensOfTwoCircles) {
  // Circles of radius 10 about (0, 0) and (12, 0) cross at (6, ±8).
  const double lens = 2 * (100 * std::acos(0.6) - 6 * 8);
  const Region even =
      Check({Group({Circle({0, 0}, 10), Circle({12, 0}, 10, 2.0)}, FillRule::kEvenOdd)}, 1e-4);
  ASSERT_EQ(even.pockets.size(), 2u);
  EXPECT_NEAR(TotalArea(even), 200 * kPi - 2 * lens, 1e-9);
  EXPECT_TRUE(HasVertex(even, {6, 8}, 1e-12));
  EXPECT_TRUE(HasVertex(even, {6, -8}, 1e-12));
  const Region both =
      Check({Group({Circle({0, 0}, 10), Circle({12, 0}, 10, 2.0)}, FillRule::kNonZero)}, 1e-4);
  ASSERT_EQ(both.pockets.size(), 1u);
  EXPECT_NEAR(TotalArea(both), 200 * kPi - lens, 1e-9);
}

TEST(ResolveRegionTest, CircleCrossingAnIsland) {
  const std::vector<LoopGroup> groups = {Group(
      {Rect(0, 0, 100, 100), Rect(40, 40, 60, 60), Circle({60, 50}, 15)}, FillRule::kEvenOdd)};
  const Region r = Check(groups, 1e-3);
  EXPECT_GE(r.pockets.size(), 2u);
  const Region u =
      Check({Group({Rect(0, 0, 100, 100)}, FillRule::kEvenOdd),
             Group({Rect(40, 40, 60, 60, false), Circle({60, 50}, 15)}, FillRule::kEvenOdd, 5)},
            1e-3);
  ASSERT_EQ(u.pockets.size(), 1u);
  EXPECT_TRUE(u.pockets[0].pocket.islands.empty());
  EXPECT_NEAR(TotalArea(u), 10000.0, 1e-9);
}

TEST(ResolveRegionTest, LoopsTouchingAlongAnEdgeMergeOnce) {
  // Rectangles sharing part of an edge: either rule gives their union.
  for (FillRule rule : {FillRule::kEvenOdd, FillRule::kNonZero}) {
    const Region r = Check({Group({Rect(0, 0, 10, 10), Rect(10, 2, 20, 8)}, rule)}, 1e-3);
    ASSERT_EQ(r.pockets.size(), 1u);
    EXPECT_NEAR(TotalArea(r), 160.0, 1e-9);
    EXPECT_EQ(r.pockets[0].pocket.boundary.segments.size(), 8u);
    EXPECT_TRUE(AnyNoteMentions(r, "run together"));
  }
  // A half disc inside a circle, along its arc: even-odd leaves the other
  // half.
  Loop half;
  half.segments.push_back(Arc{{0, 0}, 10, -kPi / 2, kPi});
  half.segments.push_back(Line{{0, 10}, {0, -10}});
  const Region h = Check({Group({Circle({0, 0}, 10), std::move(half)}, FillRule::kEvenOdd)}, 1e-3);
  ASSERT_EQ(h.pockets.size(), 1u);
  EXPECT_NEAR(TotalArea(h), 50 * kPi, 1e-9);
}

TEST(ResolveRegionTest, NestedLoopsThatMeetNothingPassThroughUnchanged) {
  Loop poly;
  poly.segments.push_back(Polyline{{{2, 2}, {30, 2}, {30, 30}, {2, 30}, {2, 2}}, {0, 0.2, 0, 0}});
  Loop cubic;
  cubic.segments.push_back(CubicBezier{{60, 60}, {70, 70}, {80, 75}, {90, 60}});
  cubic.segments.push_back(Line{{90, 60}, {60, 60}});
  const std::vector<Loop> loops = {Rect(0, 0, 100, 100), poly, Circle({16, 16}, 5, 0.5), cubic};
  const Region r = Check({Group(loops, FillRule::kEvenOdd)}, 1e-3);
  ASSERT_EQ(r.pockets.size(), 2u);
  const Pocket& outer = r.pockets[0].pocket;
  EXPECT_TRUE(SameLoop(outer.boundary, loops[0]));
  ASSERT_EQ(outer.islands.size(), 2u);
  EXPECT_TRUE(SameLoop(outer.islands[0], loops[1]));
  EXPECT_TRUE(SameLoop(outer.islands[1], loops[3]));
  EXPECT_TRUE(SameLoop(r.pockets[1].pocket.boundary, loops[2]));
  EXPECT_TRUE(r.notes.empty());
}

TEST(ResolveRegionTest, SplineCrossingALine) {
  Loop blob;
  blob.segments.push_back(CubicBezier{{0, 0}, {10, 20}, {20, -10}, {30, 10}});
  blob.segments.push_back(Line{{30, 10}, {30, 25}});
  blob.segments.push_back(Line{{30, 25}, {0, 25}});
  blob.segments.push_back(Line{{0, 25}, {0, 0}});
  const std::vector<LoopGroup> groups = {Group({blob, Rect(-5, 3, 35, 6)}, FillRule::kEvenOdd)};
  const Region r = Check(groups, 1e-4);
  int cubics = 0;
  for (const RegionPocket& p : r.pockets) {
    for (const Segment& s : p.pocket.boundary.segments) {
      cubics += std::holds_alternative<CubicBezier>(s);
    }
  }
  EXPECT_GE(cubics, 3);
  // A rational spline (an exact NURBS circle) crossing a line stays rational.
  Nurbs circle;
  circle.degree = 2;
  const double h = std::sqrt(0.5);
  for (Vec2 p : {Vec2{1, 0}, Vec2{1, 1}, Vec2{0, 1}, Vec2{-1, 1}, Vec2{-1, 0}, Vec2{-1, -1},
                 Vec2{0, -1}, Vec2{1, -1}, Vec2{1, 0}}) {
    circle.control_points.push_back(p * 10.0);
  }
  circle.weights = {1, h, 1, h, 1, h, 1, h, 1};
  circle.knots = {0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4};
  Loop nurbs;
  nurbs.segments.push_back(circle);
  const Region n = Check({Group({nurbs, Rect(-3, -20, 3, 20)}, FillRule::kNonZero)}, 1e-4);
  ASSERT_EQ(n.pockets.size(), 1u);
  // Exact area: disc plus the two rectangle ends beyond it.
  const double inside = 2 * (100 * std::asin(0.3) + 3 * std::sqrt(91.0));  // strip within disc
  EXPECT_NEAR(TotalArea(n), 100 * kPi + 240 - inside, 1e-7);
  bool rational = false;
  for (const Segment& s : n.pockets[0].pocket.boundary.segments) {
    if (const Nurbs* p = std::get_if<Nurbs>(&s)) rational = rational || !p->weights.empty();
  }
  EXPECT_TRUE(rational);
}

TEST(ResolveRegionTest, SquaresTouchingAtACornerAreTwoPockets) {
  const Region r =
      Check({Group({Rect(0, 0, 10, 10), Rect(10, 10, 20, 20)}, FillRule::kNonZero)}, 1e-3);
  ASSERT_EQ(r.pockets.size(), 2u);
  EXPECT_NEAR(TotalArea(r), 200.0, 1e-9);
}

// RandomLoops returns n seeded random shapes: circles and star-shaped
// polygons of 3 to 6 corners, counter-clockwise unless `mixed`.
std::vector<Loop> RandomLoops(std::mt19937* rng, int n, bool mixed) {
  std::uniform_real_distribution<double> pos(0.0, 100.0), size(5.0, 30.0), angle(0.0, 2 * kPi);
  std::vector<Loop> loops;
  for (int k = 0; k < n; ++k) {
    const Vec2 c{pos(*rng), pos(*rng)};
    const bool ccw = !mixed || k % 2 == 0;
    if (k % 3 == 0) {
      const double r = size(*rng);
      loops.push_back(Circle(c, r, angle(*rng), ccw));
      continue;
    }
    const int corners = 3 + k % 4;
    const double r = size(*rng), a0 = angle(*rng);
    std::vector<Vec2> v;
    for (int i = 0; i < corners; ++i) {
      const double a = a0 + 2 * kPi * i / corners;
      v.push_back(c + Vec2{std::cos(a), std::sin(a)} * (r * (0.6 + 0.4 * (i % 2))));
    }
    if (!ccw) std::reverse(v.begin(), v.end());
    Loop l;
    for (int i = 0; i < corners; ++i) l.segments.push_back(Line{v[i], v[(i + 1) % corners]});
    loops.push_back(l);
  }
  return loops;
}

// SharpestCrossing returns the smallest angle (radians) at which chords
// (within kDeviation) of two different loops cross: below about 1° the
// region has a spike that CheckPocket refuses.
double SharpestCrossing(const std::vector<Loop>& loops) {
  struct Chord {
    Vec2 a, b;
    size_t loop;
  };
  std::vector<Chord> chords;
  for (size_t i = 0; i < loops.size(); ++i) {
    const ClipperLib::Path p = Flatten(loops[i]);
    for (size_t k = 0; k < p.size(); ++k) {
      const ClipperLib::IntPoint &u = p[k], &v = p[(k + 1) % p.size()];
      chords.push_back({{u.X / kScale, u.Y / kScale}, {v.X / kScale, v.Y / kScale}, i});
    }
  }
  double best = kPi;
  for (size_t i = 0; i < chords.size(); ++i) {
    for (size_t j = i + 1; j < chords.size(); ++j) {
      const Chord &c = chords[i], &d = chords[j];
      if (c.loop == d.loop) continue;
      const Vec2 dc = c.b - c.a, dd = d.b - d.a;
      const double s1 = Cross(dc, d.a - c.a), s2 = Cross(dc, d.b - c.a);
      const double s3 = Cross(dd, c.a - d.a), s4 = Cross(dd, c.b - d.a);
      if ((s1 > 0) == (s2 > 0) || (s3 > 0) == (s4 > 0)) continue;
      const double sine = std::abs(Cross(dc, dd)) / (Norm(dc) * Norm(dd));
      best = std::min(best, std::asin(std::min(1.0, sine)));
    }
  }
  return best;
}

// RandomLoopsCrossingClearly is RandomLoops resampled until every crossing
// is at more than 2° (chords deviate from the curves' tangents by < 0.4°).
std::vector<Loop> RandomLoopsCrossingClearly(std::mt19937* rng, int n, bool mixed) {
  for (;;) {
    std::vector<Loop> loops = RandomLoops(rng, n, mixed);
    if (SharpestCrossing(loops) > 2.0 * kPi / 180) return loops;
  }
}

TEST(ResolveRegionTest, RandomUnionsMatchClipper) {
  // Non-zero over counter-clockwise loops is their union: it pinches only
  // where curves are tangent (never, for random shapes), so every case must
  // resolve.
  std::mt19937 rng(20260417);
  for (int round = 0; round < 16; ++round) {
    SCOPED_TRACE(round);
    const std::vector<Loop> loops = RandomLoopsCrossingClearly(&rng, 7, false);
    Check({Group(loops, FillRule::kNonZero)}, 1e-4);
    // The same loops in two groups, united.
    std::vector<Loop> a(loops.begin(), loops.begin() + 3), b(loops.begin() + 3, loops.end());
    Check({Group(a, FillRule::kNonZero, 0), Group(b, FillRule::kNonZero, 3)}, 1e-4);
  }
}

TEST(ResolveRegionTest, RandomEvenOddAndMixedWindingMatchClipperOrReportARealPinch) {
  // Even-odd (and non-zero over loops of both directions) regions often have
  // a hole that touches its outline where two loops cross; no pocket can
  // represent that, so ResolveRegion must refuse, and the point it names
  // must be a point where Clipper's region touches itself (two separate
  // inside sectors on a small circle around it).
  std::mt19937 rng(7);
  int resolved = 0, refused = 0;
  for (int round = 0; round < 24; ++round) {
    SCOPED_TRACE(round);
    const bool even = round % 2 == 0;
    const std::vector<LoopGroup> groups = {Group(RandomLoopsCrossingClearly(&rng, 6, !even),
                                                 even ? FillRule::kEvenOdd : FillRule::kNonZero)};
    absl::StatusOr<Region> r = ResolveRegion(groups, 1e-4);
    if (r.ok()) {
      ++resolved;
      Check(groups, 1e-4);
      continue;
    }
    ++refused;
    const std::string m(r.status().message());
    const size_t at = m.find("pinches to a point at (");
    ASSERT_NE(at, std::string::npos) << m;
    double x = 0, y = 0;
    ASSERT_EQ(std::sscanf(m.c_str() + at + 23, "%lf, %lf", &x, &y), 2) << m;
    const Reference ref = ClipperRegion(groups);
    int runs = 0;
    bool prev = false;
    for (int k = 0; k <= 256; ++k) {
      const double a = 2 * kPi * k / 256;
      const ClipperLib::IntPoint p{std::llround((x + 0.01 * std::cos(a)) * kScale),
                                   std::llround((y + 0.01 * std::sin(a)) * kScale)};
      int inside = 0;
      for (const ClipperLib::Path& path : ref.paths) {
        inside ^= ClipperLib::PointInPolygon(p, path) != 0;
      }
      if (k > 0 && inside && !prev) ++runs;
      prev = inside;
    }
    EXPECT_GE(runs, 2) << m;
  }
  EXPECT_GT(resolved, 0);
}

TEST(ResolveRegionTest, TenThousandLoopsThatMeetNothingPassThrough) {
  // A plate with 100 x 100 holes: one pocket, every hole an island, as drawn.
  std::vector<Loop> loops = {Rect(0, 0, 1010, 1010)};
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j) loops.push_back(Circle({10.0 + 10 * i, 10.0 + 10 * j}, 3));
  }
  absl::StatusOr<Region> r = ResolveRegion({Group(loops, FillRule::kEvenOdd)}, 1e-3);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->pockets.size(), 1u);
  ASSERT_EQ(r->pockets[0].pocket.islands.size(), 10000u);
  for (size_t k = 0; k < 10000; ++k) {
    ASSERT_TRUE(SameLoop(r->pockets[0].pocket.islands[k], loops[k + 1])) << k;
  }
  EXPECT_TRUE(r->notes.empty());
}

TEST(ResolveRegionTest, BadToleranceIsRefused) {
  const std::vector<LoopGroup> groups = {Group({Rect(0, 0, 1, 1)}, FillRule::kEvenOdd)};
  for (double t : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    absl::StatusOr<Region> r = ResolveRegion(groups, t);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find("tolerance"), std::string::npos);
  }
}

TEST(ResolveRegionTest, CoordinatesTooFarForTheToleranceAreRefused) {
  // 1e13 from the origin at tolerance 1e-3: a double's spacing there (~0.002)
  // is coarser than the tolerance, so no crossing could be resolved.
  absl::StatusOr<Region> r =
      ResolveRegion({Group({Rect(1e13, 0, 1e13 + 10, 10)}, FillRule::kEvenOdd, 5)}, 1e-3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("loop 5 reaches beyond"), std::string::npos) << r.status();
}

TEST(ResolveRegionTest, OpenLoopIsRefusedByItsSource) {
  Loop open = Rect(0, 0, 10, 10);
  std::get<Line>(open.segments[3]).end = {0, 1};
  absl::StatusOr<Region> r = ResolveRegion({Group({open}, FillRule::kEvenOdd, 42)}, 1e-3);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("loop 42 is not closed"), std::string::npos);
}

TEST(ResolveRegionTest, IslandTouchingTheBoundaryAtOnePointIsRefused) {
  // The circle of radius 5 about (5, 0) touches the circle of radius 10
  // about the origin from inside at (10, 0): the region would pinch.
  absl::StatusOr<Region> r = ResolveRegion(
      {Group({Circle({0, 0}, 10, 1.0), Circle({5, 0}, 5, 2.0)}, FillRule::kEvenOdd, 3)}, 1e-3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("pinches"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("(10, 0)"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("loops 3, 4"), std::string::npos) << r.status();
}

TEST(ResolveRegionTest, SpikeSharperThanCheckPocketAllowsIsRefused) {
  // A triangle whose corner pokes 0.02 past a rectangle's side, crossing it
  // at about 0.6°: the union has a spike no pocket may have.
  Loop tri;
  const Vec2 a{-5, 10.02}, b{5, 10.02}, c{0, 0};
  const Vec2 far{200, 10.02 - 200 * std::tan(0.6 * kPi / 180)};
  tri.segments = {Line{a, b}, Line{b, far}, Line{far, c}, Line{c, a}};
  absl::StatusOr<Region> r =
      ResolveRegion({Group({Rect(-100, 0, 300, 10), tri}, FillRule::kNonZero, 1)}, 1e-3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("does not form a valid pocket"), std::string::npos)
      << r.status();
  EXPECT_NE(r.status().message().find("loops 1, 2"), std::string::npos) << r.status();
}

TEST(ResolveRegionTest, EverythingCancelledIsEmptyWithANote) {
  // Even-odd: a rectangle and its two halves cover every point twice.
  const std::vector<LoopGroup> groups = {
      Group({Rect(0, 0, 10, 10), Rect(0, 0, 5, 10), Rect(5, 0, 10, 10)}, FillRule::kEvenOdd)};
  absl::StatusOr<Region> r = ResolveRegion(groups, 1e-3);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->pockets.empty());
  EXPECT_TRUE(AnyNoteMentions(*r, "encloses nothing"));
  // Non-zero: a circle inside a rectangle drawn the same way has winding 2
  // inside, so it is no island; it is dropped with a note.
  absl::StatusOr<Region> inside =
      ResolveRegion({Group({Rect(0, 0, 10, 10), Circle({5, 5}, 2)}, FillRule::kNonZero)}, 1e-3);
  ASSERT_TRUE(inside.ok()) << inside.status();
  ASSERT_EQ(inside->pockets.size(), 1u);
  EXPECT_TRUE(inside->pockets[0].pocket.islands.empty());
  EXPECT_TRUE(AnyNoteMentions(*inside, "dropped"));
  // The same drawn clockwise is an island.
  absl::StatusOr<Region> hole = ResolveRegion(
      {Group({Rect(0, 0, 10, 10), Circle({5, 5}, 2, 0.0, false)}, FillRule::kNonZero)}, 1e-3);
  ASSERT_TRUE(hole.ok()) << hole.status();
  ASSERT_EQ(hole->pockets.size(), 1u);
  EXPECT_EQ(hole->pockets[0].pocket.islands.size(), 1u);
}

}  // namespace
}  // namespace pocketing
