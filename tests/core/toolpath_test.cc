// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/toolpath.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <new>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <variant>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/contour.h"
#include "core/internal/level_thread.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

struct JobRun {
  absl::Status status;
  ToolpathSummary summary;
  std::vector<OffsetLevel> levels;
};

JobRun Generate(const Pocket& pocket, const ToolpathOptions& options,
                std::optional<Grid> given_grid = std::nullopt) {
  JobRun run;
  const auto defects = CheckPocket(pocket, options.tolerance);
  EXPECT_TRUE(defects.empty()) << defects.front().message;
  const Boundary boundary = Boundary::Build(pocket, options.tolerance);
  const Grid grid =
      given_grid ? *given_grid : PlanGrid(boundary.bounds(), options, uint64_t{1} << 26);
  auto result = GenerateToolpath(boundary, options, grid, [&run](OffsetLevel&& level) {
    run.levels.push_back(std::move(level));
    return true;
  });
  run.status = result.status();
  if (result.ok()) run.summary = *result;
  return run;
}

ToolpathOptions Options(Scheme scheme, double r, double s, double h) {
  ToolpathOptions o;
  o.scheme = scheme;
  o.tool_radius = r;
  o.stepover = s;
  o.grid_resolution = h;
  return o;
}

struct Topology {
  int outers;
  int holes;
};

std::vector<Topology> TopologyOf(const JobRun& run) {
  std::vector<Topology> t;
  for (const OffsetLevel& level : run.levels) {
    Topology c{0, 0};
    for (const Contour& contour : level.contours) (contour.is_hole ? c.holes : c.outers)++;
    t.push_back(c);
  }
  return t;
}

void ExpectTopology(const JobRun& run, const std::vector<Topology>& expected, const char* what) {
  const auto got = TopologyOf(run);
  ASSERT_EQ(got.size(), expected.size()) << what;
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].outers, expected[k].outers) << what << " level " << k;
    EXPECT_EQ(got[k].holes, expected[k].holes) << what << " level " << k;
  }
}

// Returns the largest |phi_exact(v) - offset| over every vertex, and checks
// the contour invariants: offsets R + kS, outer loops counter-clockwise, holes
// clockwise, no repeated consecutive points.
double MaxVertexError(const JobRun& run, const ToolpathOptions& o,
                      const std::function<double(Vec2)>& exact) {
  double worst = 0.0;
  for (size_t k = 0; k < run.levels.size(); ++k) {
    const OffsetLevel& level = run.levels[k];
    EXPECT_EQ(level.index, k);
    EXPECT_DOUBLE_EQ(level.offset, o.tool_radius + k * o.stepover);
    for (const Contour& c : level.contours) {
      EXPECT_GE(c.points.size(), 3u);
      EXPECT_EQ(SignedArea(c.points) < 0.0, c.is_hole);
      for (size_t i = 0; i < c.points.size(); ++i) {
        EXPECT_NE(c.points[i], c.points[(i + 1) % c.points.size()]);
        worst = std::max(worst, std::abs(exact(c.points[i]) - level.offset));
      }
    }
  }
  return worst;
}

// ErrorBound is the vertex error we hold each scheme to. First-order
// marching error grows slowly (about logarithmically) with the distance the
// front travels in cells: Table 1's max is 0.45h for the multi-stencil scheme
// 35 cells from the source; these pockets' fronts travel up to 100 cells, and
// linear interpolation along cell edges adds O(h^2 / radius). kExact is exact
// to the closest-point solver's tolerance.
double ErrorBound(Scheme scheme, double h) {
  switch (scheme) {
    case Scheme::kAxis:
      return 1.5 * h;
    case Scheme::kMultiStencil:
      return 0.75 * h;
    case Scheme::kExact:
      return 1e-9;
  }
  return 0.0;
}

TEST(ToolpathTest, Fig10LevelsAndLoopsMatchTheExactOffsets) {
  // R = 11, S = 22: levels at 11, 33, 55, 77, 99; the largest distance is
  // 103.5 (between the islands, above and below), so 121 is beyond it.
  const std::vector<Topology> expected = {{1, 2}, {1, 2}, {1, 0}, {2, 0}, {2, 0}};
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    for (double h : {2.0, 1.0}) {
      const ToolpathOptions o = Options(scheme, 11.0, 22.0, h);
      const JobRun run = Generate(testing::Fig10Pocket(), o);
      ASSERT_TRUE(run.status.ok()) << run.status;
      ExpectTopology(run, expected, SchemeName(scheme));
      const double err = MaxVertexError(run, o, testing::Fig10Distance);
      std::printf("fig10 %s h=%g: max vertex error %.4g (%.3g h)\n", SchemeName(scheme), h, err,
                  err / h);
      EXPECT_LE(err, ErrorBound(scheme, h)) << SchemeName(scheme);
      EXPECT_NEAR(run.summary.max_distance, 103.5, scheme == Scheme::kExact ? 1.5 * h : 2 * h);
      EXPECT_EQ(run.summary.level_count, 5u);
    }
  }
}

TEST(ToolpathTest, Fig10ParentsFollowTheRegionComponents) {
  const JobRun run = Generate(testing::Fig10Pocket(), Options(Scheme::kMultiStencil, 11, 22, 1.0));
  ASSERT_EQ(run.levels.size(), 5u);
  for (const Contour& c : run.levels[0].contours) EXPECT_EQ(c.parent, -1);
  for (size_t k = 1; k < run.levels.size(); ++k) {
    for (const Contour& c : run.levels[k].contours) {
      ASSERT_GE(c.parent, 0);
      ASSERT_LT(c.parent, static_cast<int>(run.levels[k - 1].contours.size()));
      const Contour& parent = run.levels[k - 1].contours[c.parent];
      EXPECT_FALSE(parent.is_hole);
      EXPECT_TRUE(ContainsPoint(parent.points, c.points[0]));
    }
  }
  // The split at level 3: the two outer loops have the same parent, and at
  // level 4 each has its own.
  EXPECT_EQ(run.levels[3].contours[0].parent, run.levels[3].contours[1].parent);
  EXPECT_NE(run.levels[4].contours[0].parent, run.levels[4].contours[1].parent);
}

// A dumbbell: two 100 x 100 squares joined by a 20-wide neck. The neck
// closes at offset 10: one loop before, two after.
Pocket Dumbbell() {
  Pocket p;
  const Vec2 pts[] = {{0, 0},     {100, 0},   {100, 40}, {140, 40}, {140, 0},   {240, 0},
                      {240, 100}, {140, 100}, {140, 60}, {100, 60}, {100, 100}, {0, 100}};
  for (int k = 0; k < 12; ++k) p.boundary.segments.push_back(Line{pts[k], pts[(k + 1) % 12]});
  return p;
}

