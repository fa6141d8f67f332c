// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/machining.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/contour.h"
#include "core/coverage.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

constexpr double kTol = 1e-3;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Event is one call of a sink, in order: a level or a batch of passes.
struct Event {
  bool is_level = false;
  uint32_t count = 0;
};

struct Plan {
  absl::Status status;
  Boundary boundary;
  double r = 0.0, s = 0.0;
  MachiningOptions options;
  std::vector<OffsetLevel> levels;
  std::vector<MachiningPass> passes;
  std::vector<Event> events;
  MachiningSummary summary;
};

Plan RunPlan(const Pocket& pocket, double r, double s, MachiningOptions options) {
  Plan plan;
  plan.r = r;
  plan.s = s;
  plan.options = options;
  const auto defects = CheckPocket(pocket, kTol);
  EXPECT_TRUE(defects.empty());
  plan.boundary = Boundary::Build(pocket, kTol);
  ToolpathOptions o;
  o.tool_radius = r;
  o.stepover = s;
  o.tolerance = kTol;
  const Grid grid = PlanGrid(plan.boundary.bounds(), o, uint64_t{1} << 24);
  absl::StatusOr<MachiningSummary> result = GenerateMachiningPlan(
      plan.boundary, o, options, grid,
      [&plan](OffsetLevel&& level) {
        plan.levels.push_back(level);
        plan.events.push_back({true, 1});
        return true;
      },
      [&plan](std::vector<MachiningPass>&& batch) {
        plan.events.push_back({false, static_cast<uint32_t>(batch.size())});
        for (MachiningPass& p : batch) plan.passes.push_back(std::move(p));
        return true;
      });
  plan.status = result.status();
  if (result.ok()) plan.summary = std::move(*result);
  return plan;
}

MachiningOptions Defaults() {
  MachiningOptions o;
  o.entry_depth = 2.0;
  return o;
}

// Coarse coverage for the tests about order, direction and links on the
// 500-wide pockets (h = 0.625 instead of R/16).
MachiningOptions CoarseCoverage() {
  MachiningOptions o = Defaults();
  o.coverage_resolution = 0.625;
  return o;
}

double SegmentDistance(const Segment& s, Vec2 q) {
  if (const Arc* a = std::get_if<Arc>(&s)) {
    return ClosestPointOnArc(a->center, a->radius, a->start_angle, a->sweep_angle, q).distance;
  }
  const Line& l = std::get<Line>(s);
  return ClosestPointOnLine(l.start, l.end, q).distance;
}

// CutPaths is what has been cut before a pass, measured by brute force.
struct CutPaths {
  std::vector<Segment> segments;
  double Distance(Vec2 q) const {
    double best = kInf;
    for (const Segment& s : segments) best = std::min(best, SegmentDistance(s, q));
    return best;
  }
  void Add(const MachiningPass& p) {
    segments.insert(segments.end(), p.segments.begin(), p.segments.end());
    if (p.entry.kind == EntryKind::kHelix) {
      const Vec2 d = p.start() - p.entry.center;
      segments.push_back(
          Arc{p.entry.center, p.entry.radius, std::atan2(d.y, d.x), 2.0 * std::numbers::pi});
    }
  }
};

double WallOffset(const Plan& plan, const MachiningPass& p) {
  return p.kind == PassKind::kFinish ? plan.r : plan.r + plan.options.stock_to_leave;
}

