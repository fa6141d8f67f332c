// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/fast_marcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

#include "core/internal/node_array.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::FieldError;
using testing::PointSourceError;
using testing::PointSourceGrid;
using testing::SeedPointSource;

FieldError MarchPointSource(Scheme scheme, double h) {
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  FastMarcher marcher(PointSourceGrid(50.0, h), scheme, std::span<const Feature>(&point, 1));
  SeedPointSource(marcher, source);
  EXPECT_TRUE(marcher.MarchUntil(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(marcher.done());
  return PointSourceError(marcher, source);
}

// The paper's Table 1 (FMM column: mean, max) for the point source in the
// middle of a 50 x 50 box.
struct Table1Row {
  double h, mean, max;
};
constexpr Table1Row kTable1[] = {
    {1.0, 0.226, 0.447}, {0.5, 0.145, 0.289}, {0.25, 0.090, 0.180}, {0.1, 0.046, 0.08}};

TEST(FastMarcherTest, PointSourceMatchesTable1) {
  for (const Table1Row& row : kTable1) {
    const FieldError axis = MarchPointSource(Scheme::kAxis, row.h);
    const FieldError multi = MarchPointSource(Scheme::kMultiStencil, row.h);
    std::printf(
        "h=%.2f axis mean %.4f max %.4f | multi_stencil mean %.4f max %.4f | paper %.3f %.3f\n",
        row.h, axis.mean, axis.max, multi.mean, multi.max, row.mean, row.max);
    EXPECT_LT(multi.mean, axis.mean) << "h=" << row.h;
    EXPECT_LT(multi.max, axis.max) << "h=" << row.h;
    EXPECT_LE(multi.mean, 1.25 * row.mean) << "h=" << row.h;
    EXPECT_LE(multi.max, 1.25 * row.max) << "h=" << row.h;
  }
}

TEST(FastMarcherTest, ExactSchemeIsExactForAPointSource) {
  for (double h : {1.0, 0.25}) {
    const FieldError exact = MarchPointSource(Scheme::kExact, h);
    EXPECT_LT(exact.max, 1e-12 * 50.0) << "h=" << h;
  }
}

TEST(FastMarcherTest, ErrorShrinksWithH) {
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil}) {
    double previous = std::numeric_limits<double>::infinity();
    for (const Table1Row& row : kTable1) {
      const double max = MarchPointSource(scheme, row.h).max;
      EXPECT_LT(max, previous) << SchemeName(scheme) << " h=" << row.h;
      previous = max;
    }
  }
}

// A first-order upwind scheme never undershoots the distance to a point source
// from exact seeds: every value is at least the exact distance (it is the
// length of some grid-constrained path).
TEST(FastMarcherTest, ValuesNeverBelowTheExactDistance) {
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    FastMarcher marcher(PointSourceGrid(50.0, 0.5), scheme, std::span<const Feature>(&point, 1));
    SeedPointSource(marcher, source);
    marcher.MarchUntil(std::numeric_limits<double>::infinity());
    const Grid& g = marcher.grid();
    for (uint32_t n = 0; n < g.node_count(); ++n) {
      ASSERT_GE(marcher.values()[n], Distance(g.PositionOf(n), source) - 1e-12)
          << SchemeName(scheme) << " node " << n;
    }
  }
}