TEST(ToolpathTest, DumbbellSplitsWhereTheNeckCloses) {
  // Levels 4, 8 | 12, 16, ..., 48 (max distance 50 at the squares' centres).
  std::vector<Topology> expected = {{1, 0}, {1, 0}};
  for (int k = 2; k < 12; ++k) expected.push_back({2, 0});
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    const JobRun run = Generate(Dumbbell(), Options(scheme, 4, 4, 0.5));
    ASSERT_TRUE(run.status.ok());
    ExpectTopology(run, expected, SchemeName(scheme));
  }
}

TEST(ToolpathTest, TwoIslandsMergeThenJoinTheWalls) {
  // Circles of radius 20 at (100, 150) and (200, 150) in [0, 300]^2: their
  // offsets merge at 30 (gap 60), reach the side walls at 40 (gap 80), and
  // the largest distance is 72.35 (at (150, 72.35) and its mirror).
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 300, 300);
  p.islands.push_back(CircleLoop({100, 150}, 20));
  p.islands.push_back(CircleLoop({200, 150}, 20));
  const std::vector<Topology> expected = {{1, 2}, {1, 2}, {1, 2}, {1, 1}, {2, 0}, {2, 0}, {2, 0}};
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    const JobRun run = Generate(p, Options(scheme, 5, 10, 1.0));
    ASSERT_TRUE(run.status.ok());
    ExpectTopology(run, expected, SchemeName(scheme));
  }
}

TEST(ToolpathTest, ThinWallKeepsTheToolOutOfAGapItDoesNotFit) {
  // An island 0.3 from the left wall (less than h): the gap is too narrow for
  // the tool, so the first level (R = 2) is one outer loop around the island
  // and the wall together, and no vertex comes closer than R to either.
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 100, 100);
  p.islands.push_back(RectangleLoop(0.3, 30, 40, 70));
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    const ToolpathOptions o = Options(scheme, 2.0, 2.0, 1.0);
    const JobRun run = Generate(p, o);
    ASSERT_TRUE(run.status.ok());
    ASSERT_FALSE(run.levels.empty());
    EXPECT_EQ(TopologyOf(run)[0].outers, 1) << SchemeName(scheme);
    EXPECT_EQ(TopologyOf(run)[0].holes, 0) << SchemeName(scheme);
    const auto exact = [](Vec2 q) {
      return std::min(
          {q.x, 100 - q.x, q.y, 100 - q.y, testing::RectangleDistance(q, 0.3, 30, 40, 70)});
    };
    EXPECT_LE(MaxVertexError(run, o, exact), ErrorBound(scheme, o.grid_resolution))
        << SchemeName(scheme);
  }
}

TEST(ToolpathTest, CirclePocketLevelsAreConcentricCircles) {
  Pocket p;
  p.boundary = CircleLoop({50, 50}, 40);
  const ToolpathOptions o = Options(Scheme::kMultiStencil, 3, 5, 0.5);
  const JobRun run = Generate(p, o);
  ASSERT_TRUE(run.status.ok());
  // Offsets 3, 8, ..., 38 (< 40).
  ASSERT_EQ(run.levels.size(), 8u);
  for (const OffsetLevel& level : run.levels) ASSERT_EQ(level.contours.size(), 1u);
  const double err = MaxVertexError(run, o, [](Vec2 q) { return 40.0 - Distance(q, {50, 50}); });
  // The front travels 37 units = 74 cells towards the centre.
  EXPECT_LE(err, 1.5 * o.grid_resolution);
}

TEST(ToolpathTest, MaxLevelsCapsTheLevels) {
  ToolpathOptions o = Options(Scheme::kMultiStencil, 11, 22, 2.0);
  o.max_levels = 2;
  const JobRun run = Generate(testing::Fig10Pocket(), o);
  ASSERT_TRUE(run.status.ok());
  EXPECT_EQ(run.levels.size(), 2u);
  EXPECT_EQ(run.summary.level_count, 2u);
  // The march stopped early: fewer nodes than the region has.
  const JobRun full = Generate(testing::Fig10Pocket(), Options(Scheme::kMultiStencil, 11, 22, 2.0));
  EXPECT_LT(run.summary.marched_nodes, full.summary.marched_nodes);
}

TEST(ToolpathTest, ToolTooLargeGivesNoLevelsAndAWarning) {
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 10, 10);
  const JobRun run = Generate(p, Options(Scheme::kMultiStencil, 6, 6, 0.5));
  ASSERT_TRUE(run.status.ok());
  EXPECT_TRUE(run.levels.empty());
  ASSERT_EQ(run.summary.warnings.size(), 1u);
  EXPECT_NE(run.summary.warnings[0].find("does not fit"), std::string::npos);
}

TEST(ToolpathTest, SinkReturningFalseCancels) {
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  const ToolpathOptions o = Options(Scheme::kMultiStencil, 11, 22, 2.0);
  int calls = 0;
  auto result = GenerateToolpath(b, o, PlanGrid(b.bounds(), o, 1u << 26),
                                 [&calls](OffsetLevel&&) { return ++calls < 2; });
  EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 2);
}

TEST(ToolpathTest, StopRequestedCancels) {
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  const ToolpathOptions o = Options(Scheme::kMultiStencil, 11, 22, 0.5);
  auto result = GenerateToolpath(
      b, o, PlanGrid(b.bounds(), o, 1u << 26), [](OffsetLevel&&) { return true; },
      [] { return true; });
  EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled);
}

// SegmentNumbers flattens a segment into its kind and every number in it,
// for comparing segments exactly.
std::vector<double> SegmentNumbers(const Segment& segment) {
  std::vector<double> out = {static_cast<double>(segment.index())};
  auto put = [&out](Vec2 p) {
    out.push_back(p.x);
    out.push_back(p.y);
  };
  std::visit(
      [&](const auto& s) {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Line>) {
          put(s.start);
          put(s.end);
        } else if constexpr (std::is_same_v<T, Arc>) {
          put(s.center);
          out.insert(out.end(), {s.radius, s.start_angle, s.sweep_angle});
        } else if constexpr (std::is_same_v<T, CubicBezier>) {
          for (Vec2 p : {s.p0, s.p1, s.p2, s.p3}) put(p);
        } else if constexpr (std::is_same_v<T, Nurbs>) {
          out.push_back(s.degree);
          out.insert(out.end(), s.knots.begin(), s.knots.end());
          for (Vec2 p : s.control_points) put(p);
          out.insert(out.end(), s.weights.begin(), s.weights.end());
        } else {
          for (Vec2 p : s.points) put(p);
          out.insert(out.end(), s.bulges.begin(), s.bulges.end());
        }
      },
      segment);
  return out;
}