// ExpectValidPlan checks what every plan must satisfy, independently of the
// planner's own machinery: each pass is a chained path whose points lie on
// its segments, a contour pass is its level's contour, links join the
// previous end to the next start, entries follow retracts and fit, and every
// stay-down link, sampled every `spacing`, keeps phi >= W_link - tol and
// stays within R + tol of the paths already cut (except its final lead-in).
// Returns the number of stay-down links checked.
int ExpectValidPlan(const Plan& plan, double spacing) {
  const double lead_in = plan.options.lead_in < 0.0 ? plan.r : plan.options.lead_in;
  CutPaths cut;
  int checked = 0;
  Vec2 previous_end;
  for (size_t i = 0; i < plan.passes.size(); ++i) {
    const MachiningPass& p = plan.passes[i];
    SCOPED_TRACE(::testing::Message()
                 << "pass " << i << " level " << p.level << " contour " << p.contour);
    EXPECT_FALSE(p.points.empty());
    // Chained segments, points on them.
    for (size_t k = 0; k + 1 < p.segments.size(); ++k) {
      EXPECT_LT(Distance(EndPoint(p.segments[k]), StartPoint(p.segments[k + 1])), 1e-9);
    }
    if (!p.segments.empty()) {
      EXPECT_LT(Distance(StartPoint(p.segments.front()), p.start()), 1e-9);
      if (p.closed) {
        EXPECT_LT(Distance(EndPoint(p.segments.back()), p.start()), 1e-9);
      } else {
        EXPECT_LT(Distance(EndPoint(p.segments.back()), p.end()), 1e-9);
      }
    }
    for (Vec2 q : p.points) {
      double d = kInf;
      for (const Segment& s : p.segments) d = std::min(d, SegmentDistance(s, q));
      if (!p.segments.empty()) {
        EXPECT_LT(d, 1e-9);
      }
    }
    // A contour pass is its contour (same points within the chord tolerance).
    if (p.kind == PassKind::kRoughing) {
      const Contour& source = plan.levels.at(p.level).contours.at(p.contour);
      for (size_t k = 0; k < p.points.size(); k += 7) {
        double d = kInf;
        const size_t n = source.points.size();
        for (size_t j = 0; j < n; ++j) {
          d = std::min(d,
                       ClosestPointOnLine(source.points[j], source.points[(j + 1) % n], p.points[k])
                           .distance);
        }
        EXPECT_LT(d, 2.0 * kTol);
      }
      EXPECT_EQ(p.is_hole, source.is_hole);
      EXPECT_DOUBLE_EQ(p.offset, plan.levels.at(p.level).offset);
    }
    // Links.
    EXPECT_EQ(p.link.to, p.start());
    if (i == 0) {
      EXPECT_EQ(p.link.kind, LinkKind::kRetract);
    } else {
      EXPECT_EQ(p.link.from, previous_end);
    }
    if (p.link.kind == LinkKind::kStayDown) {
      EXPECT_EQ(p.entry.kind, EntryKind::kNone);
      const double wall = WallOffset(plan, p);
      const double length = Distance(p.link.from, p.link.to);
      const int samples = static_cast<int>(std::ceil(length / spacing));
      for (int k = 0; k <= samples; ++k) {
        const double t = samples == 0 ? 0.0 : static_cast<double>(k) / samples;
        const Vec2 x = Lerp(p.link.from, p.link.to, t);
        EXPECT_GE(plan.boundary.SignedDistance(x), wall - kTol) << x.x << " " << x.y;
        if ((1.0 - t) * length > lead_in) {
          EXPECT_LE(cut.Distance(x), plan.r + kTol) << x.x << " " << x.y;
        }
      }
      ++checked;
    }
    // Entries.
    if (p.entry.kind == EntryKind::kHelix) {
      EXPECT_NEAR(Distance(p.entry.center, p.start()), p.entry.radius, 1e-9);
      EXPECT_GE(plan.boundary.SignedDistance(p.entry.center),
                WallOffset(plan, p) + p.entry.radius - kTol);
      EXPECT_GT(p.entry.radius, 0.0);
      EXPECT_LE(p.entry.radius, plan.r);
      EXPECT_EQ(p.entry.counter_clockwise, plan.options.cut_direction == CutDirection::kClimb);
    }
    if (p.entry.kind == EntryKind::kRamp) {
      double length = 0.0;
      for (const Segment& s : p.segments) length += Length(s);
      EXPECT_GE(length, p.entry.ramp_length);
      EXPECT_NEAR(p.entry.ramp_length,
                  plan.options.entry_depth / (2.0 * std::tan(plan.options.entry_angle)), 1e-12);
    }
    if (p.entry.kind == EntryKind::kNone && p.link.kind == LinkKind::kRetract) {
      // Straight down only onto material already cut.
      EXPECT_LE(cut.Distance(p.start()), kTol);
    }
    cut.Add(p);
    previous_end = p.end();
  }
  // The summary counts what the passes say.
  uint32_t stay = 0, retract = 0, helix = 0, ramp = 0, plunge = 0;
  for (const MachiningPass& p : plan.passes) {
    (p.link.kind == LinkKind::kStayDown ? stay : retract)++;
    helix += p.entry.kind == EntryKind::kHelix;
    ramp += p.entry.kind == EntryKind::kRamp;
    plunge += p.entry.kind == EntryKind::kPlunge;
  }
  EXPECT_EQ(plan.summary.stay_down_links, stay);
  EXPECT_EQ(plan.summary.retracts, retract);
  EXPECT_EQ(plan.summary.helix_entries, helix);
  EXPECT_EQ(plan.summary.ramp_entries, ramp);
  EXPECT_EQ(plan.summary.plunge_entries, plunge);
  return checked;
}

