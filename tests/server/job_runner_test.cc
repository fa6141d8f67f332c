// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/job_runner.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "server/convert.h"
#include "server/rpc_status.h"
#include "tests/server/server_test_util.h"
#include "tests/testing/fixtures.h"

namespace pocketing::server {
namespace {

using testing::CircleProto;
using testing::RectangleProto;
using testing::RectangleRequest;

struct Events {
  grpc::Status status;
  std::vector<v1::GenerateToolpathResponse> events;
  JobOutcome outcome;
};

Events RunRequest(const v1::GenerateToolpathRequest& request, const JobLimits& limits = JobLimits(),
                  const StopRequested& stop = nullptr) {
  Events out;
  out.status = RunJob(
      request, limits, "job-1",
      [&out](v1::GenerateToolpathResponse&& e) {
        out.events.push_back(std::move(e));
        return true;
      },
      stop, &out.outcome);
  return out;
}

ToolpathOptions Options(Scheme scheme, double r, double s, double h) {
  ToolpathOptions o;
  o.scheme = scheme;
  o.tool_radius = r;
  o.stepover = s;
  o.grid_resolution = h;
  return o;
}

// The events of a job are accepted, core's levels, the summary.
void ExpectMatchesCore(const Events& got, const testing::CoreRun& core, const std::string& label) {
  testing::StreamResult stream;
  stream.status = got.status;
  stream.events = got.events;
  testing::ExpectStreamMatchesCore(stream, core, label);
  EXPECT_EQ(got.outcome.levels_emitted, core.levels.size());
}

TEST(JobRunnerTest, RectangleEventsAreCoreLevels) {
  v1::GenerateToolpathRequest request = RectangleRequest(40, 20, 1.0, 1.5, 0.1);
  request.set_label("rect");
  const Events got = RunRequest(request);
  Pocket pocket;
  pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 40, 20);
  const testing::CoreRun core =
      testing::RunCore(pocket, Options(Scheme::kMultiStencil, 1.0, 1.5, 0.1), kDefaultMaxGridNodes);
  ASSERT_GE(core.levels.size(), 6u);  // offsets 1, 2.5, ..., < 10
  ExpectMatchesCore(got, core, "rect");
  EXPECT_EQ(got.events.front().accepted().scheme(), v1::SCHEME_MULTI_STENCIL);
  EXPECT_EQ(got.events.front().accepted().job_id(), "job-1");
  EXPECT_EQ(got.events.back().summary().queue_seconds(), 0.0);
}

TEST(JobRunnerTest, PocketWithIslandEveryScheme) {
  for (v1::Scheme scheme : {v1::SCHEME_AXIS, v1::SCHEME_MULTI_STENCIL, v1::SCHEME_EXACT}) {
    v1::GenerateToolpathRequest request = RectangleRequest(60, 40, 2.0, 2.0, 0.25, scheme);
    *request.mutable_pocket()->add_islands() = CircleProto(30, 20, 6);
    const Events got = RunRequest(request);
    Pocket pocket;
    pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 60, 40);
    pocket.islands.push_back(pocketing::testing::CircleLoop({30, 20}, 6));
    const Scheme core_scheme = scheme == v1::SCHEME_AXIS            ? Scheme::kAxis
                               : scheme == v1::SCHEME_MULTI_STENCIL ? Scheme::kMultiStencil
                                                                    : Scheme::kExact;
    const testing::CoreRun core =
        testing::RunCore(pocket, Options(core_scheme, 2.0, 2.0, 0.25), kDefaultMaxGridNodes);
    SCOPED_TRACE(v1::Scheme_Name(scheme));
    ExpectMatchesCore(got, core, "");
    // The first level has the boundary's offset and the island's.
    ASSERT_GE(got.events.size(), 3u);
    int holes = 0;
    std::string contours;
    for (const v1::Contour& c : got.events[1].level().contours()) {
      holes += c.is_hole();
      contours += absl::StrFormat("[%d points, hole %d, first (%g, %g)] ", c.points_size(),
                                  c.is_hole(), c.points(0).x(), c.points(0).y());
    }
    EXPECT_EQ(holes, 1) << contours;
  }
}