// ExpectSameJob checks that two runs gave the same levels, bit for bit, and
// the same summary counts.
void ExpectSameJob(const JobRun& a, const JobRun& b, const std::string& what) {
  ASSERT_EQ(a.status.code(), b.status.code()) << what;
  ASSERT_EQ(a.levels.size(), b.levels.size()) << what;
  for (size_t k = 0; k < a.levels.size(); ++k) {
    const OffsetLevel& la = a.levels[k];
    const OffsetLevel& lb = b.levels[k];
    EXPECT_EQ(la.index, lb.index) << what;
    EXPECT_EQ(la.offset, lb.offset) << what;
    EXPECT_EQ(la.topology_unresolved, lb.topology_unresolved) << what << " level " << k;
    EXPECT_EQ(la.topology_note, lb.topology_note) << what << " level " << k;
    ASSERT_EQ(la.contours.size(), lb.contours.size()) << what << " level " << k;
    for (size_t c = 0; c < la.contours.size(); ++c) {
      const Contour& ca = la.contours[c];
      const Contour& cb = lb.contours[c];
      EXPECT_EQ(ca.points, cb.points) << what << " level " << k << " contour " << c;
      EXPECT_EQ(ca.parent, cb.parent) << what << " level " << k << " contour " << c;
      EXPECT_EQ(ca.is_hole, cb.is_hole) << what << " level " << k << " contour " << c;
      ASSERT_EQ(ca.segments.size(), cb.segments.size()) << what << " level " << k;
      for (size_t s = 0; s < ca.segments.size(); ++s) {
        EXPECT_EQ(SegmentNumbers(ca.segments[s]), SegmentNumbers(cb.segments[s]))
            << what << " level " << k << " contour " << c << " segment " << s;
      }
    }
  }
  EXPECT_EQ(a.summary.level_count, b.summary.level_count) << what;
  EXPECT_EQ(a.summary.initialized_nodes, b.summary.initialized_nodes) << what;
  EXPECT_EQ(a.summary.marched_nodes, b.summary.marched_nodes) << what;
  EXPECT_EQ(a.summary.max_distance, b.summary.max_distance) << what;
  EXPECT_EQ(a.summary.warnings, b.summary.warnings) << what;
}

ToolpathOptions WithLevelThread(ToolpathOptions o, bool thread) {
  o.level_thread_nodes = thread ? 0 : std::numeric_limits<uint64_t>::max();
  return o;
}

TEST(ToolpathTest, LevelThreadGivesTheSameJobAsOneThread) {
  // Levels built on the second thread while the march goes on must be the
  // levels built between march steps: the same nodes, read once final.
  struct Case {
    const char* what;
    Pocket pocket;
    ToolpathOptions options;
  };
  std::vector<Case> cases = {
      {"fig10 exact", testing::Fig10Pocket(), Options(Scheme::kExact, 11, 22, 1.0)},
      {"fig10 exact fine", testing::Fig10Pocket(), Options(Scheme::kExact, 11, 22, 0.5)},
      {"fig10 multi_stencil", testing::Fig10Pocket(), Options(Scheme::kMultiStencil, 11, 22, 1.0)},
      {"fig10 axis", testing::Fig10Pocket(), Options(Scheme::kAxis, 11, 22, 1.0)},
      {"three islands exact", testing::ThreeIslandsPocket(), Options(Scheme::kExact, 2, 3, 0.25)},
      {"three islands axis", testing::ThreeIslandsPocket(), Options(Scheme::kAxis, 2, 3, 0.25)},
      {"blob (spline) exact", testing::BlobPocket(), Options(Scheme::kExact, 1, 1.5, 0.1)},
      {"many islands exact", testing::ManyIslandsPocket(), Options(Scheme::kExact, 3, 4, 1.0)},
      {"fig10 exact, small stepover", testing::Fig10Pocket(), Options(Scheme::kExact, 11, 2, 1.0)},
  };
  Case capped{"fig10 exact, 3 levels", testing::Fig10Pocket(),
              Options(Scheme::kExact, 11, 22, 1.0)};
  capped.options.max_levels = 3;
  cases.push_back(capped);
  for (const Case& c : cases) {
    const JobRun one = Generate(c.pocket, WithLevelThread(c.options, false));
    const JobRun two = Generate(c.pocket, WithLevelThread(c.options, true));
    ASSERT_TRUE(one.status.ok()) << c.what;
    EXPECT_GE(one.levels.size(), 3u) << c.what;
    ExpectSameJob(one, two, c.what);
  }
}

TEST(ToolpathTest, LevelThreadGivesTheSameJobWhenTheGridCutsThePocket) {
  // Grids whose border is inside Fig. 10's region: a level that a border
  // node reaches is traced over the whole grid (with the outside marked) on
  // the marching thread, in order with the thread's levels. The first grid's
  // top row is at y = 487, 13 below the pocket's top wall and inside
  // kExact's seeded band, so levels 11, 12 and 13 are traced whole and the
  // rest from their nodes on the thread. The grid schemes seed no band
  // there, and the second grid's whole border is inside the region: every
  // level is traced whole.
  const Pocket pocket = testing::Fig10Pocket();
  struct Case {
    Scheme scheme;
    double stepover;
    Box box;
  };
  const Case cases[] = {
      {Scheme::kExact, 1, {{0, 0}, {500, 485}}},
      {Scheme::kMultiStencil, 4, {{0, 0}, {500, 485}}},
      {Scheme::kExact, 22, {{20, 20}, {480, 300}}},
  };
  for (const Case& c : cases) {
    const ToolpathOptions o = Options(c.scheme, 11, c.stepover, 1.0);
    const Grid grid = GridFor(c.box, 1.0);
    const JobRun one = Generate(pocket, WithLevelThread(o, false), grid);
    const JobRun two = Generate(pocket, WithLevelThread(o, true), grid);
    ASSERT_TRUE(one.status.ok());
    EXPECT_GE(one.levels.size(), 5u);
    ExpectSameJob(one, two, absl::StrCat(SchemeName(c.scheme), " S = ", c.stepover));
  }
}

TEST(ToolpathTest, LevelThreadKeepsTheSinkOnTheCallingThread) {
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  const ToolpathOptions o = WithLevelThread(Options(Scheme::kExact, 11, 22, 0.5), true);
  const std::thread::id caller = std::this_thread::get_id();
  int calls = 0, elsewhere = 0;
  auto result = GenerateToolpath(b, o, PlanGrid(b.bounds(), o, 1u << 26), [&](OffsetLevel&&) {
    ++calls;
    if (std::this_thread::get_id() != caller) ++elsewhere;
    return true;
  });
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(elsewhere, 0);
}

TEST(ToolpathTest, LevelThreadSinkReturningFalseCancels) {
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  for (int stop_at : {1, 2, 4}) {
    const ToolpathOptions o = WithLevelThread(Options(Scheme::kExact, 11, 22, 0.5), true);
    std::vector<double> offsets;
    auto result =
        GenerateToolpath(b, o, PlanGrid(b.bounds(), o, 1u << 26), [&](OffsetLevel&& level) {
          offsets.push_back(level.offset);
          return static_cast<int>(offsets.size()) < stop_at;
        });
    EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled) << stop_at;
    EXPECT_NE(result.status().message().find("sink"), std::string::npos) << stop_at;
    ASSERT_EQ(offsets.size(), static_cast<size_t>(stop_at));
    for (int k = 0; k < stop_at; ++k) EXPECT_EQ(offsets[k], 11.0 + 22.0 * k);
  }
}

