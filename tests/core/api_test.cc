// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Tests of the public API (include/pocketing/pocketing.h): levels against
// closed-form offsets, the same levels as core's own chain, every error with
// the field it names, stopping by sink and by callback, plans, and the
// execution settings that must not change a result.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <new>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "core/fast_marcher.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "pocketing/pocketing.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using ::testing::HasSubstr;

api::Point ToApi(Vec2 p) { return {p.x, p.y}; }

std::vector<api::Point> ToApi(const std::vector<Vec2>& points) {
  std::vector<api::Point> out;
  for (Vec2 p : points) out.push_back(ToApi(p));
  return out;
}

// ToApi converts a core pocket field by field (independently of api.cc).
api::Segment ToApi(const Segment& segment) {
  if (const auto* s = std::get_if<Line>(&segment)) return api::Line{ToApi(s->start), ToApi(s->end)};
  if (const auto* s = std::get_if<Arc>(&segment)) {
    return api::Arc{ToApi(s->center), s->radius, s->start_angle, s->sweep_angle};
  }
  if (const auto* s = std::get_if<CubicBezier>(&segment)) {
    return api::CubicBezier{ToApi(s->p0), ToApi(s->p1), ToApi(s->p2), ToApi(s->p3)};
  }
  if (const auto* s = std::get_if<Nurbs>(&segment)) {
    return api::Nurbs{s->degree, s->knots, ToApi(s->control_points), s->weights};
  }
  const Polyline& s = std::get<Polyline>(segment);
  return api::Polyline{ToApi(s.points), s.bulges};
}

api::Loop ToApi(const Loop& loop) {
  api::Loop out;
  for (const Segment& s : loop.segments) out.segments.push_back(ToApi(s));
  return out;
}

api::Pocket ToApi(const Pocket& pocket) {
  api::Pocket out;
  out.boundary = ToApi(pocket.boundary);
  for (const Loop& island : pocket.islands) out.islands.push_back(ToApi(island));
  return out;
}

api::Loop Square(double x0, double y0, double x1, double y1) {
  return {{api::Line{{x0, y0}, {x1, y0}}, api::Line{{x1, y0}, {x1, y1}},
           api::Line{{x1, y1}, {x0, y1}}, api::Line{{x0, y1}, {x0, y0}}}};
}

api::Pocket SquarePocket() { return {Square(0, 0, 100, 100), {}}; }

api::JobOptions Options(double r, double s) {
  api::JobOptions options;
  options.tool_radius = r;
  options.stepover = s;
  return options;
}

struct JobRun {
  absl::StatusOr<api::Summary> summary;
  std::vector<api::Level> levels;
  std::vector<api::Pass> passes;
};

JobRun Solve(const api::Pocket& pocket, const api::JobOptions& options,
             const api::ExecutionOptions& execution = {}) {
  JobRun run;
  api::Sink sink;
  sink.level = [&run](api::Level&& level) {
    run.levels.push_back(std::move(level));
    return true;
  };
  sink.passes = [&run](std::vector<api::Pass>&& passes) {
    for (api::Pass& p : passes) run.passes.push_back(std::move(p));
    return true;
  };
  run.summary = api::Solve(pocket, options, sink, execution);
  return run;
}

double Area(const std::vector<api::Point>& points) {
  double area = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const api::Point a = points[i];
    const api::Point b = points[(i + 1) % points.size()];
    area += 0.5 * (a.x * b.y - a.y * b.x);
  }
  return area;
}