std::vector<Feature> PlanFeatures(const Plan& plan) {
  std::vector<Feature> features;
  for (const MachiningPass& p : plan.passes) {
    AppendPathFeatures(p.points, p.segments, p.closed, &features);
    if (p.entry.kind == EntryKind::kHelix) {
      Feature f;
      f.kind = FeatureKind::kArc;
      f.center = p.entry.center;
      f.radius = p.entry.radius;
      f.sweep_angle = 2.0 * std::numbers::pi;
      features.push_back(f);
    }
  }
  return features;
}

// Recomputes the plan's coverage from its passes alone.
CoverageReport Recompute(const Plan& plan, double h) {
  PocketField field(plan.boundary, GridFor(plan.boundary.bounds(), h));
  EXPECT_TRUE(field.Solve());
  CoverageOptions o;
  o.tool_radius = plan.r;
  o.reach_offset = plan.r + (plan.options.finish_pass ? 0.0 : plan.options.stock_to_leave);
  o.tolerance = kTol;
  absl::StatusOr<CoverageReport> report = ComputeCoverage(field, PlanFeatures(plan), o);
  EXPECT_TRUE(report.ok());
  return report.ok() ? *report : CoverageReport{};
}

Pocket Square(double half) {
  Pocket pocket;
  pocket.boundary = RectangleLoop(-half, -half, half, half);
  return pocket;
}

// ---------------------------------------------------------------------------
// Residuals.

// S = 1.9R on a square: residual cusps at the corners of every gap between
// levels (and at the centre); clear_residuals removes them all, and a
// recomputation from the passes alone on a different grid agrees.
TEST(MachiningTest, SquareNearTwoRHasCornerResidualsThatClearingRemoves) {
  const double r = 5.0, s = 9.5;
  // Plunge entries: no helix bore cuts into a cusp, so every corner cusp is
  // the analytic one.
  MachiningOptions o = Defaults();
  o.entry = EntryKind::kPlunge;
  Plan plain = RunPlan(Square(50), r, s, o);
  ASSERT_TRUE(plain.status.ok()) << plain.status;
  const CoverageReport& before = plain.summary.coverage;
  int corner_regions = 0;
  for (const ResidualRegion& region : before.regions) {
    const Vec2 c = region.deepest_point;
    if (std::abs(std::abs(c.x) - std::abs(c.y)) < 0.1 && Norm(c) > 5.0) {
      ++corner_regions;
      EXPECT_NEAR(region.cusp_height, s * (2.0 - std::sqrt(2.0)) - r, 0.01);
    }
  }
  EXPECT_EQ(corner_regions, 16);
  EXPECT_GT(before.residual_area, 16 * 2.0);
  EXPECT_EQ(plain.summary.residual_passes, 0u);
  ExpectValidPlan(plain, 0.05);

  MachiningOptions clear = Defaults();
  clear.clear_residuals = true;
  Plan cleared = RunPlan(Square(50), r, s, clear);
  ASSERT_TRUE(cleared.status.ok()) << cleared.status;
  EXPECT_TRUE(cleared.summary.coverage.regions.empty());
  EXPECT_EQ(cleared.summary.coverage.residual_area, 0.0);
  EXPECT_GE(cleared.summary.residual_passes, 16u);
  EXPECT_GE(cleared.summary.clearing_rounds, 1u);
  ExpectValidPlan(cleared, 0.05);
  // Residual passes come after every roughing pass and start on a cut path.
  bool seen_residual = false;
  for (const MachiningPass& p : cleared.passes) {
    if (p.kind == PassKind::kResidual) seen_residual = true;
    if (seen_residual) {
      EXPECT_NE(p.kind, PassKind::kRoughing);
    }
  }
  // Every node that was residual is now within R + tol of the toolpath.
  CutPaths all;
  for (const MachiningPass& p : cleared.passes) all.Add(p);
  for (const ResidualRegion& region : before.regions) {
    for (const ResidualSample& sample : region.samples) {
      EXPECT_LE(all.Distance(sample.point), r + kTol);
    }
  }
  const CoverageReport again = Recompute(cleared, r / 13.0);
  EXPECT_TRUE(again.regions.empty()) << again.residual_area;
}