TEST(ToolpathTest, LevelThreadStopRequestedCancels) {
  // Stopped at several points of the march, with levels on the thread.
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  const ToolpathOptions o = WithLevelThread(Options(Scheme::kExact, 11, 22, 0.5), true);
  for (int polls : {1, 20, 80, 160}) {
    int calls = 0, levels = 0;
    auto result = GenerateToolpath(
        b, o, PlanGrid(b.bounds(), o, 1u << 26),
        [&levels](OffsetLevel&&) {
          ++levels;
          return true;
        },
        [&calls, polls] { return ++calls >= polls; });
    EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled) << polls;
    EXPECT_NE(result.status().message().find("marching"), std::string::npos) << polls;
    EXPECT_LT(levels, 5) << polls;
  }
}

TEST(LevelThreadTest, BuildsInOrderAndPausesAfterALevelItCannotMake) {
  using Thread = internal::LevelThread<int, int>;
  Thread thread([](const int& job) -> std::optional<int> {
    if (job == 3) return std::nullopt;
    return job * 10;
  });
  for (int job = 1; job <= 5; ++job) thread.Submit(job);
  std::vector<Thread::Finished> got;
  // Everything up to the job it cannot make, then nothing until Resume.
  while (got.empty() || got.back().level.has_value()) {
    thread.WaitForFinished();
    for (Thread::Finished& f : thread.TakeFinished()) got.push_back(std::move(f));
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].job, 1);
  EXPECT_EQ(got[0].level, 10);
  EXPECT_EQ(got[1].job, 2);
  EXPECT_EQ(got[1].level, 20);
  EXPECT_EQ(got[2].job, 3);
  EXPECT_FALSE(got[2].level.has_value());
  thread.WaitForFinished();  // paused: returns with jobs 4 and 5 queued
  EXPECT_TRUE(thread.TakeFinished().empty());
  EXPECT_EQ(thread.outstanding(), 2u);
  thread.Resume();
  while (thread.outstanding() > 0) {
    thread.WaitForFinished();
    for (Thread::Finished& f : thread.TakeFinished()) got.push_back(std::move(f));
  }
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[3].level, 40);
  EXPECT_EQ(got[4].level, 50);
}

TEST(LevelThreadTest, RethrowsWhatBuildThrew) {
  using Thread = internal::LevelThread<int, int>;
  Thread thread([](const int& job) -> std::optional<int> {
    if (job == 2) throw std::bad_alloc();
    return job;
  });
  for (int job = 1; job <= 4; ++job) thread.Submit(job);
  bool threw = false;
  // Bounded: the thread stops at job 2, so a few waits see the error.
  for (int round = 0; round < 10 && !threw; ++round) {
    thread.WaitForFinished();
    try {
      thread.TakeFinished();
    } catch (const std::bad_alloc&) {
      threw = true;
    }
  }
  EXPECT_TRUE(threw);
}

TEST(ToolpathTest, BadOptionsAreInvalidArgument) {
  const Boundary b = Boundary::Build(testing::Fig10Pocket(), 1e-3);
  const Grid grid = GridFor(b.bounds(), 2.0);
  auto sink = [](OffsetLevel&&) { return true; };
  struct Case {
    const char* what;
    std::function<void(ToolpathOptions&)> mutate;
  };
  const Case cases[] = {
      {"tool_radius", [](ToolpathOptions& o) { o.tool_radius = 0; }},
      {"tool_radius", [](ToolpathOptions& o) { o.tool_radius = std::nan(""); }},
      {"stepover", [](ToolpathOptions& o) { o.stepover = -1; }},
      {"stepover", [](ToolpathOptions& o) { o.stepover = 23; }},
      {"boundary_sample_ratio", [](ToolpathOptions& o) { o.boundary_sample_ratio = 1.5; }},
      {"tolerance", [](ToolpathOptions& o) { o.tolerance = 0; }},
      {"scheme", [](ToolpathOptions& o) { o.scheme = static_cast<Scheme>(7); }},
  };
  for (const Case& c : cases) {
    ToolpathOptions o = Options(Scheme::kMultiStencil, 11, 22, 2.0);
    c.mutate(o);
    auto result = GenerateToolpath(b, o, grid, sink);
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << c.what;
    EXPECT_NE(result.status().message().find(c.what), std::string::npos) << c.what;
  }
  auto result = GenerateToolpath(b, Options(Scheme::kMultiStencil, 11, 22, 2.0), Grid{}, sink);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  // A grid whose nodes' coordinates are not finite (its origin overflowed).
  Grid overflowed = grid;
  overflowed.origin.x = -std::numeric_limits<double>::infinity();
  result = GenerateToolpath(b, Options(Scheme::kMultiStencil, 11, 22, 2.0), overflowed, sink);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(result.status().message().find("finite coordinates"), std::string::npos);
  // A grid of 65536 x 65529 nodes: fewer than 2^32, but the march's row
  // groups of 8 round it up to 65536 x 65536 = 2^32 slots, more than
  // 32-bit indices hold. Refused before anything is allocated.
  Grid huge = grid;
  huge.width = 65536;
  huge.height = 65529;
  result = GenerateToolpath(b, Options(Scheme::kMultiStencil, 11, 22, 2.0), huge, sink);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(result.status().message().find("2^32 nodes"), std::string::npos);
}

TEST(ToolpathTest, GridForASpacingThatOverflowsTheCoordinatesIsEmpty) {
  // Found by request_fuzzer: h = 8.98847e307 on a 40 x 30 pocket put the
  // origin at -inf. GridFor plans no grid instead.
  const Box box{{0, 0}, {40, 30}};
  const Grid g = GridFor(box, 8.98847e307);
  EXPECT_EQ(g.width, 0u);
  EXPECT_EQ(g.height, 0u);
  // One cell over the box, plus the margin: finite, so planned.
  EXPECT_EQ(GridFor(box, 1e300).width, static_cast<uint32_t>(2 + 2 * kGridMargin));
}

TEST(ToolpathTest, ChooseGridResolutionRespectsTheNodeLimit) {
  const Box box{{0, 0}, {500, 500}};
  ToolpathOptions o = Options(Scheme::kExact, 11, 22, 0);
  EXPECT_DOUBLE_EQ(ChooseGridResolution(box, o, uint64_t{1} << 40), 11.0 / 4.0);
  o.scheme = Scheme::kMultiStencil;
  EXPECT_DOUBLE_EQ(ChooseGridResolution(box, o, uint64_t{1} << 40), 11.0 / 16.0);
  const double h = ChooseGridResolution(box, o, 10000);
  EXPECT_LE(GridNodeCount(box, h), 10000.0);
  EXPECT_GT(GridNodeCount(box, h / 1.05), 10000.0);
  const Grid g = PlanGrid(box, o, 10000);
  EXPECT_LE(g.node_count(), 10000u);
}