// DiscreteSolution solves the scheme's upwind equations (Eq. 4, and Eq. 5
// for kMultiStencil) on the marcher's grid by Gauss-Seidel sweeps in the
// four diagonal orders (fast sweeping, Zhao 2005) from the same seeds
// (testing::PointSourceSeedNodes, as SeedPointSource), until
// a round of sweeps changes no node by more than 1e-13 (at most 200 rounds).
// It shares no code with FastMarcher beyond the grid.
std::vector<double> DiscreteSolution(const Grid& g, Scheme scheme, Vec2 source) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> u(g.node_count(), kInf);
  std::vector<bool> seed(g.node_count(), false);
  for (uint32_t n : testing::PointSourceSeedNodes(g, source)) {
    u[n] = Distance(g.PositionOf(n), source);
    seed[n] = true;
  }
  auto at = [&](int64_t i, int64_t j) {
    if (i < 0 || j < 0 || i >= g.width || j >= g.height) return kInf;
    return u[g.Index(static_cast<uint32_t>(i), static_cast<uint32_t>(j))];
  };
  auto solve = [](double a, double b, double hh) {
    if (a > b) std::swap(a, b);
    if (a == kInf) return kInf;
    if (b - a >= hh) return a + hh;
    return 0.5 * (a + b + std::sqrt(2.0 * hh * hh - (b - a) * (b - a)));
  };
  for (int round = 0; round < 200; ++round) {
    double change = 0.0;
    for (int order = 0; order < 4; ++order) {
      for (int64_t jj = 0; jj < g.height; ++jj) {
        const int64_t j = order & 1 ? g.height - 1 - jj : jj;
        for (int64_t ii = 0; ii < g.width; ++ii) {
          const int64_t i = order & 2 ? g.width - 1 - ii : ii;
          const uint32_t n = g.Index(static_cast<uint32_t>(i), static_cast<uint32_t>(j));
          if (seed[n]) continue;
          double t = solve(std::min(at(i - 1, j), at(i + 1, j)),
                           std::min(at(i, j - 1), at(i, j + 1)), g.h);
          if (scheme == Scheme::kMultiStencil) {
            t = std::min(t,
                         solve(std::min(at(i - 1, j - 1), at(i + 1, j + 1)),
                               std::min(at(i + 1, j - 1), at(i - 1, j + 1)), std::sqrt(2.0) * g.h));
          }
          if (t < u[n]) {
            change = std::max(change, u[n] == kInf ? kInf : u[n] - t);
            u[n] = t;
          }
        }
      }
    }
    if (change <= 1e-13) break;
  }
  return u;
}

// The march's values solve its scheme's discrete equations: they agree with
// an independent Gauss-Seidel solution of the same equations to rounding
// (1e-12, in the box's units), although the march reads Trial neighbours'
// tentative values too (fast_marcher.h, "Inputs") and takes its band in the
// untidy queue's order. The source lies off the grid's nodes at every h: a
// seed of value 0 is a wall that never expands (NonPositiveSeedsAreNeverCrossed).
TEST(FastMarcherTest, ValuesSolveTheDiscreteEquations) {
  const Vec2 source{25.31, 24.63};
  const Feature point = testing::PointSourceFeature(source);
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil}) {
    for (double h : {1.0, 0.5, 0.1}) {
      FastMarcher marcher(PointSourceGrid(50.0, h), scheme, std::span<const Feature>(&point, 1));
      SeedPointSource(marcher, source);
      ASSERT_TRUE(marcher.MarchUntil(std::numeric_limits<double>::infinity()));
      const std::vector<double> u = DiscreteSolution(marcher.grid(), scheme, source);
      double worst = 0.0;
      for (uint32_t n = 0; n < u.size(); ++n) {
        worst = std::max(worst, std::abs(marcher.values()[n] - u[n]));
      }
      std::printf("%s h=%.2f: at most %.3g from the discrete solution\n", SchemeName(scheme), h,
                  worst);
      EXPECT_LE(worst, 1e-12) << SchemeName(scheme) << " h=" << h;
    }
  }
}

TEST(FastMarcherTest, MarchUntilFinalizesEverythingUpToTheLimit) {
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  FastMarcher full(PointSourceGrid(50.0, 0.5), Scheme::kMultiStencil,
                   std::span<const Feature>(&point, 1));
  SeedPointSource(full, source);
  full.MarchUntil(std::numeric_limits<double>::infinity());

  FastMarcher part(PointSourceGrid(50.0, 0.5), Scheme::kMultiStencil,
                   std::span<const Feature>(&point, 1));
  SeedPointSource(part, source);
  const double limit = 10.0;
  ASSERT_TRUE(part.MarchUntil(limit));
  EXPECT_GT(part.front(), limit);
  EXPECT_FALSE(part.done());
  EXPECT_LE(part.max_value(), limit);
  // Every node the full march puts at or below the limit already has its
  // final value; every other node is still above the limit.
  uint64_t final_nodes = 0;
  for (uint32_t n = 0; n < full.grid().node_count(); ++n) {
    if (full.values()[n] <= limit) {
      ASSERT_EQ(part.values()[n], full.values()[n]) << n;
      ++final_nodes;
    } else {
      ASSERT_GT(part.values()[n], limit) << n;
    }
  }
  EXPECT_GT(final_nodes, 1000u);
}

