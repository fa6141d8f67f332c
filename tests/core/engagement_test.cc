// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The material model's engagement against closed forms, and the engagement
// report of a plan (tests/engagement checks plans against an independent
// simulation).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "core/internal/engagement_plan.h"
#include "core/internal/material_model.h"
#include "core/machining.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

constexpr double kTol = 1e-3;
constexpr double kDeg = std::numbers::pi / 180.0;

Boundary SquareBoundary(double side) {
  Pocket pocket;
  pocket.boundary = RectangleLoop(0.0, 0.0, side, side);
  return Boundary::Build(pocket, kTol);
}

TEST(MaterialModelTest, StraightCutAlongAStraightWallIsArccosOfOneMinusDepthOverRadius) {
  const double r = 5.0;
  const Boundary boundary = SquareBoundary(100.0);
  for (double ae : {0.5, 1.25, 2.5, 4.0, 5.0, 7.5}) {
    MaterialModel model(boundary, r, r / 40.0, uint64_t{1} << 24);
    // Clear everything below y = 40 (passes every R along y), leaving a
    // straight wall of material at y = 40.
    for (double y = 40.0 - r; y > -r; y -= r) {
      model.RemoveSegment({-10.0, y}, {110.0, y});
    }
    const double theta = std::acos(1.0 - ae / r);
    const double e = model.Engagement({50.0, 40.0 - r + ae}, {1.0, 0.0});
    EXPECT_NEAR(e, theta, model.ErrorBound(theta)) << "ae " << ae;
    // The other way along the wall: the same angle, mirrored.
    EXPECT_NEAR(model.Engagement({50.0, 40.0 - r + ae}, {-1.0, 0.0}), theta,
                model.ErrorBound(theta));
  }
}

TEST(MaterialModelTest, SlotIsPiAirIsZero) {
  const Boundary boundary = SquareBoundary(100.0);
  MaterialModel model(boundary, 5.0, 0.125, uint64_t{1} << 24);
  EXPECT_DOUBLE_EQ(model.Engagement({50.0, 50.0}, {0.0, 1.0}), std::numbers::pi);
  model.RemoveDisk({50.0, 50.0}, 20.0);
  EXPECT_DOUBLE_EQ(model.Engagement({50.0, 50.0}, {0.6, 0.8}), 0.0);
  // Outside the pocket there is no material: a tool running along the
  // outside of a wall meets none.
  EXPECT_DOUBLE_EQ(model.Engagement({-6.0, 50.0}, {0.0, 1.0}), 0.0);
}

TEST(MaterialModelTest, CircleAroundAClearedDiscMeetsTheTwoCircleAngle) {
  // A disc of radius a cleared about the origin; the tool's centre at
  // distance d from it, moving tangentially. Its circle is in material where
  // |x|² = d² + R² + 2dR·cos(phi) > a², phi from the outward normal, so the
  // leading half meets phi0 = arccos((a² - d² - R²) / (2dR)).
  const double r = 4.0, a = 9.0;
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 60.0);
  const Boundary boundary = Boundary::Build(pocket, kTol);
  MaterialModel model(boundary, r, r / 40.0, uint64_t{1} << 24);
  model.RemoveDisk({0.0, 0.0}, a);
  for (double d : {6.0, 7.0, 8.0, 10.0}) {
    const double phi0 = std::acos((a * a - d * d - r * r) / (2.0 * d * r));
    EXPECT_NEAR(model.Engagement({d, 0.0}, {0.0, 1.0}), phi0, model.ErrorBound(phi0)) << d;
  }
}

TEST(MaterialModelTest, AreaIsThePocketsAndACutRemovesItsCapsule) {
  const Boundary boundary = SquareBoundary(40.0);
  MaterialModel model(boundary, 2.0, 0.05, uint64_t{1} << 24);
  EXPECT_NEAR(model.material_area(), 1600.0, 40.0 * 4.0 * 0.05);
  model.RemoveSegment({10.0, 20.0}, {30.0, 20.0});
  // A capsule of length 20 and radius R.
  const double rr = 2.0;
  EXPECT_NEAR(1600.0 - model.material_area(), 20.0 * 2.0 * rr + std::numbers::pi * rr * rr, 1.0);
}

TEST(EngagementStatsTest, PercentilesAreWeightedByLength) {
  std::vector<std::pair<double, double>> samples = {{0.1, 1.0}, {1.0, 8.0}, {3.0, 1.0}, {2.0, 0.0}};
  const EngagementStats s = Stats(samples, 1.5);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  EXPECT_DOUBLE_EQ(s.p5, 0.1);
  EXPECT_DOUBLE_EQ(s.p50, 1.0);
  EXPECT_DOUBLE_EQ(s.p95, 3.0);
  EXPECT_DOUBLE_EQ(s.cutting_length, 10.0);
  EXPECT_DOUBLE_EQ(s.slot_fraction, 0.1);    // 3.0 rad > 170 degrees
  EXPECT_DOUBLE_EQ(s.light_fraction, 0.1);   // 0.1 < 0.75
  EXPECT_DOUBLE_EQ(s.loaded_fraction, 0.9);  // >= 0.9
}

struct PlanResult {
  absl::Status status;
  MachiningSummary summary;
  std::vector<MachiningPass> passes;
  Boundary boundary;
};