// ---------------------------------------------------------------------------
// Certified topology for kExact (docs/design/certified_topology.md, "Level
// topology").

// RasterField is the exact signed distance sampled on a square raster: the
// independent check of a level's loop count.
struct RasterField {
  Box box;
  double step = 0.0;
  int nx = 0, ny = 0;
  std::vector<double> phi;
};

RasterField SampleField(const Boundary& boundary, double step) {
  RasterField f;
  f.box = boundary.bounds().Inflated(2.0 * step);
  f.step = step;
  f.nx = static_cast<int>(std::ceil(f.box.width() / step)) + 1;
  f.ny = static_cast<int>(std::ceil(f.box.height() / step)) + 1;
  f.phi.resize(static_cast<size_t>(f.nx) * f.ny);
  for (int j = 0; j < f.ny; ++j) {
    for (int i = 0; i < f.nx; ++i) {
      f.phi[static_cast<size_t>(j) * f.nx + i] =
          boundary.SignedDistance({f.box.min.x + i * step, f.box.min.y + j * step});
    }
  }
  return f;
}

// RasterLoops is what the raster sees of {phi = level}: the components of
// {phi >= level} (8-connected) and the bounded components of {phi < level}
// (4-connected; the raster's border is outside the pocket, so the one
// touching it is the unbounded one), the complementary pair for which
// digital components and their boundaries agree. `thin` is set when some
// component has no node more than one step from the level: it may be a
// piece of a sliver the raster breaks (the tip of an acute offset corner)
// rather than a loop of its own, so the count is not to be trusted.
struct RasterLoops {
  int count = 0;
  bool thin = false;
};

RasterLoops CountRasterLoops(const RasterField& f, double level) {
  std::vector<uint8_t> seen(f.phi.size(), 0);
  RasterLoops loops;
  std::vector<int> stack;
  for (int side = 0; side < 2; ++side) {
    const bool above = side == 0;
    for (size_t start = 0; start < f.phi.size(); ++start) {
      if (seen[start] || (f.phi[start] >= level) != above) continue;
      seen[start] = 1;
      stack.assign(1, static_cast<int>(start));
      bool bounded = true;
      double farthest = 0.0;  // from the level, on the component's side
      while (!stack.empty()) {
        const int n = stack.back();
        stack.pop_back();
        farthest = std::max(farthest, std::abs(f.phi[n] - level));
        const int i = n % f.nx, j = n / f.nx;
        if (i == 0 || j == 0 || i == f.nx - 1 || j == f.ny - 1) bounded = false;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            if ((di == 0 && dj == 0) || (!above && di != 0 && dj != 0)) continue;
            const int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= f.nx || jj >= f.ny) continue;
            const int m = jj * f.nx + ii;
            if (seen[m] || (f.phi[m] >= level) != above) continue;
            seen[m] = 1;
            stack.push_back(m);
          }
        }
      }
      if (above || bounded) {
        ++loops.count;
        if (farthest <= f.step) loops.thin = true;
      }
    }
  }
  return loops;
}

struct CertifiedRun {
  JobRun run;
  int flagged = 0;
  int certified = 0;                    // levels flagged without certification that are not now
  int corrected = 0;                    // levels not flagged either way whose loops changed
  int extra = 0;                        // levels above every grid node only the rebuild found
  double max_error = 0.0;               // vertices, over the levels not in doubt
  double max_chord = 0.0;               // chord midpoints, over the rebuilt levels
  std::vector<double> below_tolerance;  // offsets left in doubt for a feature below it
};

// RunCertified runs kExact with and without certification. A level the
// grid did not doubt is either identical, bit for bit, or was corrected
// (the exact rebuild found other loops, or the grid's projection joined
// pieces by chords): its chords are then checked like a rebuilt level's.
CertifiedRun RunCertified(const Pocket& pocket, ToolpathOptions o) {
  CertifiedRun c;
  o.scheme = Scheme::kExact;
  o.certify_topology = false;
  const JobRun plain = Generate(pocket, o);
  o.certify_topology = true;
  c.run = Generate(pocket, o);
  EXPECT_TRUE(plain.status.ok() && c.run.status.ok());
  // The exact rebuild may find a last level above every grid node (a loop
  // smaller than a cell), never fewer levels.
  EXPECT_LE(plain.levels.size(), c.run.levels.size());
  EXPECT_LE(c.run.levels.size(), plain.levels.size() + 1);
  const Boundary boundary = Boundary::Build(pocket, o.tolerance);
  const OffsetLevel none;  // before a level only the rebuild found: no loops
  for (size_t k = 0; k < c.run.levels.size(); ++k) {
    const OffsetLevel& before = k < plain.levels.size() ? plain.levels[k] : none;
    const OffsetLevel& after = c.run.levels[k];
    if (k >= plain.levels.size()) ++c.extra;
    if (after.topology_unresolved) {
      // Only a feature below the tolerance may stay in doubt (the caller
      // checks that it is real).
      if (after.topology_note.find("below the tolerance") != std::string::npos) {
        c.below_tolerance.push_back(after.offset);
      } else {
        ++c.flagged;
      }
    }
    if (before.topology_unresolved && !after.topology_unresolved) ++c.certified;
    bool corrected = false;
    auto same_loops = [](const OffsetLevel& a, const OffsetLevel& b) {
      bool same = a.contours.size() == b.contours.size();
      for (size_t i = 0; same && i < a.contours.size(); ++i) {
        same = a.contours[i].points == b.contours[i].points;
      }
      return same;
    };
    if (!before.topology_unresolved) {
      // The rebuild may find a critical value within the tolerance of a
      // level the grid did not doubt (counted in below_tolerance above).
      if (!after.topology_unresolved) {
        EXPECT_EQ(before.topology_note, after.topology_note);
      }
      const bool same = same_loops(before, after);
      if (!same) {
        corrected = true;
        ++c.corrected;
      }
      for (size_t i = 0; same && i < before.contours.size(); ++i) {
        // Parents index the previous level, which certification may have
        // rebuilt.
        if (k == 0 ||
            (k < plain.levels.size() && same_loops(plain.levels[k - 1], c.run.levels[k - 1]))) {
          EXPECT_EQ(before.contours[i].parent, after.contours[i].parent) << "level " << k;
        }
      }
    }
    for (const Contour& contour : after.contours) {
      if (after.topology_unresolved) break;
      for (size_t i = 0; i < contour.points.size(); ++i) {
        const Vec2 p = contour.points[i];
        const Vec2 q = contour.points[(i + 1) % contour.points.size()];
        c.max_error =
            std::max(c.max_error, std::abs(boundary.SignedDistance(p) - after.contour_offset));
        if (before.topology_unresolved || corrected) {  // rebuilt; the grid's chords are not
          c.max_chord = std::max(c.max_chord, std::abs(boundary.SignedDistance(Lerp(p, q, 0.5)) -
                                                       after.contour_offset));
        }
      }
    }
  }
  return c;
}