TEST(JobRunnerTest, DefaultsAreAppliedAndReported) {
  v1::GenerateToolpathRequest request = RectangleRequest(30, 30, 1.0, 1.0, 0.0);
  request.set_scheme(v1::SCHEME_UNSPECIFIED);
  JobLimits limits;
  PreparedJob job;
  ASSERT_TRUE(PrepareJob(request, limits, "j", &job).ok());
  EXPECT_EQ(job.options.scheme, kDefaultScheme);
  EXPECT_EQ(job.options.tolerance, kDefaultTolerance);
  EXPECT_EQ(job.options.boundary_sample_ratio, 1.0);
  const double h = ChooseGridResolution(job.boundary.bounds(), job.options, limits.max_grid_nodes);
  EXPECT_EQ(job.grid.h, h);
  const v1::GenerateToolpathResponse accepted = AcceptedEvent(job);
  EXPECT_EQ(accepted.accepted().scheme(), v1::SCHEME_EXACT);
  EXPECT_EQ(accepted.accepted().grid_resolution(), h);
  EXPECT_EQ(accepted.accepted().grid_width(), job.grid.width);
}

TEST(JobRunnerTest, ExplicitGridBeyondLimitIsRefusedWithCounts) {
  JobLimits limits;
  limits.max_grid_nodes = 10000;
  const v1::GenerateToolpathRequest request = RectangleRequest(100, 100, 1.0, 1.0, 0.5);
  const Events got = RunRequest(request, limits);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(got.events.empty());
  Box box;
  box.Extend(Vec2{0, 0});
  box.Extend(Vec2{100, 100});
  const double requested = GridNodeCount(box, 0.5);  // (200 + 1 + 4)^2
  EXPECT_EQ(requested, 205.0 * 205.0);
  const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(got.status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "GRID_TOO_LARGE");
  EXPECT_EQ(info->domain(), kErrorDomain);
  EXPECT_EQ(info->metadata().at("requested_nodes"), "42025");
  EXPECT_EQ(info->metadata().at("max_grid_nodes"), "10000");
  EXPECT_NE(got.status.error_message().find("42025"), std::string::npos);
  EXPECT_NE(got.status.error_message().find("10000"), std::string::npos);
}

TEST(JobRunnerTest, AbsurdGridIsRefusedWithoutAllocating) {
  // 10^14 nodes: refused by arithmetic alone (an allocation would throw).
  const Events got = RunRequest(RectangleRequest(1000, 1000, 1.0, 1.0, 1e-4));
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(got.events.empty());
}

TEST(JobRunnerTest, ServerChosenGridStaysWithinLimit) {
  JobLimits limits;
  limits.max_grid_nodes = 20000;
  PreparedJob job;
  ASSERT_TRUE(PrepareJob(RectangleRequest(100, 100, 0.5, 0.5, 0.0), limits, "j", &job).ok());
  EXPECT_LE(job.grid.node_count(), 20000u);
  EXPECT_GT(job.grid.h, 0.5 / 4);  // coarsened from min(R, S) / 4 to fit
}