TEST(ApiTest, SquareLevelsAreTheExactInsetSquares) {
  const JobRun run = Solve(SquarePocket(), Options(10, 10));
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  // phi = distance to the square's sides, at most 50 (the centre): levels
  // at 10, 20, 30, 40, each the square of side 100 - 2d, and the peak's
  // level at 50, whose loop is that of 50 - tolerance/2 (contour_offset).
  ASSERT_EQ(run.levels.size(), 5u);
  EXPECT_EQ(run.summary->level_count, 5u);
  EXPECT_FALSE(run.summary->plan.has_value());
  for (uint32_t k = 0; k < 5; ++k) {
    const api::Level& level = run.levels[k];
    const double d = k < 4 ? 10.0 + 10.0 * k : 50.0 - 0.0005;
    EXPECT_EQ(level.index, k);
    EXPECT_DOUBLE_EQ(level.offset, 10.0 + 10.0 * k);
    EXPECT_DOUBLE_EQ(level.contour_offset, d);
    EXPECT_FALSE(level.topology_unresolved) << level.topology_note;
    ASSERT_EQ(level.contours.size(), 1u);
    const api::Contour& c = level.contours[0];
    EXPECT_FALSE(c.is_hole);
    EXPECT_EQ(c.parent, k == 0 ? -1 : 0);
    for (api::Point p : c.points) {
      EXPECT_NEAR(std::max(std::abs(p.x - 50.0), std::abs(p.y - 50.0)), 50.0 - d, 1e-9);
    }
    // Counter-clockwise (material to the left), area (100 - 2d)^2.
    EXPECT_NEAR(Area(c.points), (100.0 - 2 * d) * (100.0 - 2 * d), 1e-9);
    // kExact: the loop is four lines, corners exactly at the inset corners.
    ASSERT_EQ(c.segments.size(), 4u);
    for (const api::Segment& s : c.segments) {
      ASSERT_TRUE(std::holds_alternative<api::Line>(s));
      const api::Line& line = std::get<api::Line>(s);
      EXPECT_NEAR(std::abs(line.start.x - 50.0), 50.0 - d, 1e-9);
      EXPECT_NEAR(std::abs(line.start.y - 50.0), 50.0 - d, 1e-9);
    }
  }
  EXPECT_EQ(run.summary->grid.h, 2.5);  // min(R, S)/4 for kExact
  EXPECT_THAT(run.summary->grid_choice, HasSubstr("min(R, S)/4"));
  EXPECT_EQ(run.summary->certified_levels, 5u);
  ASSERT_EQ(run.summary->warnings.size(), 1u);
  EXPECT_THAT(run.summary->warnings[0], HasSubstr("contours at 49.9995"));
}

TEST(ApiTest, CircleLevelsAreConcentricArcs) {
  api::Pocket pocket;
  pocket.boundary.segments = {api::Arc{{0, 0}, 50.0, 0.0, 2 * std::numbers::pi}};
  const JobRun run = Solve(pocket, Options(5, 10));
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  ASSERT_EQ(run.levels.size(), 5u);  // 5, 15, 25, 35, 45 < 50
  for (const api::Level& level : run.levels) {
    ASSERT_EQ(level.contours.size(), 1u);
    const double r = 50.0 - level.offset;
    for (api::Point p : level.contours[0].points) EXPECT_NEAR(std::hypot(p.x, p.y), r, 1e-9);
    ASSERT_FALSE(level.contours[0].segments.empty());
    for (const api::Segment& s : level.contours[0].segments) {
      ASSERT_TRUE(std::holds_alternative<api::Arc>(s));
      EXPECT_NEAR(std::get<api::Arc>(s).radius, r, 1e-9);
    }
  }
}

TEST(ApiTest, IslandGivesAHoleAtTheToolRadius) {
  const api::Pocket pocket{Square(0, 0, 100, 100), {Square(40, 40, 60, 60)}};
  const JobRun run = Solve(pocket, Options(5, 10));
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  ASSERT_FALSE(run.levels.empty());
  const api::Level& first = run.levels[0];
  ASSERT_EQ(first.contours.size(), 2u);
  const Box island{{40, 40}, {60, 60}};
  int holes = 0;
  for (const api::Contour& c : first.contours) {
    if (!c.is_hole) continue;
    ++holes;
    // The island's offset: every point 5 from the island's square.
    for (api::Point p : c.points) EXPECT_NEAR(DistanceToBox({p.x, p.y}, island), 5.0, 1e-9);
    EXPECT_LT(Area(c.points), 0.0);  // clockwise
  }
  EXPECT_EQ(holes, 1);
}