// ExpectRasterCounts checks every level's loop count against the raster,
// where the raster can be trusted: the same count at level - margin, level
// and level + margin (away from a critical value) and no thin component.
// Returns how many levels it compared.
int ExpectRasterCounts(const JobRun& run, const RasterField& field, double margin,
                       const std::string& what) {
  int compared = 0;
  for (const OffsetLevel& level : run.levels) {
    if (level.topology_unresolved) continue;
    const RasterLoops at = CountRasterLoops(field, level.offset);
    const RasterLoops below = CountRasterLoops(field, level.offset - margin);
    const RasterLoops above = CountRasterLoops(field, level.offset + margin);
    if (at.thin || below.count != at.count || above.count != at.count) continue;
    ++compared;
    EXPECT_EQ(static_cast<int>(level.contours.size()), at.count)
        << what << " level " << level.index << " offset " << level.offset;
  }
  return compared;
}

// ThreeIslands is a circle of radius 100 with three circular islands of
// radius 11.6714 at distance 45 from its centre, 120 degrees apart. The
// islands' offsets meet the wall's at (100 - 45 - rho)/2 = 21.66 and each
// other at (45·sqrt(3) - 2·rho)/2 = 27.3 (the pinch; the necks close at the
// midpoints between island centres, 22.5 from the pocket's centre).
constexpr double kThreeIslandRho = 11.6714;
Pocket ThreeIslands() {
  Pocket p;
  p.boundary = CircleLoop({0, 0}, 100);
  for (int k = 0; k < 3; ++k) {
    const double a = std::numbers::pi / 2 + k * 2 * std::numbers::pi / 3;
    p.islands.push_back(CircleLoop({45 * std::cos(a), 45 * std::sin(a)}, kThreeIslandRho));
  }
  return p;
}

TEST(ToolpathCertifiedTest, ThreeIslandsPinchHasTheExactOffsetsLoops) {
  const double pinch = (45.0 * std::sqrt(3.0) - 2.0 * kThreeIslandRho) / 2.0;
  const Pocket pocket = ThreeIslands();
  const RasterField field = SampleField(Boundary::Build(pocket, kDefaultTolerance), 0.2);
  for (double h : {2.0, 1.0}) {
    const ToolpathOptions o = Options(Scheme::kExact, 3, 4, h);
    const CertifiedRun c = RunCertified(pocket, o);
    const std::string what = absl::StrCat("h = ", h);
    // Levels 3 + 4k: 27 is 0.3 below the pinch (one loop: the centre joined
    // to the three lobes by necks 0.6 wide), 31 above it (four loops).
    ASSERT_GE(c.run.levels.size(), 8u) << what;
    ASSERT_NEAR(c.run.levels[6].offset, pinch - 0.3, 1e-3);
    EXPECT_EQ(c.run.levels[6].contours.size(), 1u) << what << c.run.levels[6].topology_note;
    EXPECT_EQ(c.run.levels[7].contours.size(), 4u) << what << c.run.levels[7].topology_note;
    EXPECT_EQ(c.flagged, 0) << what;
    EXPECT_TRUE(c.below_tolerance.empty()) << what;
    EXPECT_GT(c.certified, 0) << what;
    EXPECT_LE(c.max_error, 1e-9) << what;
    EXPECT_LE(c.max_chord, 1.0001 * kDefaultTolerance) << what;
    EXPECT_GT(ExpectRasterCounts(c.run, field, 0.1, what), 6) << what;
  }
}

// TwoCircleNeck is the union of two discs of radius 40 about (-30, 0) and
// (30, 0): two arcs meeting at concave corners (0, ±sqrt(700)). The
// distance at the origin is sqrt(700) (to the corners), a saddle: below it
// the level is one loop, above it two.
Pocket TwoCircleNeck() {
  const double y = std::sqrt(700.0), a = std::atan2(y, 30.0);
  Pocket p;
  p.boundary.segments.push_back(
      Arc{{30, 0}, 40, std::numbers::pi - a, -(2 * std::numbers::pi - 2 * a)});
  p.boundary.segments.push_back(Arc{{-30, 0}, 40, -a, -(2 * std::numbers::pi - 2 * a)});
  return p;
}

TEST(ToolpathCertifiedTest, TwoCircleNeckSplitsAtTheSaddle) {
  const double saddle = std::sqrt(700.0);
  const Pocket pocket = TwoCircleNeck();
  for (double below : {0.3, 0.05}) {
    for (double h : {2.0, 1.0}) {
      // Levels saddle - below, saddle + below, ...
      ToolpathOptions o = Options(Scheme::kExact, saddle - below, 2 * below, h);
      o.max_levels = 2;
      const CertifiedRun c = RunCertified(pocket, o);
      const std::string what = absl::StrCat("h = ", h, " below = ", below);
      ASSERT_EQ(c.run.levels.size(), 2u) << what;
      EXPECT_EQ(c.run.levels[0].contours.size(), 1u) << what << c.run.levels[0].topology_note;
      EXPECT_EQ(c.run.levels[1].contours.size(), 2u) << what << c.run.levels[1].topology_note;
      EXPECT_EQ(c.flagged, 0) << what;
      EXPECT_TRUE(c.below_tolerance.empty()) << what;
      EXPECT_LE(c.max_error, 1e-9) << what;
      EXPECT_LE(c.max_chord, 1.0001 * kDefaultTolerance) << what;
    }
  }
}

TEST(ToolpathCertifiedTest, SmallLateLoopIsPresentOnTheOffset) {
  // Levels 3.5 + 4k in a circle of radius 100: the last, 99.5, is a circle
  // of radius 0.5, smaller than 2h.
  Pocket p;
  p.boundary = CircleLoop({0.3, 0.1}, 100);
  for (double h : {2.0, 1.0}) {
    const CertifiedRun c = RunCertified(p, Options(Scheme::kExact, 3.5, 4, h));
    const std::string what = absl::StrCat("h = ", h);
    ASSERT_EQ(c.run.levels.size(), 25u) << what;
    const OffsetLevel& last = c.run.levels.back();
    ASSERT_EQ(last.contours.size(), 1u) << what;
    EXPECT_FALSE(last.topology_unresolved) << what << last.topology_note;
    double radius_error = 0.0;
    for (Vec2 q : last.contours[0].points) {
      radius_error = std::max(radius_error, std::abs(Distance(q, {0.3, 0.1}) - 0.5));
    }
    EXPECT_LE(radius_error, 1e-9) << what;
    EXPECT_NEAR(std::abs(SignedArea(last.contours[0].points)), std::numbers::pi * 0.25, 0.01);
    EXPECT_EQ(c.flagged, 0) << what;
    EXPECT_TRUE(c.below_tolerance.empty()) << what;
  }
}