TEST(JobRunnerTest, SummarySaysWhichGridAndWhy) {
  // Chosen and coarsened to fit: the summary names min(R, S)/4, the limit,
  // and the rebuild's bound per level, which is the same limit.
  JobLimits limits;
  limits.max_grid_nodes = 20000;
  v1::GenerateToolpathRequest exact = RectangleRequest(100, 100, 0.5, 0.5, 0.0);
  exact.set_scheme(v1::SCHEME_EXACT);
  const Events coarse = RunRequest(exact, limits);
  ASSERT_TRUE(coarse.status.ok()) << coarse.status.error_message();
  const v1::JobSummary& summary = coarse.events.back().summary();
  EXPECT_NE(summary.grid_choice().find("chosen: min(R, S)/4 = 0.125"), std::string::npos)
      << summary.grid_choice();
  EXPECT_NE(summary.grid_choice().find("coarsened to fit max_grid_nodes 20000"), std::string::npos)
      << summary.grid_choice();
  EXPECT_NE(summary.grid_choice().find("at most 20000 per level"), std::string::npos)
      << summary.grid_choice();
  EXPECT_EQ(summary.certified_levels(), summary.level_count());
  EXPECT_GT(summary.certify_squares(), 0u);
  // Requested, and a grid scheme: the grid decides, its doubts flagged.
  v1::GenerateToolpathRequest request = RectangleRequest(30, 30, 1.0, 1.0, 0.5);
  request.set_scheme(v1::SCHEME_MULTI_STENCIL);
  const Events grid = RunRequest(request);
  ASSERT_TRUE(grid.status.ok());
  const v1::JobSummary& plain = grid.events.back().summary();
  EXPECT_NE(plain.grid_choice().find("h = 0.5 (requested)"), std::string::npos)
      << plain.grid_choice();
  EXPECT_NE(plain.grid_choice().find("the grid decides the levels' loops"), std::string::npos)
      << plain.grid_choice();
  EXPECT_EQ(plain.certified_levels(), 0u);
}

TEST(JobRunnerTest, StopEndsTheJobAfterTheCurrentLevel) {
  const v1::GenerateToolpathRequest request = RectangleRequest(40, 40, 1.0, 1.0, 0.1);
  int levels = 0;
  Events got;
  got.status = RunJob(
      request, JobLimits(), "j",
      [&](v1::GenerateToolpathResponse&& e) {
        levels += e.has_level();
        got.events.push_back(std::move(e));
        return true;
      },
      [&levels] { return levels >= 2; }, &got.outcome);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(got.outcome.levels_emitted, 2u);
  ASSERT_EQ(got.events.size(), 3u);  // accepted + two levels, no summary
  EXPECT_FALSE(got.events.back().has_summary());
}

TEST(JobRunnerTest, SinkRefusalCancels) {
  const v1::GenerateToolpathRequest request = RectangleRequest(20, 20, 1.0, 1.0, 0.1);
  int calls = 0;
  const grpc::Status status =
      RunJob(request, JobLimits(), "j", [&calls](v1::GenerateToolpathResponse&&) {
        return ++calls < 2;  // accepted ok, first level refused
      });
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(calls, 2);
}

TEST(JobRunnerTest, MaxLevelsCapsTheStream) {
  v1::GenerateToolpathRequest request = RectangleRequest(40, 40, 1.0, 1.0, 0.2);
  request.set_max_levels(3);
  const Events got = RunRequest(request);
  ASSERT_TRUE(got.status.ok()) << got.status.error_message();
  ASSERT_EQ(got.events.size(), 5u);
  EXPECT_EQ(got.events.back().summary().level_count(), 3u);
  EXPECT_EQ(got.events[3].level().index(), 2u);
  EXPECT_DOUBLE_EQ(got.events[3].level().offset(), 3.0);
}

TEST(JobRunnerTest, InvalidRequestGivesBadRequestAndNoEvents) {
  v1::GenerateToolpathRequest request = RectangleRequest(40, 40, -1.0, 1.0, 0.2);
  const Events got = RunRequest(request);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(got.events.empty());
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(got.status);
  ASSERT_TRUE(bad.has_value());
  ASSERT_GE(bad->field_violations_size(), 1);
  EXPECT_EQ(bad->field_violations(0).field(), "tool_radius");
}

TEST(JobRunnerTest, PocketNarrowerThanTheToolGivesNoLevelAndAWarning) {
  const Events got = RunRequest(RectangleRequest(10, 1, 1.0, 1.0, 0.05));
  ASSERT_TRUE(got.status.ok()) << got.status.error_message();
  ASSERT_EQ(got.events.size(), 2u);
  EXPECT_EQ(got.events.back().summary().level_count(), 0u);
  EXPECT_GE(got.events.back().summary().warnings_size(), 1);
}

// --- Machining.