PlanResult Plan(const Pocket& pocket, double r, double s, MachiningOptions options) {
  PlanResult out;
  out.boundary = Boundary::Build(pocket, kTol);
  ToolpathOptions o;
  o.tool_radius = r;
  o.stepover = s;
  o.tolerance = kTol;
  const Grid grid = PlanGrid(out.boundary.bounds(), o, uint64_t{1} << 22);
  absl::StatusOr<MachiningSummary> result = GenerateMachiningPlan(
      out.boundary, o, options, grid, nullptr, [&out](std::vector<MachiningPass>&& batch) {
        for (MachiningPass& p : batch) out.passes.push_back(std::move(p));
        return true;
      });
  out.status = result.status();
  if (result.ok()) out.summary = std::move(*result);
  return out;
}

TEST(EngagementPlanOptionsTest, RefusesALimitOutOfRange) {
  MachiningOptions o;
  o.engagement_limit = std::numbers::pi + 0.01;
  EXPECT_NE(CheckMachiningOptions(o, 1.0).message().find("engagement_limit"), std::string::npos);
  o.engagement_limit = -0.1;
  EXPECT_NE(CheckMachiningOptions(o, 1.0).message().find("engagement_limit"), std::string::npos);
  o.engagement_limit = 1.0;
  o.engagement_resolution = -1.0;
  EXPECT_NE(CheckMachiningOptions(o, 1.0).message().find("engagement_resolution"),
            std::string::npos);
  o.engagement_resolution = 0.0;
  o.max_engagement_cells = 8;
  EXPECT_NE(CheckMachiningOptions(o, 1.0).message().find("max_engagement_cells"),
            std::string::npos);
  o.max_engagement_cells = 1 << 20;
  EXPECT_TRUE(CheckMachiningOptions(o, 1.0).ok());
}

TEST(EngagementPlanTest, Fig10PlainPlanSlotsWhereRegionsStartAndIsRemeasuredAlike) {
  const double r = 11.0;
  MachiningOptions options;
  options.engagement_limit = 90.0 * kDeg;
  const PlanResult plan = Plan(testing::Fig10Pocket(), r, r, options);
  ASSERT_TRUE(plan.status.ok()) << plan.status;
  const EngagementReport& e = plan.summary.engagement;
  ASSERT_TRUE(e.measured);
  EXPECT_EQ(e.limit, 90.0 * kDeg);
  EXPECT_DOUBLE_EQ(e.resolution, r / 40.0);
  // The plain plan's first pass of a region runs in full material: a slot.
  EXPECT_GT(e.job.max, 170.0 * kDeg);
  EXPECT_GT(e.job.slot_fraction, 0.0);
  EXPECT_GT(e.passes_over_limit, 0u);
  bool named = false;
  for (const std::string& w : plan.summary.warnings) {
    named = named || w.find("engagement_limit: a roughing pass") != std::string::npos;
  }
  EXPECT_TRUE(named);
  // A straight stretch at stepover R meets arccos(0) = 90 degrees: the
  // median is there (within the bound; the corners and curves spread it).
  EXPECT_NEAR(e.job.p50, 0.5 * std::numbers::pi, 10.0 * kDeg);
  EXPECT_LE(e.job.p5, e.job.p50);
  EXPECT_LE(e.job.p50, e.job.p95);
  EXPECT_LE(e.job.p95, e.job.max);
  double length = 0.0;
  for (const MachiningPass& p : plan.passes) {
    ASSERT_EQ(p.engagement.size(), p.closed ? p.points.size() : p.points.size() - 1);
    for (double v : p.engagement) {
      ASSERT_GE(v, 0.0);
      ASSERT_LE(v, std::numbers::pi);
    }
    EXPECT_LE(p.engagement_stats.max, e.job.max);
    length += p.engagement_stats.cutting_length;
  }
  EXPECT_NEAR(length, e.job.cutting_length, 1e-6 * length);
  // A model twice as fine agrees on every pass's worst move within the two
  // models' bounds there.
  options.engagement_resolution = r / 80.0;
  EngagementMeter fine(plan.boundary, options, r);
  std::vector<MachiningPass> passes = plan.passes;
  fine.Measure(passes);
  EngagementReport fine_report;
  std::vector<std::string> fine_warnings;
  fine.Finish(&fine_report, &fine_warnings);
  MaterialModel coarse_model(plan.boundary, r, r / 40.0, uint64_t{1} << 24);
  MaterialModel fine_model(plan.boundary, r, r / 80.0, uint64_t{1} << 24);
  for (size_t i = 0; i < passes.size(); ++i) {
    const double a = plan.passes[i].engagement_stats.max, b = passes[i].engagement_stats.max;
    EXPECT_NEAR(a, b, coarse_model.ErrorBound(a) + fine_model.ErrorBound(b)) << "pass " << i;
  }
}

TEST(EngagementPlanTest, NotMeasuredUnlessAsked) {
  const PlanResult plan = Plan(testing::Fig10Pocket(), 11.0, 11.0, MachiningOptions{});
  ASSERT_TRUE(plan.status.ok()) << plan.status;
  EXPECT_FALSE(plan.summary.engagement.measured);
  for (const MachiningPass& p : plan.passes) EXPECT_TRUE(p.engagement.empty());
}

}  // namespace
}  // namespace pocketing