TEST(ToolpathCertifiedTest, LoopAboveEveryGridNodeGetsItsLevel) {
  // A circle of radius 100: phi peaks at 100 at the centre, which sits
  // between grid nodes, so the largest node value m is below 100. A level
  // between m and 100 is a circle the grid cannot see: the exact rebuild
  // gives it (one loop, radius 100 - L, on the offset); without
  // certification there is no level, only a warning.
  Pocket p;
  const Vec2 centre{0.37, 0.61};
  p.boundary = CircleLoop(centre, 100);
  for (double h : {2.0, 1.0}) {
    // The planned grid, its nodes moved off the centre.
    Grid grid = PlanGrid(Boundary::Build(p, kDefaultTolerance).bounds(),
                         Options(Scheme::kExact, 3.5, 4, h), uint64_t{1} << 26);
    grid.origin = grid.origin - Vec2{0.37 * h, 0.61 * h};
    grid.width += 1;
    grid.height += 1;
    const JobRun probe = Generate(p, Options(Scheme::kExact, 3.5, 4, h), grid);
    ASSERT_TRUE(probe.status.ok());
    const double m = probe.summary.max_distance;
    ASSERT_LT(m, 100.0 - 1e-3) << "h = " << h;
    ToolpathOptions o = Options(Scheme::kExact, 0.5 * (m + 100.0), 1.0, h);
    o.certify_topology = false;
    const JobRun plain = Generate(p, o, grid);
    ASSERT_TRUE(plain.status.ok());
    EXPECT_TRUE(plain.levels.empty()) << "h = " << h;
    o.certify_topology = true;
    const JobRun run = Generate(p, o, grid);
    ASSERT_TRUE(run.status.ok());
    ASSERT_EQ(run.levels.size(), 1u) << "h = " << h;
    const OffsetLevel& level = run.levels[0];
    EXPECT_FALSE(level.topology_unresolved) << level.topology_note;
    ASSERT_EQ(level.contours.size(), 1u);
    for (Vec2 q : level.contours[0].points) {
      EXPECT_NEAR(Distance(q, centre), 100.0 - o.tool_radius, 1e-9);
    }
    EXPECT_EQ(run.summary.certified_levels, 1u);
  }
}

TEST(ToolpathCertifiedTest, LevelThroughAnExactPinchIsCertifiedHalfAToleranceBelow) {
  // A 100 x 60 rectangle with a round island of radius 10 at its centre:
  // the gaps to the long walls are 20, so at L = 10 the island's offset
  // touches the walls' at (50, 10) and (50, 50), two pinches exactly on
  // the level (a gap of one tool diameter, as drawn in real parts). No
  // loops can be certified at L; those of L - tolerance/2 can: one outer
  // loop and one hole (the necks still open, about 2·sqrt(2·10·5e-4) =
  // 0.2 wide), every vertex on that offset.
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 100, 60);
  p.islands.push_back(CircleLoop({50, 30}, 10));
  for (double h : {1.0, 0.5}) {
    ToolpathOptions o = Options(Scheme::kExact, 10, 4, h);
    o.max_levels = 1;
    const JobRun run = Generate(p, o);
    ASSERT_TRUE(run.status.ok());
    ASSERT_EQ(run.levels.size(), 1u);
    const OffsetLevel& level = run.levels[0];
    EXPECT_FALSE(level.topology_unresolved) << level.topology_note;
    EXPECT_EQ(level.offset, 10.0);
    EXPECT_EQ(level.contour_offset, 10.0 - kDefaultTolerance / 2.0);
    int holes = 0;
    for (const Contour& c : level.contours) holes += c.is_hole;
    EXPECT_EQ(level.contours.size(), 2u) << "h = " << h;
    EXPECT_EQ(holes, 1) << "h = " << h;
    const Boundary boundary = Boundary::Build(p, kDefaultTolerance);
    for (const Contour& c : level.contours) {
      for (Vec2 q : c.points) {
        EXPECT_NEAR(boundary.SignedDistance(q), level.contour_offset, 1e-9);
      }
    }
    bool warned = false;
    for (const std::string& w : run.summary.warnings) {
      warned |= w.find("pinch or peak") != std::string::npos;
    }
    EXPECT_TRUE(warned);
  }
}

TEST(ToolpathCertifiedTest, RebuildPastItsBoundIsFlaggedSayingSo) {
  // With a bound of 16 squares per level no level can be decided: each is
  // flagged, its note naming the bound, and keeps the grid's loops (the
  // same as with certification off).
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 60, 40);
  p.islands.push_back(CircleLoop({30, 20}, 6));
  ToolpathOptions o = Options(Scheme::kExact, 3, 4, 1);
  o.certify_max_squares = 16;
  const JobRun run = Generate(p, o);
  o.certify_topology = false;
  const JobRun plain = Generate(p, o);
  ASSERT_TRUE(run.status.ok() && plain.status.ok());
  ASSERT_EQ(run.levels.size(), plain.levels.size());
  ASSERT_FALSE(run.levels.empty());
  for (size_t k = 0; k < run.levels.size(); ++k) {
    EXPECT_TRUE(run.levels[k].topology_unresolved) << k;
    EXPECT_NE(run.levels[k].topology_note.find("work bound (16 squares"), std::string::npos)
        << run.levels[k].topology_note;
    EXPECT_EQ(run.levels[k].contours.size(), plain.levels[k].contours.size());
  }
}

TEST(ToolpathCertifiedTest, RidgeLevelOfASmallJobGivesUpWithinAScaledBudget) {
  // An annulus of radii 2 and 10, R = S = 1: the level at 4 is the ridge
  // circle (phi's maximum, along all of it). Neither it nor the offset half
  // a tolerance below (a strip 0.001 wide, 38 long) can be certified. The
  // nudge's budget scales with what the certified levels took (at most 64
  // times their most squares, at least 2^15), so the job gives up on that
  // level, saying so, after about 2^15 squares instead of 2^19 (1.6 s).
  Pocket p;
  p.boundary = CircleLoop({0, 0}, 10);
  p.islands.push_back(CircleLoop({0, 0}, 2));
  const JobRun run = Generate(p, Options(Scheme::kExact, 1, 1, 0.25));
  ASSERT_TRUE(run.status.ok()) << run.status;
  ASSERT_EQ(run.levels.size(), 3u);
  for (const OffsetLevel& level : run.levels) {
    EXPECT_FALSE(level.topology_unresolved) << level.offset << ": " << level.topology_note;
    EXPECT_EQ(level.contours.size(), 2u) << level.offset;
  }
  bool said = false;
  for (const std::string& w : run.summary.warnings) {
    said |= w.find("offset 4") != std::string::npos && w.find("not certified") != std::string::npos;
  }
  EXPECT_TRUE(said) << ::testing::PrintToString(run.summary.warnings);
  EXPECT_LT(run.summary.certify_squares, uint64_t{1} << 17);
}