// MachiningRequest is a 40 x 30 rectangle with a circular island, tool radius
// 2, stepover 3, with the given plan options.
v1::GenerateToolpathRequest MachiningRequest(const v1::MachiningOptions& machining) {
  v1::GenerateToolpathRequest request = RectangleRequest(40, 30, 2.0, 3.0, 0.0, v1::SCHEME_EXACT);
  *request.mutable_pocket()->add_islands() = CircleProto(20, 15, 4);
  *request.mutable_machining() = machining;
  return request;
}

TEST(JobRunnerTest, WithoutMachiningNoPassesAndNoMachiningSummary) {
  v1::GenerateToolpathRequest request = MachiningRequest(v1::MachiningOptions());
  request.clear_machining();
  const Events plain = RunRequest(request);
  ASSERT_TRUE(plain.status.ok()) << plain.status.error_message();
  for (const v1::GenerateToolpathResponse& e : plain.events) EXPECT_FALSE(e.has_passes());
  EXPECT_FALSE(plain.events.back().summary().has_machining());
  EXPECT_EQ(plain.outcome.passes_emitted, 0u);
}

// The passes events are core's plan, converted exactly: every pass, link and
// entry of GenerateMachiningPlan run on the same prepared job, in order.
TEST(JobRunnerTest, MachiningEventsAreCorePlan) {
  v1::MachiningOptions m;
  m.set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
  m.set_entry(v1::ENTRY_KIND_HELIX);
  m.set_finish_pass(true);
  m.set_stock_to_leave(0.5);
  const v1::GenerateToolpathRequest request = MachiningRequest(m);
  const Events got = RunRequest(request);
  ASSERT_TRUE(got.status.ok()) << got.status.error_message();

  PreparedJob job;
  ASSERT_TRUE(PrepareJob(request, JobLimits(), "job-1", &job).ok());
  ASSERT_TRUE(job.machining.has_value());
  EXPECT_EQ(job.machining->order, MachiningOrder::kOutsideIn);
  EXPECT_EQ(job.machining->entry_angle, kDefaultEntryAngle);
  EXPECT_EQ(job.machining->lead_in, -1.0);  // absent: core's default R
  std::vector<OffsetLevel> levels;
  std::vector<MachiningPass> passes;
  std::vector<bool> is_level;  // core's sink calls in order
  absl::StatusOr<MachiningSummary> plan = GenerateMachiningPlan(
      job.boundary, job.options, *job.machining, job.grid,
      [&](OffsetLevel&& level) {
        levels.push_back(std::move(level));
        is_level.push_back(true);
        return true;
      },
      [&](std::vector<MachiningPass>&& batch) {
        for (MachiningPass& p : batch) passes.push_back(std::move(p));
        is_level.push_back(false);
        return true;
      });
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_GE(passes.size(), 4u);

  // accepted, then the sink calls in core's order, then the summary.
  ASSERT_EQ(got.events.size(), is_level.size() + 2);
  std::vector<const v1::MachiningPass*> sent;
  size_t level = 0;
  for (size_t k = 0; k < is_level.size(); ++k) {
    const v1::GenerateToolpathResponse& e = got.events[k + 1];
    ASSERT_EQ(e.has_level(), is_level[k]) << "event " << k + 1;
    if (e.has_level()) {
      testing::ExpectLevelEqual(e.level(), levels[level++]);
    } else {
      ASSERT_TRUE(e.has_passes());
      for (const v1::MachiningPass& p : e.passes().passes()) sent.push_back(&p);
    }
  }
  ASSERT_EQ(sent.size(), passes.size());
  EXPECT_EQ(got.outcome.passes_emitted, passes.size());
  for (size_t i = 0; i < passes.size(); ++i) {
    const v1::MachiningPass& p = *sent[i];
    const MachiningPass& want = passes[i];
    EXPECT_EQ(p.index(), i);
    EXPECT_EQ(p.kind(), ToProtoPassKind(want.kind));
    EXPECT_EQ(p.level(), want.level);
    EXPECT_EQ(p.contour(), want.contour);
    EXPECT_EQ(p.offset(), want.offset);
    EXPECT_EQ(p.closed(), want.closed);
    EXPECT_EQ(p.is_hole(), want.is_hole);
    EXPECT_EQ(p.reversed(), want.reversed);
    ASSERT_EQ(p.points_size(), static_cast<int>(want.points.size()));
    for (int k = 0; k < p.points_size(); ++k) {
      EXPECT_EQ(p.points(k).x(), want.points[k].x);
      EXPECT_EQ(p.points(k).y(), want.points[k].y);
    }
    ASSERT_EQ(p.segments_size(), static_cast<int>(want.segments.size()));
    for (int k = 0; k < p.segments_size(); ++k) {
      v1::Segment expected;
      ToProtoSegment(want.segments[k], &expected);
      EXPECT_EQ(p.segments(k).SerializeAsString(), expected.SerializeAsString());
    }
    EXPECT_EQ(p.link().kind(), ToProtoLinkKind(want.link.kind));
    EXPECT_EQ(p.link().from().x(), want.link.from.x);
    EXPECT_EQ(p.link().to().y(), want.link.to.y);
    EXPECT_EQ(p.entry().kind(), ToProtoEntryKind(want.entry.kind));
    if (want.entry.kind == EntryKind::kHelix) {
      EXPECT_EQ(p.entry().center().x(), want.entry.center.x);
      EXPECT_EQ(p.entry().radius(), want.entry.radius);
      EXPECT_EQ(p.entry().counter_clockwise(), want.entry.counter_clockwise);
    }
  }
  // The summary carries the plan's counts and coverage.
  const v1::JobSummary& summary = got.events.back().summary();
  ASSERT_TRUE(summary.has_machining());
  const v1::MachiningSummary& ms = summary.machining();
  EXPECT_EQ(ms.roughing_passes(), plan->roughing_passes);
  EXPECT_EQ(ms.finish_passes(), plan->finish_passes);
  EXPECT_GE(ms.finish_passes(), 2u);  // around the wall and around the island
  EXPECT_EQ(ms.stay_down_links(), plan->stay_down_links);
  EXPECT_EQ(ms.retracts(), plan->retracts);
  EXPECT_EQ(ms.stay_down_links() + ms.retracts(), passes.size());
  EXPECT_EQ(ms.helix_entries(), plan->helix_entries);
  EXPECT_EQ(ms.offsets_size(), static_cast<int>(levels.size()));
  EXPECT_EQ(ms.offsets(0), 2.5);  // R + stock
  EXPECT_EQ(ms.stepovers_size(), static_cast<int>(levels.size()) - 1);
  for (double step : ms.stepovers()) EXPECT_NEAR(step, 3.0, 1e-12);
  EXPECT_EQ(ms.coverage().residual_area(), plan->coverage.residual_area);
  EXPECT_EQ(ms.coverage().regions_size(), static_cast<int>(plan->coverage.regions.size()));
  EXPECT_EQ(ms.coverage().grid_width(), plan->coverage.grid.width);
  EXPECT_EQ(summary.level_count(), levels.size());
}

TEST(JobRunnerTest, MachiningPassSinkRefusalCancels) {
  v1::MachiningOptions m;
  m.set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
  int passes_events = 0;
  const grpc::Status status =
      RunJob(MachiningRequest(m), JobLimits(), "job-1", [&](v1::GenerateToolpathResponse&& e) {
        if (!e.has_passes()) return true;
        ++passes_events;
        return false;
      });
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_EQ(passes_events, 1);
}

TEST(JobRunnerTest, MachiningOptionOutOfRangeGivesBadRequest) {
  v1::MachiningOptions m;
  m.set_helix_radius(5.0);  // beyond tool_radius 2
  const Events got = RunRequest(MachiningRequest(m));
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(got.events.empty());
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(got.status);
  ASSERT_TRUE(bad.has_value());
  ASSERT_EQ(bad->field_violations_size(), 1);
  EXPECT_EQ(bad->field_violations(0).field(), "machining.helix_radius");
}

}  // namespace
}  // namespace pocketing::server