TEST(MachiningTest, SmallStepoverLeavesNoResidual) {
  MachiningOptions clear = Defaults();
  clear.clear_residuals = true;
  Plan plan = RunPlan(Square(48), 5.0, 4.0, clear);
  ASSERT_TRUE(plan.status.ok()) << plan.status;
  EXPECT_TRUE(plan.summary.coverage.regions.empty());
  EXPECT_EQ(plan.summary.coverage.max_cusp_height, 0.0);
  EXPECT_EQ(plan.summary.residual_passes, 0u);
  EXPECT_EQ(plan.summary.clearing_rounds, 0u);
  ExpectValidPlan(plan, 0.05);
}

// adapt_stepover on the same square: no residual, every step in [S/8, S],
// some strictly below S, and the corner rule S(2 - sqrt 2) <= R + tol holds
// for every step between square levels.
TEST(MachiningTest, AdaptStepoverRemovesTheResidual) {
  const double r = 5.0, s = 9.5;
  MachiningOptions adapt = Defaults();
  adapt.adapt_stepover = true;
  Plan plan = RunPlan(Square(50), r, s, adapt);
  ASSERT_TRUE(plan.status.ok()) << plan.status;
  EXPECT_TRUE(plan.summary.coverage.regions.empty()) << plan.summary.coverage.residual_area;
  ASSERT_EQ(plan.summary.stepovers.size() + 1, plan.summary.offsets.size());
  ASSERT_EQ(plan.levels.size(), plan.summary.offsets.size());
  for (size_t k = 0; k < plan.summary.stepovers.size(); ++k) {
    const double step = plan.summary.stepovers[k];
    EXPECT_GE(step, s / 8.0);
    EXPECT_LE(step, s);
    EXPECT_LE(step * (2.0 - std::sqrt(2.0)), r + kTol) << k;
    EXPECT_DOUBLE_EQ(plan.levels[k + 1].offset - plan.levels[k].offset, step);
    EXPECT_EQ(plan.levels[k].index, k);
  }
  EXPECT_DOUBLE_EQ(plan.levels[0].offset, r);
  // Parents link each level to the previous one.
  for (size_t k = 1; k < plan.levels.size(); ++k) {
    for (const Contour& c : plan.levels[k].contours) EXPECT_EQ(c.parent, 0);
  }
  ExpectValidPlan(plan, 0.05);
  const CoverageReport again = Recompute(plan, r / 13.0);
  EXPECT_TRUE(again.regions.empty()) << again.residual_area;
}

// A disc pocket whose last ring leaves the centre (radius 49.99, R = 5,
// S = 9: the last ring at 41 leaves a centre disc of radius 3.99; at radius
// 50 the next level would be the centre itself): adapt_stepover adds the
// level that removes it.
TEST(MachiningTest, AdaptStepoverClearsTheCentreOfADisc) {
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 49.99);
  Plan plain = RunPlan(pocket, 5.0, 9.0, Defaults());
  ASSERT_TRUE(plain.status.ok());
  EXPECT_EQ(plain.summary.coverage.regions.size(), 1u);
  MachiningOptions adapt = Defaults();
  adapt.adapt_stepover = true;
  Plan plan = RunPlan(pocket, 5.0, 9.0, adapt);
  ASSERT_TRUE(plan.status.ok());
  EXPECT_TRUE(plan.summary.coverage.regions.empty());
  // The innermost ring's radius is at most R + tol (the centre is reached).
  EXPECT_LE(49.99 - plan.summary.offsets.back(), 5.0 + kTol);
}

// ---------------------------------------------------------------------------
// Order and direction.

// The native orientation of a contour is counter-clockwise for an outer
// contour and clockwise for a hole; a pass's signed area tells which way it
// runs.
bool RunsNative(const MachiningPass& p) {
  const double area = SignedArea(p.points);
  return p.is_hole ? area < 0.0 : area > 0.0;
}