// The API's levels are bit for bit those of core's own chain (CheckPocket,
// Boundary::Build, PlanGrid, GenerateToolpath) on lines, arcs and a NURBS
// curve.
TEST(ApiTest, LevelsAreCoresOwnChainsBitForBit) {
  const Pocket pockets[] = {testing::Fig10Pocket(), testing::ThreeIslandsPocket(),
                            testing::BlobPocket()};
  const double radii[] = {11.0, 4.0, 5.0};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    ToolpathOptions core_options;
    core_options.tool_radius = radii[i];
    core_options.stepover = 2 * radii[i];
    ASSERT_TRUE(CheckPocket(pockets[i], core_options.tolerance).empty());
    const Boundary boundary = Boundary::Build(pockets[i], core_options.tolerance);
    const Grid grid = PlanGrid(boundary.bounds(), core_options, uint64_t{1} << 26);
    std::vector<OffsetLevel> expected;
    auto core_summary = GenerateToolpath(boundary, core_options, grid, [&](OffsetLevel&& level) {
      expected.push_back(std::move(level));
      return true;
    });
    ASSERT_TRUE(core_summary.ok()) << core_summary.status();

    const JobRun run = Solve(ToApi(pockets[i]), Options(radii[i], 2 * radii[i]));
    ASSERT_TRUE(run.summary.ok()) << run.summary.status();
    EXPECT_EQ(run.summary->grid.width, grid.width);
    EXPECT_EQ(run.summary->grid.height, grid.height);
    EXPECT_EQ(run.summary->grid.h, grid.h);
    EXPECT_EQ(run.summary->max_distance, core_summary->max_distance);
    ASSERT_EQ(run.levels.size(), expected.size());
    for (size_t k = 0; k < expected.size(); ++k) {
      ASSERT_EQ(run.levels[k].contours.size(), expected[k].contours.size());
      for (size_t c = 0; c < expected[k].contours.size(); ++c) {
        const Contour& want = expected[k].contours[c];
        const api::Contour& got = run.levels[k].contours[c];
        ASSERT_EQ(got.points.size(), want.points.size());
        for (size_t p = 0; p < want.points.size(); ++p) {
          ASSERT_EQ(got.points[p].x, want.points[p].x);
          ASSERT_EQ(got.points[p].y, want.points[p].y);
        }
        EXPECT_EQ(got.segments.size(), want.segments.size());
        EXPECT_EQ(got.parent, want.parent);
        EXPECT_EQ(got.is_hole, want.is_hole);
      }
    }
  }
}

TEST(ApiTest, ExecutionSettingsDoNotChangeTheLevels) {
  const api::Pocket pocket = ToApi(testing::Fig10Pocket());
  api::JobOptions options = Options(11, 22);
  options.grid_resolution = 1.0;  // 507 x 507 nodes: past the thread threshold
  api::ExecutionOptions on_thread;
  on_thread.level_thread_nodes = 0;
  api::ExecutionOptions inline_levels;
  inline_levels.level_thread_nodes = std::numeric_limits<uint64_t>::max();
  const JobRun a = Solve(pocket, options, on_thread);
  const JobRun b = Solve(pocket, options, inline_levels);
  ASSERT_TRUE(a.summary.ok()) << a.summary.status();
  ASSERT_TRUE(b.summary.ok()) << b.summary.status();
  ASSERT_EQ(a.levels.size(), b.levels.size());
  ASSERT_EQ(a.levels.size(), 5u);  // 11, 33, 55, 77, 99: max phi is 103
  for (size_t k = 0; k < a.levels.size(); ++k) {
    ASSERT_EQ(a.levels[k].contours.size(), b.levels[k].contours.size());
    for (size_t c = 0; c < a.levels[k].contours.size(); ++c) {
      EXPECT_EQ(a.levels[k].contours[c].points, b.levels[k].contours[c].points);
    }
  }
}

TEST(ApiTest, MaxLevelsCapsTheLevels) {
  api::JobOptions options = Options(10, 10);
  options.max_levels = 2;
  const JobRun run = Solve(SquarePocket(), options);
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  EXPECT_EQ(run.levels.size(), 2u);
}

struct BadOption {
  const char* field;
  std::function<void(api::JobOptions&, api::ExecutionOptions&)> set;
};