TEST(FastMarcherTest, NonPositiveSeedsAreNeverCrossed) {
  // A ring of zero-valued seeds around the centre of a 21 x 21 grid, a
  // positive seed inside: nothing outside the ring is reached.
  Grid g;
  g.h = 1.0;
  g.width = g.height = 21;
  FastMarcher marcher(g, Scheme::kMultiStencil, {});
  for (uint32_t k = 5; k <= 15; ++k) {
    for (uint32_t n : {g.Index(k, 5), g.Index(k, 15), g.Index(5, k), g.Index(15, k)}) {
      marcher.Seed(n, 0.0);
    }
  }
  marcher.Seed(g.Index(10, 10), 5.0);
  marcher.MarchUntil(std::numeric_limits<double>::infinity());
  EXPECT_TRUE(marcher.done());
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      const double v = marcher.values()[g.Index(i, j)];
      if (i < 5 || i > 15 || j < 5 || j > 15) {
        EXPECT_EQ(v, kUnreached) << i << "," << j;
      } else if (i > 5 && i < 15 && j > 5 && j < 15) {
        // Inside: reached from the positive seed (and never from the
        // zero seeds, which do not expand).
        EXPECT_GT(v, 0.0) << i << "," << j;
        EXPECT_TRUE(std::isfinite(v)) << i << "," << j;
      }
    }
  }
  EXPECT_EQ(marcher.marched_count(), 9u * 9u - 1u);
}

TEST(FastMarcherTest, StopRequestedStopsTheMarch) {
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  FastMarcher marcher(PointSourceGrid(50.0, 0.1), Scheme::kAxis,
                      std::span<const Feature>(&point, 1));
  SeedPointSource(marcher, source);
  int polls = 0;
  EXPECT_FALSE(marcher.MarchUntil(std::numeric_limits<double>::infinity(),
                                  [&polls] { return ++polls == 3; }));
  EXPECT_EQ(polls, 3);
  EXPECT_FALSE(marcher.done());
  EXPECT_LT(marcher.marched_count(), marcher.grid().node_count());
}

TEST(FastMarcherTest, SeedingTwiceKeepsTheSmallerMagnitude) {
  Grid g;
  g.width = g.height = 3;
  FastMarcher marcher(g, Scheme::kAxis, {});
  marcher.Seed(4, 2.0);
  marcher.Seed(4, 1.5);
  marcher.Seed(4, 1.75);
  EXPECT_EQ(marcher.values()[4], 1.5);
}

// RetainedMarch is what one exact point-source march left, node by node,
// and the bytes RetainedMarchMemory() held while the marcher lived.
struct RetainedMarch {
  std::vector<double> values;
  std::vector<uint32_t> features;
  std::vector<float> params;
  size_t retained_while_marching = 0;
};

// MarchWithParams marches an exact point source at `source` on `grid`, with
// a Bézier feature among the features (never the nearest one) so that the
// marcher keeps per-node parameters too.
RetainedMarch MarchWithParams(const Grid& grid, Vec2 source) {
  Feature spline;
  spline.kind = FeatureKind::kBezier;
  spline.degree = 1;
  spline.points = {{-50.0, -50.0}, {-40.0, -50.0}};
  spline.weights = {1.0, 1.0};
  const std::vector<Feature> features = {testing::PointSourceFeature(source), spline};
  FastMarcher marcher(grid, Scheme::kExact, features);
  SeedPointSource(marcher, source);
  EXPECT_TRUE(marcher.MarchUntil(std::numeric_limits<double>::infinity()));
  RetainedMarch out;
  out.retained_while_marching = RetainedMarchMemory();
  for (uint32_t n = 0; n < grid.node_count(); ++n) {
    out.values.push_back(marcher.values()[n]);
    out.features.push_back(marcher.features()[n]);
    out.params.push_back(marcher.feature_params()[n]);
  }
  return out;
}

// The grid of the retention tests: 1501 x 1501 nodes, so that each of the
// four per-node arrays (1 to 8 bytes a node) is at least 2 MiB.
Grid RetentionGrid() { return PointSourceGrid(1500.0, 1.0); }