TEST(MachiningTest, DirectionFollowsOrderAndCutDirection) {
  const Pocket pocket = testing::Fig10Pocket();
  struct Case {
    MachiningOrder order;
    CutDirection direction;
    bool native;
  };
  const Case cases[] = {
      {MachiningOrder::kInsideOut, CutDirection::kClimb, true},
      {MachiningOrder::kInsideOut, CutDirection::kConventional, false},
      {MachiningOrder::kOutsideIn, CutDirection::kClimb, false},
      {MachiningOrder::kOutsideIn, CutDirection::kConventional, true},
  };
  for (const Case& c : cases) {
    MachiningOptions o = CoarseCoverage();
    o.order = c.order;
    o.cut_direction = c.direction;
    o.finish_pass = true;
    o.stock_to_leave = 0.5;
    Plan plan = RunPlan(pocket, 5.0, 8.0, o);
    ASSERT_TRUE(plan.status.ok()) << plan.status;
    int holes = 0, finish = 0;
    for (const MachiningPass& p : plan.passes) {
      if (p.kind == PassKind::kRoughing) {
        EXPECT_EQ(RunsNative(p), c.native);
        EXPECT_EQ(p.reversed, !c.native);
        holes += p.is_hole;
      } else if (p.kind == PassKind::kFinish) {
        // The finish pass cuts the stock on the wall side: native for climb.
        EXPECT_EQ(RunsNative(p), c.direction == CutDirection::kClimb);
        ++finish;
      }
    }
    EXPECT_GT(holes, 0);
    EXPECT_EQ(finish, 3);  // the outer wall and the two islands
  }
}

// For each roughing pass: which passes of the previous level's parent
// component come before it. Inside-out, none; outside-in, all.
TEST(MachiningTest, OrderRespectsTheContourTree) {
  for (MachiningOrder order : {MachiningOrder::kInsideOut, MachiningOrder::kOutsideIn}) {
    MachiningOptions o = CoarseCoverage();
    o.order = order;
    Plan plan = RunPlan(testing::Fig10Pocket(), 5.0, 8.0, o);
    ASSERT_TRUE(plan.status.ok());
    // position[level][contour] = index in the cut order.
    std::vector<std::vector<int>> position(plan.levels.size());
    for (size_t k = 0; k < plan.levels.size(); ++k) {
      position[k].assign(plan.levels[k].contours.size(), -1);
    }
    for (size_t i = 0; i < plan.passes.size(); ++i) {
      const MachiningPass& p = plan.passes[i];
      ASSERT_EQ(p.kind, PassKind::kRoughing);
      EXPECT_EQ(position[p.level][p.contour], -1);  // each contour once
      position[p.level][p.contour] = static_cast<int>(i);
    }
    size_t cut = 0;
    for (size_t k = 0; k < plan.levels.size(); ++k) {
      for (size_t c = 0; c < plan.levels[k].contours.size(); ++c) {
        EXPECT_GE(position[k][c], 0);
        cut += position[k][c] >= 0;
        const int parent = plan.levels[k].contours[c].parent;
        if (k == 0 || parent < 0) continue;
        const int mine = position[k][c], theirs = position[k - 1][parent];
        if (order == MachiningOrder::kInsideOut) {
          EXPECT_LT(mine, theirs) << k << " " << c;
        } else {
          EXPECT_GT(mine, theirs) << k << " " << c;
        }
      }
    }
    EXPECT_EQ(cut, plan.passes.size());
  }
}

// On a square (one chain of levels) the levels run deepest first inside-out
// and outermost first outside-in, and inter-level links are the stepover
// long (each start is the nearest point to the previous end).
TEST(MachiningTest, SquareLevelsRunInOrderWithShortLinks) {
  for (MachiningOrder order : {MachiningOrder::kInsideOut, MachiningOrder::kOutsideIn}) {
    MachiningOptions o = Defaults();
    o.order = order;
    Plan plan = RunPlan(Square(50), 5.0, 4.0, o);
    ASSERT_TRUE(plan.status.ok());
    ASSERT_EQ(plan.passes.size(), plan.levels.size());
    for (size_t i = 0; i < plan.passes.size(); ++i) {
      const uint32_t expected = order == MachiningOrder::kInsideOut
                                    ? static_cast<uint32_t>(plan.levels.size() - 1 - i)
                                    : static_cast<uint32_t>(i);
      EXPECT_EQ(plan.passes[i].level, expected);
      if (i > 0) {
        const MachiningPass& p = plan.passes[i];
        EXPECT_EQ(p.link.kind, LinkKind::kStayDown) << i;
        // The start is the contour's point nearest the previous end.
        double nearest = kInf;
        for (const Segment& seg : p.segments) {
          nearest = std::min(nearest, SegmentDistance(seg, p.link.from));
        }
        EXPECT_NEAR(Distance(p.link.from, p.link.to), nearest, 1e-9) << i;
        EXPECT_LE(nearest, 4.0 * std::sqrt(2.0) + 1e-9);
      }
    }
    EXPECT_EQ(plan.summary.retracts, 1u);
    EXPECT_GE(ExpectValidPlan(plan, 0.02), static_cast<int>(plan.passes.size()) - 1);
  }
}