TEST(ApiTest, EveryOptionOutOfRangeIsInvalidArgumentNamingIt) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  using J = api::JobOptions;
  using E = api::ExecutionOptions;
  const BadOption cases[] = {
      {"options.tool_radius", [](J& o, E&) { o.tool_radius = 0; }},
      {"options.tool_radius", [](J& o, E&) { o.tool_radius = -1; }},
      {"options.tool_radius", [=](J& o, E&) { o.tool_radius = nan; }},
      {"options.tool_radius", [=](J& o, E&) { o.tool_radius = inf; }},
      {"options.stepover", [](J& o, E&) { o.stepover = 0; }},
      {"options.stepover", [](J& o, E&) { o.stepover = 20.5; }},
      {"options.stepover", [=](J& o, E&) { o.stepover = nan; }},
      {"options.grid_resolution", [](J& o, E&) { o.grid_resolution = -1; }},
      {"options.grid_resolution", [=](J& o, E&) { o.grid_resolution = inf; }},
      {"options.scheme", [](J& o, E&) { o.scheme = static_cast<api::Scheme>(7); }},
      {"options.tolerance", [](J& o, E&) { o.tolerance = 0; }},
      {"options.tolerance", [=](J& o, E&) { o.tolerance = nan; }},
      {"options.boundary_sample_ratio", [](J& o, E&) { o.boundary_sample_ratio = 0; }},
      {"options.boundary_sample_ratio", [](J& o, E&) { o.boundary_sample_ratio = 1.5; }},
      {"options.plan.entry_angle", [](J& o, E&) { o.plan = api::PlanOptions{.entry_angle = 2}; }},
      {"options.plan.helix_radius",
       [](J& o, E&) { o.plan = api::PlanOptions{.helix_radius = 11}; }},
      {"options.plan.stock_to_leave",
       [](J& o, E&) { o.plan = api::PlanOptions{.stock_to_leave = -1}; }},
      {"options.plan.lead_in", [](J& o, E&) { o.plan = api::PlanOptions{.lead_in = 21}; }},
      {"options.plan.entry",
       [](J& o, E&) { o.plan = api::PlanOptions{.entry = api::EntryKind::kNone}; }},
      {"options.plan.order",
       [](J& o, E&) { o.plan = api::PlanOptions{.order = static_cast<api::Order>(9)}; }},
      {"execution.max_grid_nodes", [](J&, E& e) { e.max_grid_nodes = 0; }},
      {"execution.max_coverage_nodes",
       [](J& o, E& e) {
         o.plan = api::PlanOptions{};
         e.max_coverage_nodes = 8;
       }},
  };
  for (const BadOption& bad : cases) {
    SCOPED_TRACE(bad.field);
    api::JobOptions options = Options(10, 10);
    api::ExecutionOptions execution;
    bad.set(options, execution);
    const JobRun run = Solve(SquarePocket(), options, execution);
    ASSERT_FALSE(run.summary.ok());
    EXPECT_EQ(run.summary.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(run.summary.status().message()), HasSubstr(bad.field));
    EXPECT_TRUE(run.levels.empty());
  }
}

TEST(ApiTest, PocketDefectsAreInvalidArgumentAtTheirPath) {
  struct Case {
    api::Pocket pocket;
    const char* path;
  };
  api::Pocket open = SquarePocket();
  open.boundary.segments.pop_back();
  api::Pocket bad_arc{Square(0, 0, 100, 100), {api::Loop{{api::Arc{{50, 50}, 0.0, 0.0, 1.0}}}}};
  const Case cases[] = {
      {api::Pocket{}, "pocket.boundary"},
      {open, "pocket.boundary.segments[0]"},  // the segment starting at the gap
      {bad_arc, "pocket.islands[0].segments[0].arc.radius"},
      {api::Pocket{Square(0, 0, 100, 100), {Square(150, 0, 160, 10)}}, "pocket.islands[0]"},
      {api::Pocket{Square(0, 0, 100, 100), {Square(10, 10, 30, 30), Square(20, 20, 40, 40)}},
       "pocket.islands[1]"},
      // Coordinates the tolerance cannot resolve (beyond 1e12 tolerances).
      {api::Pocket{Square(0, 0, 1e10, 1e10), {}}, "options.tolerance: coordinates up to"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.path);
    const JobRun run = Solve(c.pocket, Options(2, 2));
    ASSERT_FALSE(run.summary.ok());
    EXPECT_EQ(run.summary.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(run.summary.status().message()), HasSubstr(c.path));
    EXPECT_TRUE(run.levels.empty());
  }
}