TEST(FastMarcherTest, RetainedMemoryGivesTheSameMarch) {
  const Grid grid = RetentionGrid();
  RetainMarchMemory(0);
  const RetainedMarch fresh = MarchWithParams(grid, {1000.3, 200.7});
  EXPECT_EQ(RetainedMarchMemory(), 0u);

  RetainMarchMemory(size_t{1} << 30);
  // A march from elsewhere leaves every array dirty: Alive states, other
  // values and parameters.
  MarchWithParams(grid, {300.5, 700.25});
  const size_t kept = RetainedMarchMemory();
  EXPECT_GE(kept, static_cast<size_t>(grid.node_count()) * (8 + 1 + 4 + 4));
  const RetainedMarch reused = MarchWithParams(grid, {1000.3, 200.7});
  // All four arrays were taken from the store while the march ran...
  EXPECT_EQ(reused.retained_while_marching, 0u);
  // ... and given back after.
  EXPECT_EQ(RetainedMarchMemory(), kept);
  RetainMarchMemory(0);
  EXPECT_EQ(RetainedMarchMemory(), 0u);

  ASSERT_EQ(reused.values.size(), fresh.values.size());
  uint64_t differing = 0;
  for (size_t n = 0; n < fresh.values.size(); ++n) {
    if (std::memcmp(&reused.values[n], &fresh.values[n], sizeof(double)) != 0 ||
        reused.features[n] != fresh.features[n] ||
        std::memcmp(&reused.params[n], &fresh.params[n], sizeof(float)) != 0) {
      ++differing;
    }
  }
  EXPECT_EQ(differing, 0u);
}

TEST(FastMarcherTest, RetainedMemoryStaysWithinItsLimitAndItsSizes) {
  const Grid grid = RetentionGrid();  // values 18 MiB, states 4, features 10, parameters 10
  // 19 MiB: the arrays are given back parameters first, values last, and
  // each is kept only if it fits beside those still in use: the values alone.
  RetainMarchMemory(size_t{19} << 20);
  MarchWithParams(grid, {700.0, 700.0});
  EXPECT_EQ(internal::NodeMemoryInUse(), 0u);
  EXPECT_EQ(RetainedMarchMemory(), size_t{18} << 20);
  // A march whose values (4 MiB) cannot reuse 18 MiB (more than 1/8 over)
  // returns them to make room for its own: store and arrays in use never
  // exceed the limit.
  const RetainedMarch small = MarchWithParams(PointSourceGrid(700.0, 1.0), {300.0, 300.0});
  EXPECT_EQ(small.retained_while_marching, 0u);
  EXPECT_EQ(RetainedMarchMemory(), size_t{4} << 20);

  // With room for everything: a march on a grid of 1.44e6 nodes needs 12
  // and 6 MiB arrays, and none of the kept 18, 10 and 4 MiB ones is within
  // 1/8 over: it reuses nothing, and the store keeps them while it runs.
  RetainMarchMemory(size_t{1} << 30);
  MarchWithParams(grid, {700.0, 700.0});
  const size_t kept = RetainedMarchMemory();
  EXPECT_EQ(kept, size_t{18 + 4 + 10 + 10} << 20);
  const RetainedMarch other = MarchWithParams(PointSourceGrid(1200.0, 1.0), {300.0, 300.0});
  EXPECT_EQ(other.retained_while_marching, kept);
  // Lowering the limit returns what is beyond it.
  RetainMarchMemory(size_t{8} << 20);
  EXPECT_LE(RetainedMarchMemory(), size_t{8} << 20);
  RetainMarchMemory(0);
  EXPECT_EQ(RetainedMarchMemory(), 0u);
  EXPECT_EQ(internal::NodeMemoryInUse(), 0u);
}