// Islands: outside-in and inside-out cut the same contours in different
// orders, starting at opposite ends of the tree, with every contour
// reversed between them (climb), and both plans are valid.
TEST(MachiningTest, IslandsOutsideInAndInsideOutDiffer) {
  MachiningOptions in = CoarseCoverage(), out = CoarseCoverage();
  out.order = MachiningOrder::kOutsideIn;
  const Pocket pocket = testing::ThreeIslandsPocket();
  Plan a = RunPlan(pocket, 4.0, 6.0, in);
  Plan b = RunPlan(pocket, 4.0, 6.0, out);
  ASSERT_TRUE(a.status.ok());
  ASSERT_TRUE(b.status.ok());
  ASSERT_EQ(a.passes.size(), b.passes.size());
  // Inside-out starts at a leaf of the tree and ends at level 0; outside-in
  // the other way round.
  auto is_leaf = [](const Plan& p, const MachiningPass& pass) {
    if (pass.level + 1 >= p.levels.size()) return true;
    for (const Contour& c : p.levels[pass.level + 1].contours) {
      if (c.parent == pass.contour) return false;
    }
    return true;
  };
  EXPECT_TRUE(is_leaf(a, a.passes.front()));
  EXPECT_GT(a.passes.front().level, 0u);
  EXPECT_EQ(a.passes.back().level, 0u);
  EXPECT_EQ(b.passes.front().level, 0u);
  EXPECT_TRUE(is_leaf(b, b.passes.back()));
  int holes = 0;
  for (const MachiningPass& p : a.passes) {
    for (const MachiningPass& q : b.passes) {
      if (q.level != p.level || q.contour != p.contour) continue;
      EXPECT_NE(RunsNative(p), RunsNative(q));
      holes += p.is_hole;
    }
  }
  EXPECT_GE(holes, 3);
  std::vector<std::pair<uint32_t, int>> order_a, order_b;
  for (const MachiningPass& p : a.passes) order_a.push_back({p.level, p.contour});
  for (const MachiningPass& p : b.passes) order_b.push_back({p.level, p.contour});
  EXPECT_NE(order_a, order_b);
  ExpectValidPlan(a, 0.05);
  ExpectValidPlan(b, 0.05);
}

// ---------------------------------------------------------------------------
// Links.

// Every stay-down link of a pocket with islands is inside cleared material
// (the dense independent check), with the default lead-in and strictly
// without one; the strict rule cannot retract less.
TEST(MachiningTest, StayDownLinksStayInsideClearedMaterial) {
  const Pocket pocket = testing::Fig10Pocket();
  for (MachiningOrder order : {MachiningOrder::kInsideOut, MachiningOrder::kOutsideIn}) {
    MachiningOptions o = CoarseCoverage();
    o.order = order;
    o.clear_residuals = true;
    Plan lead = RunPlan(pocket, 5.0, 8.0, o);
    ASSERT_TRUE(lead.status.ok());
    EXPECT_GT(ExpectValidPlan(lead, 0.25), 10);
    o.lead_in = 0.0;
    Plan strict = RunPlan(pocket, 5.0, 8.0, o);
    ASSERT_TRUE(strict.status.ok());
    EXPECT_GT(ExpectValidPlan(strict, 0.25), 0);
    EXPECT_GE(strict.summary.retracts, lead.summary.retracts);
  }
}

// With S > R a strict rule (lead_in 0) retracts between every two levels of
// a square, since each next contour starts S > R from the last one cut; the
// default lead-in of R keeps the tool down.
TEST(MachiningTest, LeadInKeepsTheToolDownBetweenLevels) {
  MachiningOptions o = Defaults();
  Plan lead = RunPlan(Square(40), 5.0, 8.0, o);
  ASSERT_TRUE(lead.status.ok());
  EXPECT_EQ(lead.summary.retracts, 1u);
  o.lead_in = 0.0;
  Plan strict = RunPlan(Square(40), 5.0, 8.0, o);
  ASSERT_TRUE(strict.status.ok());
  EXPECT_EQ(strict.summary.retracts, strict.passes.size());
}