TEST(ApiTest, ManyDefectsAreListedUpToEight) {
  api::Pocket pocket = SquarePocket();
  for (int i = 0; i < 10; ++i) {
    pocket.islands.push_back({{api::Arc{{50, 50}, -1.0, 0.0, 1.0}}});
  }
  const JobRun run = Solve(pocket, Options(2, 2));
  ASSERT_FALSE(run.summary.ok());
  const std::string message(run.summary.status().message());
  EXPECT_THAT(message, HasSubstr("(10 defects)"));
  EXPECT_THAT(message, HasSubstr("pocket.islands[7].segments[0].arc.radius"));
  EXPECT_EQ(message.find("pocket.islands[8]"), std::string::npos);
  EXPECT_THAT(message, HasSubstr("and 2 more"));
}

TEST(ApiTest, GridOverTheNodeCapIsResourceExhausted) {
  api::JobOptions options = Options(10, 10);
  options.grid_resolution = 1.0;  // 105 x 105 nodes
  api::ExecutionOptions execution;
  execution.max_grid_nodes = 10000;
  JobRun run = Solve(SquarePocket(), options, execution);
  ASSERT_FALSE(run.summary.ok());
  EXPECT_EQ(run.summary.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(run.summary.status().message()), HasSubstr("11025 nodes"));
  EXPECT_THAT(std::string(run.summary.status().message()), HasSubstr("execution.max_grid_nodes"));
  // Chosen resolution: coarsened to fit the cap.
  options.grid_resolution = 0.0;
  execution.max_grid_nodes = 400;
  run = Solve(SquarePocket(), options, execution);
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  EXPECT_LE(uint64_t{run.summary->grid.width} * run.summary->grid.height, 400u);
  EXPECT_EQ(run.levels.size(), 5u);
  // A cap no grid fits (5 x 5 nodes is the least: the margins).
  execution.max_grid_nodes = 10;
  run = Solve(SquarePocket(), options, execution);
  ASSERT_FALSE(run.summary.ok());
  EXPECT_EQ(run.summary.status().code(), absl::StatusCode::kResourceExhausted);
}

TEST(ApiTest, LevelSinkReturningFalseStopsTheJob) {
  int calls = 0;
  api::Sink sink;
  sink.level = [&calls](api::Level&&) {
    ++calls;
    return false;
  };
  const auto summary = api::Solve(SquarePocket(), Options(10, 10), sink);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 1);
}

TEST(ApiTest, PassSinkReturningFalseStopsThePlan) {
  int levels = 0;
  int batches = 0;
  api::Sink sink;
  sink.level = [&levels](api::Level&&) {
    ++levels;
    return true;
  };
  sink.passes = [&batches](std::vector<api::Pass>&&) {
    ++batches;
    return false;
  };
  api::JobOptions options = Options(10, 10);
  options.plan = api::PlanOptions{};
  const auto summary = api::Solve(SquarePocket(), options, sink);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(batches, 1);
  EXPECT_EQ(levels, 5);  // inside-out: every level comes before the passes
}

TEST(ApiTest, StopCallbackStopsTheJob) {
  api::ExecutionOptions execution;
  execution.stop = [] { return true; };
  JobRun run = Solve(SquarePocket(), Options(10, 10), execution);
  ASSERT_FALSE(run.summary.ok());
  EXPECT_EQ(run.summary.status().code(), absl::StatusCode::kCancelled);
  EXPECT_TRUE(run.levels.empty());

  // Asked after the first level: no level after it.
  bool stop = false;
  api::Sink sink;
  int calls = 0;
  sink.level = [&](api::Level&&) {
    ++calls;
    stop = true;
    return true;
  };
  execution.stop = [&stop] { return stop; };
  const auto summary = api::Solve(SquarePocket(), Options(10, 10), sink, execution);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 1);
}

TEST(ApiTest, EmptySinkStillSolves) {
  const auto summary = api::Solve(SquarePocket(), Options(10, 10), api::Sink{});
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->level_count, 5u);
}