// StarWithIslands is a seeded random star polygon (radius 60 to 100) with
// small polygonal and circular islands.
Pocket StarWithIslands(uint32_t seed) {
  uint64_t state = seed * 0x9E3779B97F4A7C15ull + 1;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / static_cast<double>(uint64_t{1} << 53);
  };
  Pocket p;
  const int n = 9 + static_cast<int>(uniform() * 8);
  std::vector<Vec2> v;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * (k + 0.3 * uniform()) / n;
    const double r = 60 + 40 * uniform();
    v.push_back({r * std::cos(a), r * std::sin(a)});
  }
  for (int k = 0; k < n; ++k) p.boundary.segments.push_back(Line{v[k], v[(k + 1) % n]});
  // Islands on a ring of radius 30: a circle and a triangle.
  const double a0 = 2 * std::numbers::pi * uniform();
  p.islands.push_back(CircleLoop({30 * std::cos(a0), 30 * std::sin(a0)}, 4 + 4 * uniform()));
  const double a1 = a0 + std::numbers::pi * (0.6 + 0.8 * uniform());
  const Vec2 c1{30 * std::cos(a1), 30 * std::sin(a1)};
  Loop tri;
  Vec2 corner[3];
  for (int k = 0; k < 3; ++k) {
    const double b = 2 * std::numbers::pi * k / 3 + uniform();
    corner[k] = c1 + Vec2{6 * std::cos(b), 6 * std::sin(b)};
  }
  for (int k = 0; k < 3; ++k) tri.segments.push_back(Line{corner[k], corner[(k + 1) % 3]});
  p.islands.push_back(tri);
  return p;
}

TEST(ToolpathCertifiedTest, Fig10LevelsNotInDoubtAreUnchanged) {
  // RunCertified compares every level the grid does not doubt, vertex by
  // vertex, with certification off. R 11, S 22 at h = 1 has no level in
  // doubt; R 5, S 9.5 has two: 62 (loops within 2h) is certified, and 100
  // passes exactly through (400, 400), equidistant (100) from the top wall,
  // the right wall and the right island's top: a critical point of the
  // distance, where the level's loops touch. That one must stay in doubt.
  const CertifiedRun plain =
      RunCertified(testing::Fig10Pocket(), Options(Scheme::kExact, 11, 22, 1));
  EXPECT_EQ(plain.certified, 0);
  EXPECT_EQ(plain.flagged, 0);
  EXPECT_TRUE(plain.below_tolerance.empty());
  const CertifiedRun c = RunCertified(testing::Fig10Pocket(), Options(Scheme::kExact, 5, 9.5, 1));
  EXPECT_EQ(c.certified, 1);
  EXPECT_EQ(c.flagged, 0);
  ASSERT_EQ(c.below_tolerance.size(), 1u);
  EXPECT_EQ(c.below_tolerance[0], 100.0);
  EXPECT_LE(c.max_error, 1e-9);
  EXPECT_LE(c.max_chord, 1.0001 * kDefaultTolerance);
}

TEST(ToolpathCertifiedTest, ExampleFig10JobKeepsItsLevelsAndCertifiesThePinch) {
  // examples/fig10_two_islands.json (R 11, S 22, h 1; islands at opposite
  // corners): 3, 3, 3, 2, 2, 2, 2 contours (examples/README.md). The grid
  // doubts 77 (the corridor between the islands' corners closed at 70.7,
  // leaving a pinch cell); certified, its two loops stay two, on the offset,
  // and every other level is the grid's, vertex for vertex.
  Pocket p;
  p.boundary = RectangleLoop(0, 0, 500, 500);
  p.islands.push_back(RectangleLoop(100, 300, 200, 400));
  p.islands.push_back(RectangleLoop(300, 100, 400, 200));
  const CertifiedRun c = RunCertified(p, Options(Scheme::kExact, 11, 22, 1));
  std::vector<size_t> counts;
  for (const OffsetLevel& level : c.run.levels) counts.push_back(level.contours.size());
  EXPECT_EQ(counts, (std::vector<size_t>{3, 3, 3, 2, 2, 2, 2}));
  EXPECT_EQ(c.certified, 1);
  EXPECT_EQ(c.flagged, 0);
  EXPECT_TRUE(c.below_tolerance.empty());
  EXPECT_LE(c.max_error, 1e-9);
  EXPECT_LE(c.max_chord, 1.0001 * kDefaultTolerance);
}

TEST(ToolpathCertifiedTest, RandomStarsWithIslandsHaveTheRastersLoopCounts) {
  int compared = 0, certified = 0, polylines = 0, corrected = 0, extra = 0;
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    const Pocket pocket = StarWithIslands(seed);
    const RasterField field = SampleField(Boundary::Build(pocket, kDefaultTolerance), 0.25);
    for (double h : {3.0, 1.5, 0.75}) {
      const CertifiedRun c = RunCertified(pocket, Options(Scheme::kExact, 3, 5, h));
      const std::string what = absl::StrCat("seed ", seed, " h = ", h);
      EXPECT_EQ(c.flagged, 0) << what;
      EXPECT_LE(c.max_error, 1e-9) << what;
      EXPECT_LE(c.max_chord, 1.0001 * kDefaultTolerance) << what;
      // A level left in doubt must be near a critical value of the distance
      // (a pinch or a peak within the tolerance): the raster's count changes
      // across it.
      for (double offset : c.below_tolerance) {
        EXPECT_NE(CountRasterLoops(field, offset - 0.15).count,
                  CountRasterLoops(field, offset + 0.15).count)
            << what << " offset " << offset;
      }
      certified += c.certified;
      corrected += c.corrected;
      extra += c.extra;
      compared += ExpectRasterCounts(c.run, field, 0.15, what);
      // Lines and arcs only: a polyline is a certified level whose loops the
      // projection could not turn into pieces (the refined points are kept).
      for (const OffsetLevel& level : c.run.levels) {
        bool polyline = false;
        for (const Contour& contour : level.contours) {
          for (const Segment& segment : contour.segments) {
            polyline |= std::holds_alternative<Polyline>(segment);
          }
        }
        polylines += polyline;
      }
    }
  }
  std::printf(
      "random stars: %d levels compared with the raster, %d certified (%d kept as polylines), "
      "%d the grid did not doubt corrected, %d found above every node\n",
      compared, certified, polylines, corrected, extra);
  EXPECT_GT(compared, 100);
  EXPECT_GT(certified, 10);
}

}  // namespace
}  // namespace pocketing