// ---------------------------------------------------------------------------
// Entries.

// A slot 11.6 wide for R = 5: its only level is the loop [5, 95] x [5, 6.6]
// (183.2 long) and phi never exceeds 5.8, so no helix of radius 5, 2.5 or
// 1.25 fits; a ramp does when the loop is long enough, else the tool plunges
// with a warning. A helix small enough fits.
TEST(MachiningTest, EntriesFallBackWhenTheyDoNotFit) {
  Pocket slot;
  slot.boundary = RectangleLoop(0, 0, 100, 11.6);
  MachiningOptions o = Defaults();
  o.helix_radius = 5.0;
  Plan ramp = RunPlan(slot, 5.0, 4.0, o);
  ASSERT_TRUE(ramp.status.ok()) << ramp.status;
  ASSERT_FALSE(ramp.passes.empty());
  EXPECT_EQ(ramp.passes.front().entry.kind, EntryKind::kRamp);
  EXPECT_EQ(ramp.summary.helix_entries, 0u);
  auto has_warning = [](const Plan& p, const std::string& what) {
    for (const std::string& w : p.summary.warnings) {
      if (w.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has_warning(ramp, "helix entry"));
  ExpectValidPlan(ramp, 0.05);

  o.entry_depth = 20.0;  // ramp length 20 / (2 tan 0.05) = 199.8 > 183.2
  Plan plunge = RunPlan(slot, 5.0, 4.0, o);
  ASSERT_TRUE(plunge.status.ok());
  EXPECT_EQ(plunge.passes.front().entry.kind, EntryKind::kPlunge);
  EXPECT_TRUE(has_warning(plunge, "ramp entry"));
  EXPECT_TRUE(has_warning(plunge, "plunge entry"));

  o.helix_radius = 0.7;  // phi(c) = 5.7 <= 5.8
  Plan helix = RunPlan(slot, 5.0, 4.0, o);
  ASSERT_TRUE(helix.status.ok());
  EXPECT_EQ(helix.passes.front().entry.kind, EntryKind::kHelix);
  EXPECT_DOUBLE_EQ(helix.passes.front().entry.radius, 0.7);
  ExpectValidPlan(helix, 0.05);

  o.entry = EntryKind::kPlunge;
  Plan asked = RunPlan(slot, 5.0, 4.0, o);
  ASSERT_TRUE(asked.status.ok());
  EXPECT_EQ(asked.passes.front().entry.kind, EntryKind::kPlunge);
  EXPECT_FALSE(has_warning(asked, "plunge entry"));
}

// In a roomy pocket the first pass gets the full helix, placed where it fits
// (away from the square's corners), and it runs the cut direction's way.
TEST(MachiningTest, HelixFitsAtTheFirstPassOfEachRegion) {
  for (CutDirection d : {CutDirection::kClimb, CutDirection::kConventional}) {
    MachiningOptions o = Defaults();
    o.order = MachiningOrder::kOutsideIn;
    o.cut_direction = d;
    Plan plan = RunPlan(Square(40), 5.0, 8.0, o);
    ASSERT_TRUE(plan.status.ok());
    const Entry& e = plan.passes.front().entry;
    EXPECT_EQ(e.kind, EntryKind::kHelix);
    EXPECT_DOUBLE_EQ(e.radius, 2.5);
    EXPECT_EQ(e.counter_clockwise, d == CutDirection::kClimb);
    ExpectValidPlan(plan, 0.05);
  }
}

// ---------------------------------------------------------------------------
// Stock and finish.

TEST(MachiningTest, StockAndFinishPass) {
  const double r = 5.0, s = 4.0, stock = 1.0;
  MachiningOptions o = Defaults();
  o.stock_to_leave = stock;
  Plan rough = RunPlan(Square(40), r, s, o);
  ASSERT_TRUE(rough.status.ok());
  ASSERT_FALSE(rough.levels.empty());
  EXPECT_DOUBLE_EQ(rough.levels[0].offset, r + stock);
  for (size_t k = 0; k < rough.levels.size(); ++k) {
    EXPECT_DOUBLE_EQ(rough.levels[k].offset, r + stock + k * s);
  }
  EXPECT_EQ(rough.summary.finish_passes, 0u);
  // The stock is left on purpose: not residual.
  EXPECT_TRUE(rough.summary.coverage.regions.empty());
  ExpectValidPlan(rough, 0.05);

  o.finish_pass = true;
  Plan finish = RunPlan(Square(40), r, s, o);
  ASSERT_TRUE(finish.status.ok());
  ASSERT_EQ(finish.summary.finish_passes, 1u);
  const MachiningPass& last = finish.passes.back();
  EXPECT_EQ(last.kind, PassKind::kFinish);
  EXPECT_DOUBLE_EQ(last.offset, r);
  // The finish contour is the square of half-side 40 - R, exactly.
  for (Vec2 p : last.points) {
    EXPECT_NEAR(std::max(std::abs(p.x), std::abs(p.y)), 40.0 - r, 1e-9);
  }
  // It follows the roughing with a stay-down link (the stock is within R of
  // the first level) and leaves nothing, the stock included.
  EXPECT_EQ(last.link.kind, LinkKind::kStayDown);
  EXPECT_TRUE(finish.summary.coverage.regions.empty());
  ExpectValidPlan(finish, 0.05);
}

// ---------------------------------------------------------------------------
// Streaming.

TEST(MachiningTest, OutsideInStreamsPassesWithTheLevels) {
  MachiningOptions o = Defaults();
  o.order = MachiningOrder::kOutsideIn;
  Plan out = RunPlan(Square(40), 5.0, 4.0, o);
  ASSERT_TRUE(out.status.ok());
  // A batch arrives before the last level.
  size_t last_level = 0, first_batch = out.events.size();
  for (size_t i = 0; i < out.events.size(); ++i) {
    if (out.events[i].is_level) last_level = i;
    if (!out.events[i].is_level && first_batch == out.events.size()) first_batch = i;
  }
  EXPECT_LT(first_batch, last_level);

  Plan in = RunPlan(Square(40), 5.0, 4.0, Defaults());
  ASSERT_TRUE(in.status.ok());
  // Inside-out: one batch, after every level.
  ASSERT_FALSE(in.events.back().is_level);
  EXPECT_EQ(in.events.back().count, in.passes.size());
  for (size_t i = 0; i + 1 < in.events.size(); ++i) EXPECT_TRUE(in.events[i].is_level);
}

TEST(MachiningTest, SinksCanStopTheJob) {
  const Boundary b = Boundary::Build(Square(40), kTol);
  ToolpathOptions t;
  t.tool_radius = 5.0;
  t.stepover = 4.0;
  const Grid grid = PlanGrid(b.bounds(), t, uint64_t{1} << 22);
  MachiningOptions o = Defaults();
  o.order = MachiningOrder::kOutsideIn;
  auto levels = [](OffsetLevel&&) { return true; };
  auto stop_passes = [](std::vector<MachiningPass>&&) { return false; };
  EXPECT_EQ(GenerateMachiningPlan(b, t, o, grid, levels, stop_passes).status().code(),
            absl::StatusCode::kCancelled);
  auto stop_levels = [](OffsetLevel&&) { return false; };
  EXPECT_EQ(GenerateMachiningPlan(b, t, o, grid, stop_levels, nullptr).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(
      GenerateMachiningPlan(b, t, o, grid, levels, nullptr, [] { return true; }).status().code(),
      absl::StatusCode::kCancelled);
}

TEST(MachiningTest, RejectsBadOptions) {
  const double r = 2.0;
  auto check = [r](auto mutate) {
    MachiningOptions o;
    mutate(o);
    return CheckMachiningOptions(o, r).code();
  };
  EXPECT_EQ(check([](MachiningOptions&) {}), absl::StatusCode::kOk);
  EXPECT_EQ(check([](MachiningOptions& o) { o.stock_to_leave = -1.0; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.entry_angle = 0.0; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.entry_angle = 1.6; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.helix_radius = 2.5; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.entry = EntryKind::kNone; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.entry_depth = -1.0; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.lead_in = 4.5; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.coverage_resolution = -1.0; }),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(check([](MachiningOptions& o) { o.order = static_cast<MachiningOrder>(7); }),
            absl::StatusCode::kInvalidArgument);
  const Boundary b = Boundary::Build(Square(10), kTol);
  ToolpathOptions t;
  t.tool_radius = 1.0;
  t.stepover = 3.0;
  EXPECT_EQ(
      GenerateMachiningPlan(b, t, MachiningOptions{}, GridFor(b.bounds(), 0.5), nullptr, nullptr)
          .status()
          .code(),
      absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace pocketing