TEST(ApiTest, PlanCutsEveryLevelAndTheFinishPass) {
  api::JobOptions options = Options(10, 10);
  options.plan = api::PlanOptions{.stock_to_leave = 1.0, .finish_pass = true};
  const JobRun run = Solve(SquarePocket(), options);
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  ASSERT_TRUE(run.summary->plan.has_value());
  const api::PlanSummary& plan = *run.summary->plan;
  // Roughing at W = R + stock = 11, 21, 31, 41; the finish pass at R = 10.
  ASSERT_EQ(plan.offsets.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(plan.offsets[k], 11.0 + 10.0 * k);
  ASSERT_EQ(plan.stepovers.size(), 3u);
  EXPECT_EQ(plan.roughing_passes, 4u);
  EXPECT_EQ(plan.finish_passes, 1u);
  ASSERT_EQ(run.passes.size(), 5u);
  EXPECT_EQ(plan.stay_down_links + plan.retracts, 5u);
  // Inside-out: the innermost square first, the finish pass last.
  EXPECT_DOUBLE_EQ(run.passes.front().offset, 41.0);
  EXPECT_EQ(run.passes.front().kind, api::PassKind::kRoughing);
  EXPECT_EQ(run.passes.front().link.kind, api::LinkKind::kRetract);
  EXPECT_EQ(run.passes.back().kind, api::PassKind::kFinish);
  EXPECT_DOUBLE_EQ(run.passes.back().offset, 10.0);
  for (const api::Pass& pass : run.passes) {
    ASSERT_FALSE(pass.points.empty());
    EXPECT_EQ(pass.points.front(), pass.link.to);
    const double d = pass.offset;
    for (api::Point p : pass.points) {
      EXPECT_NEAR(std::max(std::abs(p.x - 50.0), std::abs(p.y - 50.0)), 50.0 - d, 1e-9);
    }
  }
  ASSERT_EQ(run.levels.size(), 4u);
  EXPECT_DOUBLE_EQ(run.levels[0].offset, 11.0);
}

TEST(ApiTest, RetainMarchMemoryKeepsAndReleasesArrays) {
  api::JobOptions options = Options(10, 10);
  // 1005 x 1005 nodes: each per-node array is past the 2 MiB kept at least.
  options.grid_resolution = 0.1;
  api::ExecutionOptions execution;
  execution.retain_march_memory = size_t{1} << 30;
  ASSERT_TRUE(Solve(SquarePocket(), options, execution).summary.ok());
  EXPECT_GE(RetainedMarchMemory(), size_t{1005} * 1005 * 8);  // the values at least
  execution.retain_march_memory = 0;
  ASSERT_TRUE(Solve(SquarePocket(), options, execution).summary.ok());
  EXPECT_EQ(RetainedMarchMemory(), 0u);
}

TEST(ApiTest, ExceptionsFromTheSinkBecomeStatuses) {
  api::ExecutionOptions execution;
  execution.level_thread_nodes = std::numeric_limits<uint64_t>::max();
  api::Sink sink;
  sink.level = [](api::Level&&) -> bool { throw std::runtime_error("sink broke"); };
  auto summary = api::Solve(SquarePocket(), Options(10, 10), sink, execution);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(summary.status().message()), HasSubstr("sink broke"));
  sink.level = [](api::Level&&) -> bool { throw std::bad_alloc(); };
  summary = api::Solve(SquarePocket(), Options(10, 10), sink, execution);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kResourceExhausted);
  sink.level = [](api::Level&&) -> bool { throw 7; };
  summary = api::Solve(SquarePocket(), Options(10, 10), sink, execution);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kInternal);
}

TEST(ApiTest, SchemeNames) {
  EXPECT_STREQ(api::SchemeName(api::Scheme::kAxis), "axis");
  EXPECT_STREQ(api::SchemeName(api::Scheme::kMultiStencil), "multi_stencil");
  EXPECT_STREQ(api::SchemeName(api::Scheme::kExact), "exact");
}

TEST(ApiTest, GridSchemesGiveLevelsWithoutSegments) {
  api::JobOptions options = Options(10, 10);
  options.scheme = api::Scheme::kMultiStencil;
  options.grid_resolution = 0.5;
  const JobRun run = Solve(SquarePocket(), options);
  ASSERT_TRUE(run.summary.ok()) << run.summary.status();
  ASSERT_GE(run.levels.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    const api::Level& level = run.levels[k];
    ASSERT_EQ(level.contours.size(), 1u);
    EXPECT_TRUE(level.contours[0].segments.empty());
    // A grid scheme's level is within a few h of the exact offset.
    const double side = 100.0 - 2 * level.offset;
    EXPECT_NEAR(Area(level.contours[0].points), side * side, 4 * 0.5 * side + 1.0);
  }
}

}  // namespace
}  // namespace pocketing