TEST(FastMarcherTest, RetainedMemoryIsSharedBetweenThreads) {
  // Two threads march alternately from two sources on a grid whose values
  // (2.9 MB) are kept; each march must match a fresh one. Run under TSan
  // too (scripts/test.sh).
  const Grid grid = PointSourceGrid(600.0, 1.0);
  const Vec2 sources[2] = {{100.5, 200.25}, {450.3, 500.7}};
  RetainMarchMemory(0);
  const RetainedMarch fresh[2] = {MarchWithParams(grid, sources[0]),
                                  MarchWithParams(grid, sources[1])};
  RetainMarchMemory(size_t{64} << 20);
  std::vector<uint64_t> differing(2, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 4; ++round) {
        const int which = (t + round) % 2;
        const RetainedMarch got = MarchWithParams(grid, sources[which]);
        if (std::memcmp(got.values.data(), fresh[which].values.data(),
                        got.values.size() * sizeof(double)) != 0 ||
            got.features != fresh[which].features) {
          ++differing[t];
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(differing[0] + differing[1], 0u);
  EXPECT_GT(RetainedMarchMemory(), 0u);
  RetainMarchMemory(0);
  EXPECT_EQ(RetainedMarchMemory(), 0u);
  EXPECT_EQ(internal::NodeMemoryInUse(), 0u);
}

TEST(FastMarcherTest, ZeroRangeClearsARetainedArrayWithinItsSize) {
  // One huge page of bytes: kept when freed, then reused dirty.
  constexpr size_t kSize = internal::kHugePage;
  RetainMarchMemory(size_t{8} << 20);
  {
    internal::NodeArray<uint8_t> dirty(kSize, internal::NodeMemory::kMayReuse);
    ASSERT_TRUE(dirty.zeroed());
    std::memset(dirty.data(), 0xAB, kSize);
  }
  ASSERT_EQ(RetainedMarchMemory(), kSize);
  {
    internal::NodeArray<uint8_t> reused(kSize, internal::NodeMemory::kMayReuse);
    ASSERT_FALSE(reused.zeroed());
    reused.ZeroRange(4096, kSize + 4096);  // past the end: clamped to the size
    const uint8_t* p = reused.data();
    EXPECT_EQ(std::count(p, p + 4096, uint8_t{0xAB}), 4096);
    EXPECT_EQ(std::count(p + 4096, p + kSize, uint8_t{0}), static_cast<ptrdiff_t>(kSize - 4096));
  }
  RetainMarchMemory(0);
  EXPECT_EQ(RetainedMarchMemory(), 0u);
  EXPECT_EQ(internal::NodeMemoryInUse(), 0u);
}

TEST(FastMarcherTest, SmallArraysComeFromTheHeapZeroedAndAreNeverRetained) {
  RetainMarchMemory(size_t{8} << 20);
  constexpr size_t kSmall = internal::kHeapArrayBytes / sizeof(double) - 1;
  for (int round = 0; round < 3; ++round) {
    // A dirty heap block of the same size, freed: calloc must still zero.
    void* dirty = std::malloc(kSmall * sizeof(double));
    ASSERT_NE(dirty, nullptr);
    std::memset(dirty, 0xAB, kSmall * sizeof(double));
    std::free(dirty);
    internal::NodeArray<double> small(kSmall, internal::NodeMemory::kMayReuse);
    EXPECT_TRUE(small.from_heap());
    EXPECT_TRUE(small.zeroed());
    EXPECT_EQ(small.bytes(), kSmall * sizeof(double));
    EXPECT_EQ(std::count(small.data(), small.data() + kSmall, 0.0), static_cast<ptrdiff_t>(kSmall));
    // Moved twice (construction and assignment), then freed once.
    internal::NodeArray<double> moved(std::move(small));
    EXPECT_TRUE(moved.from_heap());
    internal::NodeArray<double> assigned(16);
    assigned = std::move(moved);
    EXPECT_TRUE(assigned.from_heap());
    EXPECT_EQ(assigned.size(), kSmall);
  }
  EXPECT_EQ(RetainedMarchMemory(), 0u);
  EXPECT_EQ(internal::NodeMemoryInUse(), 0u);
  // From kHeapArrayBytes up: a mapping of its own.
  internal::NodeArray<uint8_t> mapped(internal::kHeapArrayBytes);
  EXPECT_FALSE(mapped.from_heap());
  EXPECT_TRUE(mapped.zeroed());
  RetainMarchMemory(0);
}

TEST(FastMarcherTest, SmallGridMarchesTheSameOnReusedHeapArrays) {
  // Two marches in a row on a heap-sized grid: the second gets the heap the
  // first freed and must give the same values, bit for bit.
  const Grid grid = testing::PointSourceGrid(10.0, 0.5);
  ASSERT_LT(NodeLayout::Grouped(grid).slot_count() * sizeof(double), internal::kHeapArrayBytes);
  const Vec2 source{5.0, 5.0};
  const Feature point = testing::PointSourceFeature(source);
  std::vector<double> first;
  for (int round = 0; round < 2; ++round) {
    FastMarcher marcher(grid, Scheme::kExact, std::span<const Feature>(&point, 1));
    testing::SeedPointSource(marcher, source);
    marcher.MarchUntil(std::numeric_limits<double>::infinity());
    std::vector<double> values;
    for (uint32_t n = 0; n < grid.node_count(); ++n) values.push_back(marcher.values()[n]);
    if (round == 0) {
      first = values;
      // Exact scheme from a point: every node holds its distance to it.
      for (uint32_t n = 0; n < grid.node_count(); ++n) {
        EXPECT_NEAR(values[n], Distance(grid.PositionOf(n), source), 1e-11) << n;
      }
    } else {
      EXPECT_EQ(std::memcmp(values.data(), first.data(), values.size() * sizeof(double)), 0);
    }
  }
}

}  // namespace
}  // namespace pocketing
